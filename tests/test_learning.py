"""VFTS-Net learns the simulated camera: a few hundred training steps on a small generated
dataset beat every image-blind predictor on held-out frames (a session recorded apart from the
training ones), and the trained model drives a skill in a closed loop on the simulated robot.

The bound: any predictor that ignores the image outputs, at best, one constant wrench; on the
held-out frames the best constant is their own mean, whose RMSE is the norm of their per-axis
standard deviations. The Mean-Guesser (the training mean) can only do worse. VFTS-Net must
reach 0.7 of that oracle constant's RMSE_F on frames it never trained on, so no constant
output, lucky or not, can pass; a network that had learned nothing from the image could not
either. (Generalizing to a whole unseen environment takes the longer run of
``examples/synthetic_table1.py``.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from estimator.config import config_from_dict
from estimator.data import scan_dataset, wrench_array
from estimator.evaluate import evaluate_checkpoint
from estimator.synth import SplitReport, SynthConfig, generate_dataset, record_session
from estimator.train import train

#: The paper's crop region at 64 px (the 224 px crop of a 275 px short side, scaled).
SMALL = {"resize_short": 79, "crop_size": 64, "crop_top": 15}
BOUND = 0.7
STEPS = 300


@pytest.fixture(scope="module")
def learned(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("learn")
    config = SynthConfig(train_environments=("bed_sheets",), test_environments=("kitchen",), sessions_per_environment=4,
                         test_sessions=1, session_seconds=20.0, seed=5, vary_rooms=False)
    generate_dataset(root / "data", config)
    # held-out frames: a fifth session in the training room, never trained on
    record_session(root / "data" / "seen" / "bed_sheets_tendon_seen", "bed_sheets", config, 100, config.seed,
                   SplitReport("seen"))
    torch.set_num_threads(2)
    cfg = config_from_dict(dict(
        data_roots=[str(root / "data")], val_split=None, val_fraction=0.25, iterations=STEPS, batch_size=16,
        learning_rate=1e-3, lr_schedule="cosine", preprocess=SMALL, val_every=STEPS, log_every=100,
        val_batch_size=64, output_dir=str(root / "run"), device="cpu", progress=False, seed=0,
        jitter={"brightness": 0.3, "contrast": 0.3, "saturation": 0.3, "hue": 0.0}))
    result = train(cfg)
    return root / "data", result.best_path


def test_a_few_hundred_steps_beat_every_image_blind_predictor_on_held_out_frames(learned, tmp_path) -> None:
    data, best = learned
    res = evaluate_checkpoint(best, data, split="seen", out_dir=tmp_path / "eval")
    rows = {r["method"]: r for r in res.rows}
    truth = wrench_array(scan_dataset(data, "seen"))
    oracle_f = float(np.sqrt(np.sum(truth[:, :3].var(axis=0))))  # the best constant's RMSE_F on this split
    assert rows["Mean-Guesser"]["rmse_f"] >= oracle_f - 1e-9
    assert rows["VFTS-Net"]["rmse_f"] < BOUND * oracle_f, (rows["VFTS-Net"]["rmse_f"], oracle_f)


def test_the_learned_model_drives_a_grasp_in_closed_loop_with_its_latency(learned) -> None:
    """One grasp trial on the simulated robot reading VFTS-Net on the rendered frames (Kalman
    filter on, each estimate delivered one camera frame after its capture): the skill runs to
    its end on learned estimates alone, the true force stays far under the limit, and the robot
    is at rest afterwards."""
    from estimator.live import LiveConfig, VisualWrenchSensor
    from skills import grasp_blanket
    from skills.trials import TrialSettings, make_robot

    _, best = learned
    robot = make_robot("grasp", 0, TrialSettings())
    peak = [0.0]
    robot.add_observer(lambda r: peak.__setitem__(0, max(peak[0], float(np.linalg.norm(r.true_wrench()[:3])))))
    sensor = VisualWrenchSensor.from_checkpoint(robot, best, LiveConfig(delivery_delay=1 / 30), clock=robot.now)
    result = grasp_blanket(robot, sensor=sensor)
    assert sensor.frames_processed > 30  # it read the camera throughout
    assert result.success, (result.reason, result.metrics)
    assert robot.world.blanket_state().grasped
    assert peak[0] < 15.0, peak  # a 3 N trip: the press stays well under the 25 N limit
    robot.sleep(0.3)
    assert not robot.get_status().is_moving()
