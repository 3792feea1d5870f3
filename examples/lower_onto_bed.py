"""Lower the simulated Stretch's gripper onto the bed and print the wrench it feels.

A scripted run on ``MockStretch`` with the library's guarded move: the wrist tilts down 45° over
the blanket's edge (the paper's blanket-grasp start), the reading in that pose is taken as its
zero (the move's tare), and the lift descends at 3 cm/s until the vertical force in the base
frame exceeds a threshold (3 N, as in the paper) on three consecutive estimates. It then stops
and prints the estimate that stopped it and the true wrench, in the sensor and the base frame,
and how far the lift went.

    python examples/lower_onto_bed.py [--seed 0] [--noise-scale 1.0] [--threshold 3.0]
"""

from __future__ import annotations

import time

import numpy as np

from controllers import GuardedMoveConfig, StopCondition, guarded_move
from robot_io.sim import MockStretch, SimSensorConfig
from robot_io.util.cli import OneLineParser, noise_scale, nonneg_int, run_script


def _fmt(w: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:+7.3f}" for v in w) + "]"


def lower_onto_bed(seed: int = 0, noise_scale: float = 1.0, threshold: float = 3.0, speed: float = 0.03,
                   max_travel: float = 0.3, debounce: int = 3) -> dict[str, object]:
    """Run the descent and return what happened (times in s, distances in m, wrenches in N, N·m).

    The descent is the library's :func:`controllers.guarded_move` on the lift, tared at the
    start pose, and stops once ``debounce`` consecutive estimates exceed ``threshold`` (base
    +z, the bed pushing up), so that one noisy estimate does not stop it in the air.
    """
    sensor = SimSensorConfig().scaled(noise_scale)
    with MockStretch(seed=seed, sensor=sensor) as robot:
        kin = robot.kinematics
        lift0 = robot.get_status().position("lift")
        stop = StopCondition(force_axis="z", force_sign=1, force_threshold=threshold, debounce=debounce)
        move = guarded_move(robot, robot.wrench_sensor, GuardedMoveConfig(speed=-speed, stop=stop, tare=True),
                            joint="lift", max_travel=max_travel, timeout=max_travel / speed + 5.0)
        status = robot.get_status()
        r = kin.sensor_to_base(status)
        est_base = np.asarray(move.trip_wrench if move.trip_wrench is not None else np.zeros(6), float)
        true_s = robot.true_contact_wrench()
        reason = f"vertical force above {threshold} N" if move.contact else str(move.stop_reason)
        return {
            "stop_reason": reason,
            "time_s": robot.now(),
            "lift_travel_m": lift0 - status.position("lift"),
            "estimated_sensor": np.concatenate([r.T @ est_base[:3], r.T @ est_base[3:]]),
            "estimated_base": est_base,
            "true_contact_sensor": true_s,
            "true_contact_base": np.concatenate([r @ true_s[:3], r @ true_s[3:]]),
            "contacts": [(c.sphere, c.surface, c.normal_force) for c in robot.contacts],
            "efforts": dict(status.efforts),
        }


def main() -> None:
    parser = OneLineParser(prog="lower_onto_bed", description="Lower the simulated gripper onto the bed and print the wrench.")
    parser.add_argument("--seed", type=nonneg_int, default=0, help="seed of the simulated sensor's error")
    parser.add_argument("--noise-scale", type=noise_scale, default=1.0,
                        help="scale of the paper's test-set error (0 = exact)")
    parser.add_argument("--threshold", type=float, default=3.0, help="vertical force that stops the descent (N)")
    args = parser.parse_args()
    t0 = time.perf_counter()
    out = lower_onto_bed(args.seed, args.noise_scale, args.threshold)
    wall = time.perf_counter() - t0
    print(f"stopped: {out['stop_reason']} after {out['lift_travel_m'] * 100:.1f} cm of lift travel "
          f"({out['time_s']:.2f} s simulated, {wall:.2f} s wall)")
    print("                          [    Fx,      Fy,      Fz,      Tx,      Ty,      Tz]  (N, N·m)")
    print(f"estimated wrench, sensor  {_fmt(out['estimated_sensor'])}")
    print(f"estimated wrench, base    {_fmt(out['estimated_base'])}")
    print(f"true contact wrench, base {_fmt(out['true_contact_base'])}")
    for sphere, surface, fn in out["contacts"]:
        print(f"  contact {sphere:>15s} on {surface:<8s} normal force {fn:5.2f} N")
    print("efforts (%): " + ", ".join(f"{k} {v:+.1f}" for k, v in out["efforts"].items()))


if __name__ == "__main__":
    raise SystemExit(run_script("lower_onto_bed", main))
