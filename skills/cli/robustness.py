"""``vfts-robustness``: how good must the estimator be for each task? Sweep the simulated sensor's error and latency.

For each noise scale (0, 1, 2, 3 times the paper's VFTS-Net test-set error) at the default
latency, and for each latency (default 0-8 frames at 30 Hz: 0-267 ms from capture to estimate)
at the paper's error, it runs the scripted trials of ``vfts-tasks`` (default 5 per
task) and prints the success rate of each task and the mean cleaned area of each limb. The
latency sweep also prints, per latency and task, the largest true contact force of any trial
(N; the safety limit is 25 N), the false successes and the mean duration (s of simulated time).

    vfts-robustness [--trials 5] [--tasks grasp,cover,forearm,thigh] [--seed 0]
                    [--latencies 0,1,2,3,4,5,6,7,8] [--gripper tendon]
                    [--no-noise-sweep] [--svg docs/robustness.svg] [--kalman]

(``python -m skills.cli.robustness`` does the same.)

``--kalman`` also runs the error sweep (1-3x) with the Kalman filter in front of the simulated sensor
(``estimator.deployment.filtering.FilteredSource`` over ``WrenchKalmanFilter(KalmanConfig())``, the live
sensor's default filter), so its rows compare with the raw ones.

``--svg`` also writes the error sweep as a plot (success rate of the blanket tasks, mean
cleaned area of the limbs, against the noise scale), a plain SVG file, no plotting library.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Iterator

from estimator.deployment.filtering import FilteredSource, KalmanConfig, WrenchKalmanFilter
from robot_io.sim import MockStretch
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.cli import OneLineParser, latency_list, nonneg_int, positive_int, run_script
from skills.harness.trials import TASKS, SensorFactory, TrialSettings, run_trial, summarize

_COLOURS = {"grasp": "#1f77b4", "cover": "#ff7f0e", "forearm": "#2ca02c", "thigh": "#d62728"}
_LABELS = {"grasp": "grasp: success", "cover": "cover: success", "forearm": "forearm: cleaned area",
           "thigh": "thigh: cleaned area"}


def sweep(settings_list: list[TrialSettings], tasks: list[str], trials: int,
          sensor: SensorFactory | None = None) -> list[tuple[TrialSettings, dict]]:
    """Run ``trials`` trials of each task for each settings (each skill reading ``sensor`` of
    its robot, default the robot's own); return their summaries."""
    return [(s, summarize(records)) for s, records in sweep_records(settings_list, tasks, trials, sensor)]


def sweep_records(settings_list: list[TrialSettings], tasks: list[str], trials: int,
                  sensor: SensorFactory | None = None) -> Iterator[tuple[TrialSettings, list[dict]]]:
    """As :func:`sweep`, the trial records themselves, one settings at a time as they are run."""
    for s in settings_list:
        yield s, [run_trial(t, i, s, sensor) for t in tasks for i in range(trials)]


def latency_figures(records: list[dict], task: str) -> tuple[float, int, float]:
    """For ``task``'s records: the largest true contact force of any trial (N), the false
    successes, and the mean duration of the skill (s of simulated time)."""
    recs = [r for r in records if r["task"] == task]
    peak = max(float(r["judged"]["metrics"].get("peak_true_force_n", math.nan)) for r in recs)
    false_ok = sum(bool(r["result"]["success"]) and not bool(r["judged"]["success"]) for r in recs)
    duration = sum(float(r["result"]["duration"]) for r in recs) / len(recs)
    return peak, false_ok, duration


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


PROG = "vfts-robustness"


def build_parser() -> OneLineParser:
    """The options of ``vfts-robustness``, each with its help (its mistakes are one line, exit 2)."""
    parser = OneLineParser(prog=PROG, description="How good must the estimator be for each task? Sweep the "
                                                  "simulated sensor's error and latency.")
    parser.add_argument("--trials", type=positive_int, default=5, help="trials per task and setting")
    parser.add_argument("--tasks", default=",".join(TASKS), help=f"comma-separated tasks (default {','.join(TASKS)})")
    parser.add_argument("--seed", type=nonneg_int, default=0, help="base seed of the trials")
    parser.add_argument("--svg", type=Path, default=None, help="also write the error sweep as an SVG plot here")
    parser.add_argument("--kalman", action="store_true", help="also run the error sweep with the Kalman filter in front")
    parser.add_argument("--latencies", type=latency_list, default=list(range(9)),
                        help=f"comma-separated latencies (camera frames at {CAMERA_RATE_HZ:g} Hz, 0-12) of the latency sweep")
    parser.add_argument("--gripper", choices=("tendon", "pneumatic"), default="tendon",
                        help="the simulated gripper (its camera look and its error figures)")
    parser.add_argument("--no-noise-sweep", action="store_true", help="run the latency sweep only")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the sweeps on ``argv`` (default ``sys.argv[1:]``) and print their tables (and the
    SVG plot with ``--svg``); 0, or one line on stderr and exit status 2 for a mistake."""
    parser = build_parser()
    args = parser.parse_args(argv)
    tasks = [t for t in args.tasks.split(",") if t]
    for t in tasks:
        if t not in TASKS:
            parser.error(f"unknown task {t!r}; choose from {', '.join(TASKS)}")
    latencies = args.latencies
    t0 = time.perf_counter()
    header = f"{'setting':<22}| " + " | ".join(f"{t:>14}" for t in tasks)
    print(f"seed {args.seed}, {args.gripper} gripper; success/trials (and mean cleaned area) per task\n"
          + header + "\n" + "-" * len(header))
    noise = [TrialSettings(noise_scale=k, seed=args.seed, gripper=args.gripper) for k in (0.0, 1.0, 2.0, 3.0)]
    points = []
    if not args.no_noise_sweep:
        for s, summary in sweep(noise, tasks, args.trials):
            print(_row(f"noise x{s.noise_scale:g}, 2 frames", summary, tasks), flush=True)
            points.append((s.noise_scale, summary))
    if args.svg is not None and points:
        args.svg.parent.mkdir(parents=True, exist_ok=True)
        args.svg.write_text(svg_plot(points, tasks, args.trials))
        print(f"plot: {args.svg}")
    latency = [TrialSettings(noise_scale=1.0, latency_frames=k, seed=args.seed, gripper=args.gripper) for k in latencies]
    figures = []
    for s, records in sweep_records(latency, tasks, args.trials):
        print(_row(f"noise x1, {s.latency_frames} frames", summarize(records), tasks), flush=True)
        figures.append((s.latency_frames, [latency_figures(records, t) for t in tasks]))
    print("\nlatency sweep: peak true force of any trial (N) / false successes / mean duration (s)")
    print(f"{'latency':<22}| " + " | ".join(f"{t:>18}" for t in tasks))
    for frames, per_task in figures:
        cells = [f"{peak:5.1f} / {fs} / {dur:5.1f}" for peak, fs, dur in per_task]
        print(f"{frames} frames ({1000 * frames / CAMERA_RATE_HZ:3.0f} ms)".ljust(22) + "| " + " | ".join(f"{c:>18}" for c in cells))
    if args.kalman:
        # not at 0: a filter fed exact values outputs a constant at rest, and the frozen-estimate
        # check stops every skill on it, as it should on a real source that never changes
        for s, summary in sweep([s for s in noise if s.noise_scale > 0], tasks, args.trials, kalman_in_front):
            print(_row(f"noise x{s.noise_scale:g}, Kalman", summary, tasks), flush=True)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")
    return 0


def run() -> int:
    """The console script ``vfts-robustness``: :func:`main` on the command line, an input error
    one line and exit status 2, Ctrl-C exit status 130 (:func:`robot_io.util.cli.run_script`)."""
    return run_script(PROG, main)


if __name__ == "__main__":
    raise SystemExit(run())
