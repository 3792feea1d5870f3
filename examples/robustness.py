"""How good must the estimator be for each task? Sweep the simulated sensor's error and latency.

For each noise scale (0, 1, 2, 3 times the paper's VFTS-Net test-set error) at the default
latency, and for each latency (0, 2, 4, 8 frames at 30 Hz) at the paper's error, it runs the
scripted trials of ``examples/run_tasks.py`` (default 5 per task) and prints the success rate
of each task and the mean cleaned area of each limb.

    python examples/robustness.py [--trials 5] [--tasks grasp,cover,forearm,thigh] [--seed 0]
                                  [--svg docs/robustness.svg] [--kalman]

``--kalman`` also runs the error sweep (1-3x) with the Kalman filter in front of the simulated sensor
(``estimator.filtering.FilteredSource`` over ``WrenchKalmanFilter(KalmanConfig())``, the live
sensor's default filter), so its rows compare with the raw ones.

``--svg`` also writes the error sweep as a plot (success rate of the blanket tasks, mean
cleaned area of the limbs, against the noise scale), a plain SVG file, no plotting library.
"""

from __future__ import annotations

import argparse
import math
import time

from pathlib import Path

from estimator.filtering import FilteredSource, KalmanConfig, WrenchKalmanFilter
from robot_io import MockStretch
from skills.trials import TASKS, SensorFactory, TrialSettings, run_trial, summarize
from robot_io.cli import OneLineParser, nonneg_int, positive_int, run_script

_COLOURS = {"grasp": "#1f77b4", "cover": "#ff7f0e", "forearm": "#2ca02c", "thigh": "#d62728"}
_LABELS = {"grasp": "grasp: success", "cover": "cover: success", "forearm": "forearm: cleaned area",
           "thigh": "thigh: cleaned area"}


def sweep(settings_list: list[TrialSettings], tasks: list[str], trials: int,
          sensor: SensorFactory | None = None) -> list[tuple[TrialSettings, dict]]:
    """Run ``trials`` trials of each task for each settings (each skill reading ``sensor`` of
    its robot, default the robot's own); return their summaries."""
    return [(s, summarize(run_trial(t, i, s, sensor) for t in tasks for i in range(trials))) for s in settings_list]


def kalman_in_front(robot: MockStretch) -> FilteredSource:
    """The robot's simulated sensor behind the live sensor's default Kalman filter."""
    return FilteredSource(robot.wrench_sensor, WrenchKalmanFilter(KalmanConfig()))


def _row(label: str, summary: dict, tasks: list[str]) -> str:
    cells = []
    for t in tasks:
        s = summary[t]
        rate = f"{s['successes']}/{s['trials']}"
        cells.append(rate if math.isnan(s["mean_cleaned"]) else f"{rate} {100 * s['mean_cleaned']:5.1f}%")
    return f"{label:<22}| " + " | ".join(f"{c:>14}" for c in cells)


def task_percent(summary: dict, task: str) -> float:
    """A task's figure in percent: the mean cleaned area of a limb, else the success rate."""
    s = summary[task]
    return 100 * s["mean_cleaned"] if not math.isnan(s["mean_cleaned"]) else 100 * s["successes"] / s["trials"]


def svg_plot(points: list[tuple[float, dict]], tasks: list[str], trials: int) -> str:
    """An SVG line chart of each task's percent (:func:`task_percent`) against the noise scale."""
    w, h, left, right, top, bottom = 560, 340, 60, 170, 30, 50
    xs = [x for x, _ in points]
    x0, x1 = min(xs), max(xs) if max(xs) > min(xs) else min(xs) + 1
    def px(x: float) -> float:
        return left + (x - x0) / (x1 - x0) * (w - left - right)
    def py(y: float) -> float:
        return top + (100 - y) / 100 * (h - top - bottom)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{left}" y="18">Skills against the simulated sensor\'s error ({trials} trials per task and point)</text>']
    for y in range(0, 101, 20):
        out.append(f'<line x1="{left}" x2="{w - right}" y1="{py(y):.1f}" y2="{py(y):.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{left - 8}" y="{py(y) + 4:.1f}" text-anchor="end">{y} %</text>')
    for x in xs:
        out.append(f'<text x="{px(x):.1f}" y="{h - bottom + 18}" text-anchor="middle">{x:g}x</text>')
    out.append(f'<text x="{(left + w - right) / 2:.0f}" y="{h - 10}" text-anchor="middle">noise scale (1x: the paper\'s per-axis error)</text>')
    for i, t in enumerate(tasks):
        pts = " ".join(f"{px(x):.1f},{py(task_percent(s, t)):.1f}" for x, s in points)
        c = _COLOURS.get(t, "black")
        out.append(f'<polyline points="{pts}" fill="none" stroke="{c}" stroke-width="2"/>')
        for x, s in points:
            out.append(f'<circle cx="{px(x):.1f}" cy="{py(task_percent(s, t)):.1f}" r="3" fill="{c}"/>')
        ly = top + 10 + 20 * i
        out.append(f'<line x1="{w - right + 12}" x2="{w - right + 32}" y1="{ly}" y2="{ly}" stroke="{c}" stroke-width="2"/>')
        out.append(f'<text x="{w - right + 38}" y="{ly + 4}">{_LABELS.get(t, t)}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def main() -> None:
    parser = OneLineParser(prog="robustness", description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=positive_int, default=5)
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--seed", type=nonneg_int, default=0)
    parser.add_argument("--svg", type=Path, default=None, help="also write the error sweep as an SVG plot here")
    parser.add_argument("--kalman", action="store_true", help="also run the error sweep with the Kalman filter in front")
    args = parser.parse_args()
    tasks = [t for t in args.tasks.split(",") if t]
    for t in tasks:
        if t not in TASKS:
            parser.error(f"unknown task {t!r}; choose from {', '.join(TASKS)}")
    t0 = time.perf_counter()
    header = f"{'setting':<22}| " + " | ".join(f"{t:>14}" for t in tasks)
    print("success/trials (and mean cleaned area) per task\n" + header + "\n" + "-" * len(header))
    noise = [TrialSettings(noise_scale=k, seed=args.seed) for k in (0.0, 1.0, 2.0, 3.0)]
    points = []
    for s, summary in sweep(noise, tasks, args.trials):
        print(_row(f"noise x{s.noise_scale:g}, 2 frames", summary, tasks), flush=True)
        points.append((s.noise_scale, summary))
    if args.svg is not None:
        args.svg.parent.mkdir(parents=True, exist_ok=True)
        args.svg.write_text(svg_plot(points, tasks, args.trials))
        print(f"plot: {args.svg}")
    latency = [TrialSettings(noise_scale=1.0, latency_frames=k, seed=args.seed) for k in (0, 4, 8)]
    for s, summary in sweep(latency, tasks, args.trials):
        print(_row(f"noise x1, {s.latency_frames} frames", summary, tasks), flush=True)
    if args.kalman:
        # not at 0: a filter fed exact values outputs a constant at rest, and the frozen-estimate
        # check stops every skill on it, as it should on a real source that never changes
        for s, summary in sweep([s for s in noise if s.noise_scale > 0], tasks, args.trials, kalman_in_front):
            print(_row(f"noise x{s.noise_scale:g}, Kalman", summary, tasks), flush=True)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    raise SystemExit(run_script("robustness", main))
