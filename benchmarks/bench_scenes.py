"""The skills across the beds and bodies a lab meets: success per task and per scene range.

Each trial draws its scene from a seed over ranges a little wider than
``SceneConfig.randomized``'s (positions, bed height and limb pose as there, then):

- contact stiffness of the mattress and of the skin, each log-uniform over 200-4,000 N/m per
  contact sphere (a soft topper to a firm surface or table; default 800 and 1,500);
- bed height 0.45-0.75 m (default 0.60 +- 0.05);
- limb radii 0.7-1.4 times the default (one factor per trial, both limbs);
- blanket mass 0.5-2.5 kg, its tether stiffness in proportion (300 N/m per kg: a heavier
  blanket is a thicker weave);
- friction of mattress, skin and blanket, each 0.1-1.0;

and runs one skill from the paper's start condition on the simulated sensor at ``--noise-scale``
times the default error (default 1: the paper's per-axis error). It prints, per task: the
success rate, the mean cleaned area (limbs), the trials ending on the force limit and the
largest true contact force of any trial; then, per task and per range, success in the low,
middle and high third of that range (and the limbs' mean cleaned area there), so a failure can
be read as "too stiff", "too high", etc. A refused limb (``out_of_reach``: the lift cannot put
the cloth over it; ``estimate_too_noisy``) counts as nothing cleaned.
Seeds are drawn from ``--seed``: report a seed you did not tune on beside the one you did.

Run: python benchmarks/bench_scenes.py [--trials 12] [--tasks grasp,cover,forearm,thigh]
     [--seed 0] [--noise-scale 1] [--log scenes.jsonl]
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from robot_io.util.cli import OneLineParser, noise_scale, nonneg_int, positive_int, run_script  # noqa: E402
from _common import cpu_model  # noqa: E402

from robot_io.sim import MockConfig, MockStretch, SceneConfig, SimCameraConfig  # noqa: E402
from skills.harness.trials import TASKS, TrialSettings, prepare, run_task, trial_seed  # noqa: E402


@dataclass(frozen=True)
class Range:
    """One drawn scene parameter: its name in the table, its bounds and whether it is log-uniform."""

    name: str
    low: float
    high: float
    log: bool = False

    def draw(self, rng: np.random.Generator) -> float:
        """A value in [low, high] (log-uniform when ``log``)."""
        if self.log:
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        return float(rng.uniform(self.low, self.high))

    def third(self, value: float) -> int:
        """0, 1 or 2: which third of the range (in the drawing's own scale) holds ``value``."""
        f = (math.log(value / self.low) / math.log(self.high / self.low)) if self.log else \
            (value - self.low) / (self.high - self.low)
        return min(int(3 * f), 2)


RANGES: tuple[Range, ...] = (
    Range("mattress_stiffness", 200.0, 4000.0, log=True),
    Range("skin_stiffness", 200.0, 4000.0, log=True),
    Range("bed_height", 0.45, 0.75),
    Range("limb_scale", 0.7, 1.4),
    Range("blanket_mass", 0.5, 2.5),
    Range("friction", 0.1, 1.0),
)


def wide_scene(rng: np.random.Generator) -> tuple[SceneConfig, dict[str, float]]:
    """A scene drawn over :data:`RANGES` (see the module docstring) and the values drawn."""
    drawn = {r.name: r.draw(rng) for r in RANGES}
    base = SceneConfig.randomized(rng)
    k = drawn["limb_scale"]
    limbs = tuple(replace(lb, radius_start=lb.radius_start * k, radius_end=lb.radius_end * k) for lb in base.limbs)
    mu = drawn["friction"]
    scene = replace(base, mattress_stiffness=drawn["mattress_stiffness"], skin_stiffness=drawn["skin_stiffness"],
                    bed_height=drawn["bed_height"], limbs=limbs, blanket_mass=drawn["blanket_mass"],
                    tether_stiffness=300.0 * drawn["blanket_mass"], mattress_friction=mu, skin_friction=mu,
                    blanket_friction=mu)
    return scene, drawn


def run_scene_trial(task: str, index: int, settings: TrialSettings) -> dict[str, object]:
    """One trial of ``task`` on a wide scene drawn from (settings.seed, task, index); its record."""
    seed = trial_seed(settings.seed, task, index)
    scene, drawn = wide_scene(np.random.default_rng([seed, 7]))
    record: dict[str, object] = {"task": task, "trial": index, "seed": seed, "scene": drawn}
    try:
        robot = MockStretch(seed=seed, scene=scene, sensor=settings.sensor(),
                            config=MockConfig(camera=SimCameraConfig(gripper=settings.gripper)))
    except ValueError as exc:  # a scene the start pose cannot begin in
        record.update(success=False, reason="bad_start", error=str(exc), peak_force=0.0)
        return record
    prepare(task, robot)
    result, verdict = run_task(task, robot)
    record.update(success=bool(verdict.success), own_success=bool(result.success), reason=str(result.reason),
                  peak_force=verdict.metrics["peak_true_force_n"], cleaned=verdict.metrics.get("cleaned_fraction"),
                  error=result.metrics.get("error"))
    return record


def _summary(records: list[dict[str, object]], tasks: list[str]) -> str:
    lines = ["task    | success | mean cleaned | force_limit | peak true force (N) | other endings",
             "--------|---------|--------------|-------------|---------------------|--------------"]
    for t in tasks:
        rs = [r for r in records if r["task"] == t]
        ok = sum(bool(r["success"]) for r in rs)
        cleaned = [float(r["cleaned"]) for r in rs if r.get("cleaned") is not None]
        limit = sum(r["reason"] == "force_limit" for r in rs)
        other: dict[str, int] = {}
        for r in rs:
            if not r["success"] and r["reason"] != "force_limit":
                other[str(r["reason"])] = other.get(str(r["reason"]), 0) + 1
        mean = f"{100 * np.mean(cleaned):.1f} %" if cleaned else ""
        peak = max(float(r["peak_force"]) for r in rs)
        lines.append(f"{t:<8}| {ok:>3}/{len(rs):<3} | {mean:>12} | {limit:>11} | {peak:>19.1f} | "
                     + ", ".join(f"{k} {v}" for k, v in sorted(other.items())))
    return "\n".join(lines)


def _by_range(records: list[dict[str, object]], tasks: list[str]) -> str:
    lines = [f"{'range':<29}| {'task':<8}| low third | middle    | high third   (successes/trials, mean cleaned)"]
    for rg in RANGES:
        lo_hi = f"{rg.low:g}-{rg.high:g}"
        for t in tasks:
            cells = []
            for third in range(3):
                rs = [r for r in records if r["task"] == t and rg.third(float(r["scene"][rg.name])) == third]  # type: ignore[index]
                cell = f"{sum(bool(r['success']) for r in rs)}/{len(rs)}"
                cleaned = [float(r["cleaned"]) for r in rs if r.get("cleaned") is not None]
                if cleaned:
                    cell += f" {100 * np.mean(cleaned):3.0f}%"
                cells.append(cell)
            lines.append(f"{rg.name + ' ' + lo_hi:<29}| {t:<8}| {cells[0]:>9} | {cells[1]:>9} | {cells[2]:>9}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="bench_scenes", description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=positive_int, default=12, help="trials (scenes) per task")
    parser.add_argument("--tasks", default=",".join(TASKS), help=f"comma-separated tasks (default {','.join(TASKS)})")
    parser.add_argument("--seed", type=nonneg_int, default=0, help="seed the scenes are drawn from")
    parser.add_argument("--noise-scale", type=noise_scale, default=1.0,
                        help="the simulated sensor's error, times its default (1: the paper's per-axis error)")
    parser.add_argument("--log", type=Path, default=None, help="write one JSON line per trial here")
    args = parser.parse_args(argv)
    tasks = [t for t in args.tasks.split(",") if t]
    for t in tasks:
        if t not in TASKS:
            parser.error(f"unknown task {t!r}; choose from {', '.join(TASKS)}")
    if args.trials < 1:
        parser.error("--trials must be at least 1")
    settings = TrialSettings(noise_scale=args.noise_scale, seed=args.seed)
    print(f"CPU: {cpu_model()}; seed {args.seed}, noise x{args.noise_scale:g}, {args.trials} scenes per task")
    t0 = time.perf_counter()
    records = [run_scene_trial(t, i, settings) for t in tasks for i in range(args.trials)]
    if args.log is not None:
        with args.log.open("w", encoding="utf-8") as f:
            for r in records:
                f.write(json.dumps(r) + "\n")
    print(_summary(records, tasks))
    print()
    print(_by_range(records, tasks))
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_scenes", main))
