"""Time one forward-kinematics + sensor-Jacobian call of the Stretch model (goal: < 50 µs).

Run: python benchmarks/bench_kinematics.py [--model SE3] [--calls 20000]
Prints the median and p99 over batches, for a dict of joint positions (what a controller
passes) and for a prepared configuration vector.
"""

from __future__ import annotations

import time

import numpy as np

from robot_io import StretchKinematics
from robot_io.util.cli import OneLineParser, positive_int, run_script


def _time_per_call(fn, calls: int, batches: int = 20) -> tuple[float, float]:
    per_batch = max(1, calls // batches)
    samples = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(per_batch):
            fn()
        samples.append((time.perf_counter() - t0) / per_batch * 1e6)
    return float(np.median(samples)), float(np.percentile(samples, 99))


def main() -> None:
    parser = OneLineParser(prog="bench_kinematics", description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="SE3", help="Stretch model whose URDF is timed (SE3, RE2, RE1)")
    parser.add_argument("--calls", type=positive_int, default=20000, help="timed calls per row")
    args = parser.parse_args()
    kin = StretchKinematics(args.model)
    joints = {"base_x": 0.1, "base_theta": 0.05, "lift": 0.7, "arm": 0.3, "wrist_yaw": 0.1,
              "wrist_pitch": -0.5, "wrist_roll": 0.2, "gripper": 20.0}
    q = kin.configuration(joints)
    for _ in range(200):
        kin.fk_and_jacobian(joints)
    med, p99 = _time_per_call(lambda: kin.fk_and_jacobian(joints), args.calls)
    print(f"model {args.model}: FK + sensor Jacobian from a joint dict:   median {med:6.1f} us  p99 {p99:6.1f} us  (goal < 50 us)")
    med, p99 = _time_per_call(lambda: kin.fk_and_jacobian(q), args.calls)
    print(f"model {args.model}: FK + sensor Jacobian from a configuration: median {med:6.1f} us  p99 {p99:6.1f} us")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_kinematics", main))
