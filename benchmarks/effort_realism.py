"""How well do the simulated efforts read the wrench? The Effort Baseline against the paper's.

On a real Stretch the paper's Effort Baseline (an MLP on the six motor efforts) reached 0.80 of
the Mean-Guesser's RMSE_F and 0.63 of its RMSE_T on its test set (Table I, tendon gripper): the
lift's belt and carriage, the arm's telescoping sections and the wrist servos' gear trains hide
much of the load in friction. This script records small synthetic datasets with the joints'
friction bands and drifts (:data:`robot_io.sim.efforts.REALISTIC_EFFORT_PLAY`,
:data:`~robot_io.sim.efforts.REALISTIC_EFFORT_DRIFT`) scaled by each ``--scales`` factor,
fits the Effort Baseline on the train split (the same :class:`~estimator.model.effort_baseline.EffortMLP`,
inputs standardized, Adam) and prints its held-out RMSE as a fraction of the Mean-Guesser's, so
the simulated friction can be sized to the paper's real-robot figure.

    python benchmarks/effort_realism.py [--scales 1 2 3] [--seconds 40] [--steps 3000] [--seed 0]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot_io.util.cli import OneLineParser, nonneg_int, positive_float, positive_int, run_script  # noqa: E402

from benchmarks._common import cpu_model  # noqa: E402
from estimator.data.index import effort_array, scan_dataset, wrench_array  # noqa: E402
from estimator.model.effort_baseline import EffortMLP  # noqa: E402
from estimator.evaluation.metrics import rmse_force, rmse_torque  # noqa: E402
from estimator.synthetic.config import SynthConfig  # noqa: E402
from estimator.synthetic.generate import generate_dataset  # noqa: E402
from robot_io.sim.efforts import REALISTIC_EFFORT_DRIFT, REALISTIC_EFFORT_PLAY  # noqa: E402

#: The paper's Table I, tendon gripper: Effort Baseline over Mean-Guesser (1.936/2.405, 0.246/0.389).
PAPER_RATIO_F = 1.936 / 2.405
PAPER_RATIO_T = 0.246 / 0.389


def fit_effort_mlp(efforts: np.ndarray, wrenches: np.ndarray, steps: int, seed: int) -> EffortMLP:
    """Fit an :class:`EffortMLP` (inputs standardized) by Adam at 1e-3, batch 256, MSE on the
    wrench scaled per axis by the training targets' spread."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    model = EffortMLP()
    e = np.nan_to_num(efforts, nan=0.0)
    model.set_input_stats(e.mean(axis=0), e.std(axis=0))
    x = torch.as_tensor(e, dtype=torch.float32)
    scale = torch.as_tensor(wrenches.std(axis=0) + 1e-6, dtype=torch.float32)
    y = torch.as_tensor(wrenches, dtype=torch.float32)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    for _ in range(steps):
        idx = torch.as_tensor(rng.integers(0, len(x), size=256))
        loss = (((model(x[idx]) - y[idx]) / scale) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return model.eval()


def measure(scale: float, seconds: float, steps: int, seed: int, gripper: str) -> dict[str, float]:
    """Record a small dataset with the friction bands times ``scale``; the Effort Baseline's and
    the Mean-Guesser's held-out RMSE_F (N) and RMSE_T (N·m)."""
    play = {k: v * scale for k, v in REALISTIC_EFFORT_PLAY.items()}
    drift = {k: v * scale for k, v in REALISTIC_EFFORT_DRIFT.items()}
    config = SynthConfig(gripper=gripper, sessions_per_environment=1, test_sessions=3, session_seconds=seconds,
                         seed=seed, effort_play=play, effort_drift=drift)
    with tempfile.TemporaryDirectory() as tmp:
        generate_dataset(tmp, config)
        train = scan_dataset(tmp, "train").samples
        test = scan_dataset(tmp, "test").samples
        w_train, w_test = wrench_array(train), wrench_array(test)
        model = fit_effort_mlp(effort_array(train), w_train, steps, seed)
        with torch.no_grad():
            pred = model(torch.as_tensor(np.nan_to_num(effort_array(test), nan=0.0), dtype=torch.float32)).numpy()
    mean = np.broadcast_to(w_train.mean(axis=0), w_test.shape)
    return {"effort_f": rmse_force(pred, w_test), "effort_t": rmse_torque(pred, w_test),
            "mean_f": rmse_force(mean, w_test), "mean_t": rmse_torque(mean, w_test), "n": len(test)}


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="effort_realism", description=__doc__.splitlines()[0])
    ap.add_argument("--scales", type=float, nargs="+", default=[1.0, 2.0, 3.0],
                    help="factors on the realistic friction bands and drifts, one dataset each")
    ap.add_argument("--seconds", type=positive_float, default=40.0, help="simulated seconds per session")
    ap.add_argument("--steps", type=positive_int, default=3000, help="Adam steps of the Effort Baseline's fit")
    ap.add_argument("--gripper", default="tendon",
                    help="the gripper whose error figures the datasets take (tendon, pneumatic)")
    ap.add_argument("--seed", type=nonneg_int, default=0, help="seed of the datasets and the fit")
    args = ap.parse_args(argv)
    print(f"CPU: {cpu_model()}")
    print(f"paper (real Stretch): Effort Baseline / Mean-Guesser = {PAPER_RATIO_F:.2f} (F), {PAPER_RATIO_T:.2f} (T)")
    print("| scale | lift band, drift (N) | wrist pitch band, drift (N·m) | effort RMSE_F / mean | "
          "effort RMSE_T / mean | test samples | s |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for scale in args.scales:
        t0 = time.perf_counter()
        m = measure(scale, args.seconds, args.steps, args.seed, args.gripper)
        print(f"| {scale:g} | {REALISTIC_EFFORT_PLAY['lift'] * scale:.1f}, {REALISTIC_EFFORT_DRIFT['lift'] * scale:.1f} | "
              f"{REALISTIC_EFFORT_PLAY['wrist_pitch'] * scale:.2f}, {REALISTIC_EFFORT_DRIFT['wrist_pitch'] * scale:.2f} | "
              f"{m['effort_f'] / m['mean_f']:.2f} | "
              f"{m['effort_t'] / m['mean_t']:.2f} | {m['n']} | {time.perf_counter() - t0:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script("effort_realism", main))
