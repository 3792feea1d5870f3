"""VFTS-Net learns the simulated camera: a few hundred training steps on a small generated
dataset beat every image-blind predictor on held-out frames, and the trained model drives a
skill in a closed loop on the simulated robot.

Held-out frames: every fifth one-second block (30 frames) of each generated session is moved
out of the training data before training, into a ``seen`` split that is only evaluated. The
blocks sit between trained ones, so this tests that the network reads the wrench from the
image, not that it generalizes to new sessions or rooms: that takes the longer run of
``vfts-table1`` (Table I on a held-out environment).

The bound: any predictor that ignores the image outputs, at best, one constant wrench; on the
held-out frames the best constant is their own mean, whose RMSE is the norm of their per-axis
standard deviations. The Mean-Guesser (the training mean) can only do worse. VFTS-Net must
reach 0.7 of that oracle constant's RMSE_F, so no constant output, lucky or not, can pass; nor
can a network that learned nothing from the image, since without the image it is a constant.
(Measured on the development machine: 0.52 N against the oracle constant's 1.61 N, 0.32.)

Batch 8: at batch 16 the same 300 steps reach the same 0.32 in 1.7 times the training time
(93 s of CPU against 53 s, one thread).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from estimator.training.config import config_from_dict
from estimator.data.index import scan_dataset, wrench_array
from estimator.evaluation.evaluate import evaluate_checkpoint
from estimator.synthetic.config import SynthConfig
from estimator.synthetic.generate import record_session, session_jobs
from estimator.synthetic.report import SplitReport
from estimator.training.trainer import train

#: The paper's crop region at 64 px (the 224 px crop of a 275 px short side, scaled).
SMALL = {"resize_short": 79, "crop_size": 64, "crop_top": 15}
BOUND = 0.7
STEPS = 300


def _hold_out_blocks(root: Path, every: int = 5, block: int = 30) -> None:
    """Move every ``every``-th block of ``block`` samples of each ``train/`` session to ``seen/``."""
    for session in sorted((root / "train").iterdir()):
        files = {kind: sorted((session / kind).iterdir()) for kind in ("cam", "ft", "robot_state")}
        assert len({len(v) for v in files.values()}) == 1  # vfts-synth writes every sample whole
        for i in range(len(files["cam"])):
            if (i // block) % every == every // 2:
                dest = root / "seen" / f"{session.name}_block{i // (block * every)}"
                for kind, paths in files.items():
                    (dest / kind).mkdir(parents=True, exist_ok=True)
                    shutil.move(str(paths[i]), str(dest / kind / paths[i].name))


@pytest.fixture(scope="module")
def learned(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("learn")
    synth = SynthConfig(train_environments=("bed_sheets",), test_environments=("kitchen",), sessions_per_environment=4,
                        test_sessions=1, session_seconds=20.0, seed=5, vary_rooms=False)
    report = SplitReport("train")
    for split, env, k, index in session_jobs(synth):  # generate_dataset's train/, as it writes it
        if split == "train":  # the test environment's session is never read here: not rendered
            record_session(root / "data" / split / f"{env}_{synth.gripper}_{k}", env, synth, index, synth.seed, report)
    _hold_out_blocks(root / "data")
    torch.set_num_threads(2)
    cfg = config_from_dict(dict(
        data_roots=[str(root / "data")], val_split=None, val_fraction=0.25, iterations=STEPS, batch_size=8,
        learning_rate=1e-3, lr_schedule="cosine", preprocess=SMALL, val_every=STEPS, log_every=100,
        val_batch_size=64, output_dir=str(root / "run"), device="cpu", progress=False, seed=0,
        jitter={"brightness": 0.3, "contrast": 0.3, "saturation": 0.3, "hue": 0.0}))
    result = train(cfg)
    return root / "data", result.best_path


def test_a_few_hundred_steps_beat_every_image_blind_predictor_on_held_out_frames(learned, tmp_path) -> None:
    data, best = learned
    res = evaluate_checkpoint(best, data, split="seen", out_dir=tmp_path / "eval", figures=False)
    rows = {r["method"]: r for r in res.rows}
    truth = wrench_array(scan_dataset(data, "seen"))
    oracle_f = float(np.sqrt(np.sum(truth[:, :3].var(axis=0))))  # the best constant's RMSE_F on this split
    assert rows["Mean-Guesser"]["rmse_f"] >= oracle_f - 1e-9
    assert rows["VFTS-Net"]["rmse_f"] < BOUND * oracle_f, (rows["VFTS-Net"]["rmse_f"], oracle_f)


@pytest.fixture(scope="module")
def learned_grasp(learned):
    """One grasp trial on the simulated robot reading VFTS-Net (the model above) on the rendered
    frames, Kalman filter on, each estimate delivered one camera frame after its capture:
    (robot, sensor, result, peak true ‖F‖ over the trial in N)."""
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor
    from skills import grasp_blanket
    from skills.harness.trials import TrialSettings, make_robot

    _, best = learned
    robot = make_robot("grasp", 0, TrialSettings())
    peak = [0.0]
    robot.add_observer(lambda r: peak.__setitem__(0, max(peak[0], float(np.linalg.norm(r.true_wrench()[:3])))))
    sensor = VisualWrenchSensor.from_checkpoint(robot, best, LiveConfig(delivery_delay=1 / 30), clock=robot.now)
    result = grasp_blanket(robot, sensor=sensor)
    robot.sleep(0.3)
    return robot, sensor, result, peak[0]


def test_a_grasp_on_the_learned_model_runs_in_closed_loop_and_ends_safely(learned_grasp) -> None:
    """The closed loop runs on learned estimates alone, and whatever the outcome, it is a safe
    one: the skill succeeds, or ends on one of the safety monitor's sensor faults or its force
    limit (never an exception or a timeout), the true force stays under the 25 N safety limit,
    and the robot is at rest afterwards. (A trained model's success is the slow test below.)"""
    from controllers.safety import SENSOR_FAULTS, SafetyConfig, StopReason

    robot, sensor, result, peak = learned_grasp
    assert sensor.frames_processed > 30 and sensor.error is None  # it read the camera throughout
    assert result.success or result.reason in SENSOR_FAULTS | {StopReason.FORCE_LIMIT}, (result.reason, result.metrics)
    # under the 25 N safety limit (measured on the first compliance model: 18.2 N before the safety
    # monitor stopped the grasp)
    assert peak < SafetyConfig().force_limit, peak
    assert not robot.get_status().is_moving()


#: The Table I model (``vfts-table1 --gripper tendon``), not shipped.
TABLE1_CHECKPOINT = Path(__file__).resolve().parents[1] / "runs" / "synth_tendon" / "vfts" / "best.pt"


@pytest.mark.slow
@pytest.mark.skipif(not TABLE1_CHECKPOINT.is_file(),
                    reason=f"needs the Table I model at {TABLE1_CHECKPOINT} (vfts-table1 --gripper tendon)")
@pytest.mark.parametrize("task", ["grasp", "cover"])
def test_the_table1_model_drives_the_blanket_skills_in_closed_loop(task) -> None:
    """On a trained model (the 300-step one above is too coarse: its estimate lags and
    underestimates the press, so the safety monitor stops the grasp first), trial 0 of each
    blanket task succeeds on learned estimates alone, delivered one camera frame after capture.
    Slow (about a minute per task: a network run per frame);
    ``vfts-tasks --estimator vfts`` gives the ten-trial figures."""
    from estimator.model.checkpoint import load_checkpoint
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor
    from skills.harness.trials import TrialSettings, run_trial

    _, meta = load_checkpoint(TABLE1_CHECKPOINT)
    config = LiveConfig(backend="torch", delivery_delay=1 / 30)
    record = run_trial(task, 0, TrialSettings(gripper=meta.gripper),
                       sensor=lambda robot: VisualWrenchSensor.from_checkpoint(robot, TABLE1_CHECKPOINT, config,
                                                                               clock=robot.now))
    result = record["result"]
    assert result["success"], (result["reason"], result["metrics"])
