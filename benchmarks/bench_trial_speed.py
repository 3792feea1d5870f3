"""How much faster than real time the whole skill stack runs, beside the simulated Stretch alone.

Two measurements in one process, so that they share the host and its load:

  - physics: :func:`bench_mock.run` (free, press, wipe: the simulated Stretch with no controller
    or skill, ``--sim-seconds`` each);
  - trials: ``--trials`` scripted trials per task through :func:`skills.harness.trials.run_trial` with
    the main job's defaults (``vfts-tasks``: simulated sensor, noise scale 1,
    seed ``--seed``), simulated time being the skills' own durations.

Prints the host's CPU model and core count, then simulated seconds, wall seconds and the
real-time factor of each, and the trials' factor as a fraction of the physics' (the figure that
carries across hosts). Goal: the trials at least 60x real time. On a shared host, ``--repeat 3``
keeps the fastest of three runs of each measurement.

Run: python benchmarks/bench_trial_speed.py [--trials 2] [--tasks grasp,cover,forearm,thigh]
     [--seed 0] [--sim-seconds 60] [--repeat 1]
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from robot_io.util.cli import OneLineParser, nonneg_int, positive_float, positive_int, run_script  # noqa: E402

from _common import cpu_model  # noqa: E402
from bench_mock import run as physics_run  # noqa: E402
from skills.harness.trials import TASKS, TrialSettings, run_trial  # noqa: E402

GOAL = 60.0  # x real time for the trials


def physics_figures(sim_seconds: float, repeat: int = 1) -> dict[str, tuple[float, float]]:
    """Per bench_mock run: (simulated s, wall s) from its real-time factor, the best of ``repeat``."""
    out = {}
    for name in ("free", "press", "wipe"):
        speedup = max(physics_run(name, sim_seconds)[0] for _ in range(repeat))
        out[name] = (sim_seconds, sim_seconds / speedup)
    return out


def trial_figures(tasks: list[str], trials: int, seed: int, repeat: int = 1) -> dict[str, tuple[float, float]]:
    """Per task: (simulated s of the skills, wall s of run_trial, each trial's best of ``repeat``)."""
    settings = TrialSettings(seed=seed)
    out: dict[str, tuple[float, float]] = {}
    for task in tasks:
        sim = wall = 0.0
        for i in range(trials):
            best = float("inf")
            for _ in range(repeat):
                t0 = time.perf_counter()
                rec = run_trial(task, i, settings)
                best = min(best, time.perf_counter() - t0)
            wall += best
            sim += float(rec["result"]["duration"])  # type: ignore[index]
        out[task] = (sim, wall)
    return out


def _row(name: str, sim: float, wall: float) -> str:
    return f"{name:<10} {sim:9.1f} {wall:8.2f} {sim / wall:8.1f}x"


def main() -> None:
    parser = OneLineParser(prog="bench_trial_speed", description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=positive_int, default=2, help="trials per task")
    parser.add_argument("--tasks", default=",".join(TASKS), help=f"comma-separated subset of {','.join(TASKS)}")
    parser.add_argument("--seed", type=nonneg_int, default=0, help="base seed of the trials")
    parser.add_argument("--sim-seconds", type=positive_float, default=60.0, help="simulated s of each physics-only run")
    parser.add_argument("--repeat", type=positive_int, default=1,
                        help="run each measurement this many times and keep the fastest (a shared, busy host)")
    args = parser.parse_args()
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    unknown = [t for t in tasks if t not in TASKS]
    if unknown or not tasks or args.trials < 1 or args.repeat < 1:
        parser.error(f"give --trials >= 1, --repeat >= 1 and tasks from {', '.join(TASKS)}")

    print(f"CPU: {cpu_model()}, {os.cpu_count()} cores")
    physics = physics_figures(args.sim_seconds, args.repeat)
    trials = trial_figures(tasks, args.trials, args.seed, args.repeat)
    print(f"{'run':<10} {'sim s':>9} {'wall s':>8} {'factor':>9}")
    print("physics only (bench_mock):")
    for name, (sim, wall) in physics.items():
        print(_row(name, sim, wall))
    p_sim, p_wall = (sum(v[i] for v in physics.values()) for i in (0, 1))
    print(_row("all", p_sim, p_wall))
    print(f"trials ({args.trials} per task, seed {args.seed}, run_trial):")
    for task, (sim, wall) in trials.items():
        print(_row(task, sim, wall))
    t_sim, t_wall = (sum(v[i] for v in trials.values()) for i in (0, 1))
    print(_row("all", t_sim, t_wall))
    physics_factor, trial_factor = p_sim / p_wall, t_sim / t_wall
    lowest = min(sim / wall for sim, wall in physics.values())
    print(f"\ntrials {trial_factor:.1f}x real time beside physics {physics_factor:.1f}x "
          f"(bench_mock's range {lowest:.0f}-{max(s / w for s, w in physics.values()):.0f}x): "
          f"ratio trials/physics {trial_factor / physics_factor:.3f}; "
          f"goal >= {GOAL:.0f}x: {'met' if trial_factor >= GOAL else 'MISSED'}")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_trial_speed", main))
