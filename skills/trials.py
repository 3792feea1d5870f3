"""Scripted task trials on the simulated Stretch, as in the paper's Tables II and III.

One trial = a fresh :class:`~robot_io.MockStretch` with a seeded, randomized scene (bed height,
blanket placement, limb pose and radius) and a seeded sensor, running one skill from the
paper's start condition. :func:`run_trial` returns one JSON-serializable record; the CLI in
``examples/run_tasks.py`` runs many and prints a summary like the paper's tables.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Iterable

import numpy as np

from robot_io import MockConfig, MockStretch, SceneConfig, SimCameraConfig, SimSensorConfig, WrenchSource
from robot_io.typed_config import ConfigBase, check_fields

from .blanket import cover_manikin, grasp_blanket
from .limb import clean_limb
from .result import SkillResult

#: Task names, in the order the summary prints them.
TASKS: tuple[str, ...] = ("grasp", "cover", "forearm", "thigh")


@dataclass(frozen=True)
class TrialSettings(ConfigBase):
    """How trials are run.

    Attributes:
        noise_scale: scale of the simulated sensor's default error for ``gripper``
            (:func:`robot_io.default_error_std`: 1 is the paper's per-axis error, RMSE_F
            1.688 N as its Table I computes it; 0.577 the level of the defaults before, whose
            Euclidean RMSE is 1.688 N).
        latency_frames: frames of estimate latency (default: the simulated sensor's, 2).
        seed: base seed; trial ``i`` of a task uses a seed derived from (seed, task, i).
        gripper: the gripper the simulated camera shows (``"tendon"`` or ``"pneumatic"``), and
            whose error figures the simulated sensor takes; a VFTS-Net checkpoint reads the
            gripper it was trained on.
    """

    noise_scale: float = 1.0
    latency_frames: int | None = None
    seed: int = 0
    gripper: str = "tendon"

    def __post_init__(self) -> None:
        check_fields(self)

    def sensor(self) -> SimSensorConfig:
        """The simulated sensor's config for these settings."""
        cfg = SimSensorConfig.for_gripper(self.gripper).scaled(self.noise_scale)
        if self.latency_frames is not None:
            cfg = replace(cfg, latency_frames=int(self.latency_frames))
        return cfg


def trial_seed(base: int, task: str, index: int) -> int:
    """A seed for trial ``index`` of ``task`` that does not collide with other tasks' seeds."""
    return int(np.random.SeedSequence([base, TASKS.index(task), index]).generate_state(1)[0])


def make_robot(task: str, index: int, settings: TrialSettings) -> MockStretch:
    """The simulated robot for one trial, at the paper's start condition of ``task``."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    seed = trial_seed(settings.seed, task, index)
    scene = SceneConfig.randomized(np.random.default_rng(seed))
    robot = MockStretch(seed=seed, scene=scene, sensor=settings.sensor(),
                        config=MockConfig(camera=SimCameraConfig(gripper=settings.gripper)))
    if task == "cover":
        robot.hand_blanket()  # the paper's cover trials begin with the blanket in the gripper
    return robot


def _skill(task: str) -> Callable[..., SkillResult]:
    if task == "grasp":
        return grasp_blanket
    if task == "cover":
        return cover_manikin
    return lambda robot, **kw: clean_limb(robot, limb=task, **kw)


#: Builds the wrench source a trial's skill reads from its robot (None: the robot's own sensor).
SensorFactory = Callable[[MockStretch], WrenchSource]


def run_trial(
    task: str, index: int, settings: TrialSettings = TrialSettings(), sensor: SensorFactory | None = None
) -> dict[str, object]:
    """Run trial ``index`` of ``task`` and return its log record (JSON-serializable).

    ``sensor`` builds the wrench source from the trial's robot, e.g. a
    :class:`~estimator.live.VisualWrenchSensor` on the simulated camera; by default the skill
    reads the simulated VFTS-like sensor the robot carries.
    """
    robot = make_robot(task, index, settings)
    result = _skill(task)(robot, sensor=sensor(robot) if sensor is not None else None)
    scene = robot.scene
    return {
        "task": task,
        "trial": index,
        "seed": robot.seed,
        # the simulated sensor's error scale; null when another sensor (VFTS-Net) ran the skill
        "noise_scale": settings.noise_scale if sensor is None else None,
        "latency_frames": settings.sensor().latency_frames,
        "gripper": settings.gripper,
        "scene": {
            "bed_height": scene.bed_height,
            "blanket_top_x": scene.blanket_top_x,
            "limbs": {l.name: {"start": list(l.start), "end": list(l.end), "radius": [l.radius_start, l.radius_end]} for l in scene.limbs},
        },
        "result": result.to_dict(with_trace=False),
    }


def summarize(records: Iterable[dict[str, object]]) -> dict[str, dict[str, float]]:
    """Per task: trials, successes, and for cleaning tasks the mean cleaned fraction."""
    out: dict[str, dict[str, float]] = {}
    for rec in records:
        task = str(rec["task"])
        res = rec["result"]
        s = out.setdefault(task, {"trials": 0, "successes": 0, "cleaned_sum": 0.0, "cleaned_n": 0})
        s["trials"] += 1
        s["successes"] += int(bool(res["success"]))
        cleaned = res["metrics"].get("cleaned_fraction")
        if cleaned is not None:
            s["cleaned_sum"] += float(cleaned)
            s["cleaned_n"] += 1
    for s in out.values():
        n = s.pop("cleaned_n")
        total = s.pop("cleaned_sum")
        s["mean_cleaned"] = total / n if n else math.nan
    return out


def noise_range(records: Iterable[dict[str, object]]) -> tuple[float, float] | None:
    """The lowest and highest force noise at rest (N) the trials' skills measured at their tare
    (``metrics["noise_at_rest_n"]``), or None when no trial got that far."""
    values = [float(v) for rec in records
              if (v := rec["result"]["metrics"].get("noise_at_rest_n")) is not None]  # type: ignore[index, union-attr]
    return (min(values), max(values)) if values else None


def format_summary(summary: dict[str, dict[str, float]]) -> str:
    """The summary as the paper's tables: successes/trials, and mean cleaned area per limb."""
    lines = ["Task            | Success/Trials | Mean cleaned area", "----------------|----------------|------------------"]
    names = {"grasp": "Grasp Blanket", "cover": "Cover Manikin", "forearm": "Clean Forearm", "thigh": "Clean Thigh"}
    for task in TASKS:
        if task not in summary:
            continue
        s = summary[task]
        cleaned = "" if math.isnan(s["mean_cleaned"]) else f"{100 * s['mean_cleaned']:.1f} %"
        lines.append(f"{names[task]:<16}| {s['successes']:>6}/{s['trials']:<7} | {cleaned}")
    return "\n".join(lines)
