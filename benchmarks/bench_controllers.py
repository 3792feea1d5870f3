"""The controllers' figures at 0, 1 and 2 times the paper's sensor error, in one table.

For each noise scale (``SimSensorConfig().scaled(k)``: the simulated VFTS-Net error scaled by
k, with its 2-frame latency and 2 % dropped frames) it prints:

- guarded move: a lift descent at 3 cm/s onto the mattress stopping on a 3 N vertical force
  with the default debounce; mean and max overshoot (mm, from the controller's trip to rest),
  mean and max travel from the moment the TRUE force crossed 3 N to rest (mm) against the
  stated expected stopping distance (mm), and false trips (trips in the air) out of the runs;
- wiping: the wiping controller on the simulated forearm; mean | ||F|| - k_F | while in
  contact (N, from the simulator's true contact wrench, k_F = 5 N), and the fraction of
  control cycles in true contact.

Run: python benchmarks/bench_controllers.py [--runs 20] [--seeds 5]
(bench_guarded_move.py and bench_wiping.py print more detail for each.)
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from robot_io.util.cli import OneLineParser, positive_int, run_script  # noqa: E402

from bench_guarded_move import guarded_figures  # noqa: E402
from bench_wiping import wiping_figures  # noqa: E402


def main() -> None:
    parser = OneLineParser(prog="bench_controllers", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=positive_int, default=20, help="guarded descents per noise scale")
    parser.add_argument("--seeds", type=positive_int, default=5, help="wiping runs per noise scale")
    args = parser.parse_args()
    print("noise | overshoot mean/max (mm) | past 3 N mean/max (mm) | expected (mm) | false trips "
          "| wiping |F|-kF (N) | in contact")
    for k in (0.0, 1.0, 2.0):
        g = guarded_figures(k, runs=args.runs)
        w = wiping_figures(k, seeds=range(args.seeds))
        print(
            f"{k:5.1f} | {1e3 * g['overshoot_mean']:10.2f} / {1e3 * g['overshoot_max']:5.2f}    "
            f"| {1e3 * g['past_threshold_mean']:11.2f} / {1e3 * g['past_threshold_max']:5.2f}    "
            f"| {1e3 * g['expected_stopping_distance']:13.2f} | {g['false_trips']:5d}/{g['runs']:<5d} "
            f"| {w['true_force_error']:17.2f} | {w['true_contact_fraction']:10.2f}"
        )


if __name__ == "__main__":
    raise SystemExit(run_script("bench_controllers", main))
