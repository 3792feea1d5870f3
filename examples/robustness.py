"""How good must the estimator be for each task? Sweep the simulated sensor's error and latency.

For each noise scale (0, 1, 2, 3 times the paper's VFTS-Net test-set error) at the default
latency, and for each latency (0, 2, 4, 8 frames at 30 Hz) at the paper's error, it runs the
scripted trials of ``examples/run_tasks.py`` (default 5 per task) and prints the success rate
of each task and the mean cleaned area of each limb.

    python examples/robustness.py [--trials 5] [--tasks grasp,cover,forearm,thigh] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import time

from skills.trials import TASKS, TrialSettings, run_trial, summarize


def sweep(settings_list: list[TrialSettings], tasks: list[str], trials: int) -> list[tuple[TrialSettings, dict]]:
    """Run ``trials`` trials of each task for each settings; return their summaries."""
    return [(s, summarize(run_trial(t, i, s) for t in tasks for i in range(trials))) for s in settings_list]


def _row(label: str, summary: dict, tasks: list[str]) -> str:
    cells = []
    for t in tasks:
        s = summary[t]
        rate = f"{s['successes']}/{s['trials']}"
        cells.append(rate if math.isnan(s["mean_cleaned"]) else f"{rate} {100 * s['mean_cleaned']:5.1f}%")
    return f"{label:<22}| " + " | ".join(f"{c:>14}" for c in cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    tasks = [t for t in args.tasks.split(",") if t]
    for t in tasks:
        if t not in TASKS:
            parser.error(f"unknown task {t!r}; choose from {', '.join(TASKS)}")
    t0 = time.perf_counter()
    header = f"{'setting':<22}| " + " | ".join(f"{t:>14}" for t in tasks)
    print("success/trials (and mean cleaned area) per task\n" + header + "\n" + "-" * len(header))
    noise = [TrialSettings(noise_scale=k, seed=args.seed) for k in (0.0, 1.0, 2.0, 3.0)]
    for s, summary in sweep(noise, tasks, args.trials):
        print(_row(f"noise x{s.noise_scale:g}, 2 frames", summary, tasks), flush=True)
    latency = [TrialSettings(noise_scale=1.0, latency_frames=k, seed=args.seed) for k in (0, 4, 8)]
    for s, summary in sweep(latency, tasks, args.trials):
        print(_row(f"noise x1, {s.latency_frames} frames", summary, tasks), flush=True)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
