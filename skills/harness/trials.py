"""Scripted task trials on the simulated Stretch, as in the paper's Tables II and III.

One trial = a fresh :class:`~robot_io.sim.MockStretch` with a seeded, randomized scene (bed height,
blanket placement, limb pose and radius) and a seeded sensor, running one skill from the
paper's start condition. :func:`run_trial` returns one JSON-serializable record with the
skill's own verdict and the judge's ground truth (:mod:`robot_io.sim.judges`); the CLI in
``vfts-tasks`` runs many and prints a summary like the paper's tables, with how
often the skill's own verdict was wrong.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, replace
from typing import Callable, Iterable, Literal, Mapping

import numpy as np

from robot_io import StretchDriver, WrenchSource
from robot_io.sim import MockConfig, MockStretch, SceneConfig, SimCameraConfig, SimSensorConfig
from robot_io.sim import ForceWatch, TruthLog, Verdict, judge, plan_wipe
from robot_io.wrench.error_figures import MAX_NOISE_SCALE
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.config import ConfigBase, check_fields

from controllers import SafetyConfig
from skills.blanket import cover_manikin, grasp_blanket
from skills.blanket_config import CoverConfig
from skills.limb import clean_limb
from skills.limb_config import CleaningConfig
from skills.result import SkillResult

#: Task names, in the order the summary prints them.
TASKS: tuple[str, ...] = ("grasp", "cover", "forearm", "thigh")

#: A record's ``verdict``: whose verdict is the trial's success. ``"world"``: the simulation's
#: judge (``judged``, ground truth); ``"skill"``: the skill's own (``result``; a real robot has
#: no judge, and its records log ``judged`` null).
VERDICT_WORLD = "world"
VERDICT_SKILL = "skill"

#: The safety monitor's force limit the skills run under by default (N): the most a run may
#: set (``TrialsConfig.force_limit`` only lowers it).
DEFAULT_FORCE_LIMIT: float = SafetyConfig().force_limit


@dataclass(frozen=True)
class TrialSettings(ConfigBase):
    """How trials are run.

    Attributes:
        noise_scale: scale of the simulated sensor's default error for ``gripper``
            (:func:`robot_io.default_error_std`: 1 is the paper's per-axis error, RMSE_F
            1.688 N as its Table I computes it; 0.577 (1/sqrt(3)) gives a Euclidean RMSE of
            1.688 N, for a reader who takes RMSE_F as the norm of the force error).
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
        check_trial_ranges("TrialSettings", self.noise_scale, self.latency_frames)

    def sensor(self) -> SimSensorConfig:
        """The simulated sensor's config for these settings."""
        cfg = SimSensorConfig.for_gripper(self.gripper).scaled(self.noise_scale)
        if self.latency_frames is not None:
            cfg = replace(cfg, latency_frames=int(self.latency_frames))
        return cfg


#: The most camera frames of estimate latency a trial runs: a second's worth (30 at
#: :data:`~robot_io.specs.CAMERA_RATE_HZ`), past which a skill only waits for estimates that
#: arrive after its own time limits.
MAX_LATENCY_FRAMES = round(CAMERA_RATE_HZ)


def check_trial_ranges(owner: str, noise_scale: float | None, latency_frames: int | None) -> None:
    """Raise ValueError naming ``owner``'s field when ``noise_scale`` is outside
    [0, :data:`MAX_NOISE_SCALE`] or ``latency_frames`` (camera frames) outside
    [0, :data:`MAX_LATENCY_FRAMES`] (None: not given, passes)."""
    if noise_scale is not None and not 0 <= noise_scale <= MAX_NOISE_SCALE:
        raise ValueError(f"{owner}.noise_scale must be in [0, {MAX_NOISE_SCALE:g}] (times the paper's error), "
                         f"got {noise_scale:g}")
    if latency_frames is not None and not 0 <= latency_frames <= MAX_LATENCY_FRAMES:
        raise ValueError(f"{owner}.latency_frames must be in [0, {MAX_LATENCY_FRAMES}] (camera frames at "
                         f"{CAMERA_RATE_HZ:g} Hz), got {latency_frames}")


@dataclass(frozen=True)
class TrialsConfig(ConfigBase):
    """A run of scripted trials, as ``vfts-tasks --config FILE`` reads it from YAML
    (keys as the command line's options, with underscores); every trial's log record holds the
    resolved config under ``"config"``, so a run can be repeated from its log.

    Attributes:
        trials: trials per task (>= 1; the paper: 10).
        tasks: the tasks, each once, from :data:`TASKS`.
        seed, latency_frames, gripper: as :class:`TrialSettings` (``latency_frames`` >= 1
            with ``estimator: vfts``: an estimate follows its frame).
        noise_scale: as :class:`TrialSettings`; None where it does not apply: a VFTS-Net run
            logs null (the simulated sensor's error is not its error), read back as 1.
        estimator: ``"sim"`` (the simulated VFTS-like sensor), ``"vfts"`` (VFTS-Net on the
            simulated camera, or with ``robot: stretch`` on the gripper's USB camera, with
            ``checkpoint``) or ``"netft"`` (the ATI Net F/T on the real robot's wrist).
        checkpoint: a VFTS-Net checkpoint (``estimator: vfts``).
        backend: ``"torch"`` or ``"onnx"`` (with ``onnx``, a model from ``vfts-export``).
        onnx: the ONNX model (``backend: onnx``).
        log: the JSON-lines log, appended to.
        robot: ``"mock"``, the simulated Stretch, or ``"stretch"``, the real one over
            stretch_body (no judge: a trial's success is the skill's own verdict).
        plan: a wipe plan file (YAML, :meth:`skills.wipe_plan.WipePlan.from_yaml`) for a
            cleaning task on the real robot (one limb per run).
        camera: the gripper camera's device (an index or a path; ``estimator: vfts`` on the
            real robot, where ``vfts-tasks`` requires it: index 0 is a Stretch's head camera).
        netft_host: the Net F/T's address (``estimator: netft``; default 192.168.1.1).
        force_limit: the safety monitor's force limit every task's skill runs under (N, > 0 and
            at most :data:`DEFAULT_FORCE_LIMIT`, 25 N: a run may lower it, never raise it; None:
            25 N). It must stay above the forces the requested tasks' skills work at
            (:func:`skill_forces`).
    """

    trials: int = 10
    tasks: tuple[str, ...] = TASKS
    seed: int = 0
    noise_scale: float | None = 1.0
    latency_frames: int | None = None
    gripper: Literal["tendon", "pneumatic"] | None = None
    estimator: Literal["sim", "vfts", "netft"] = "sim"
    checkpoint: str | None = None
    backend: Literal["torch", "onnx"] = "torch"
    onnx: str | None = None
    log: str = "logs/tasks.jsonl"
    robot: Literal["mock", "stretch"] = "mock"
    plan: str | None = None
    camera: int | str | None = None
    netft_host: str | None = None
    force_limit: float | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.force_limit is not None and not 0 < self.force_limit <= DEFAULT_FORCE_LIMIT:  # NaN fails too
            raise ValueError(f"TrialsConfig.force_limit must be > 0 and at most the library's default, "
                             f"{DEFAULT_FORCE_LIMIT:g} N (a run may lower the limit, not raise it), got {self.force_limit:g}")
        if self.trials < 1:
            raise ValueError(f"TrialsConfig.trials must be at least 1, got {self.trials}")
        if not self.tasks:
            raise ValueError(f"TrialsConfig.tasks is empty; choose from {', '.join(TASKS)}")
        unknown = [t for t in self.tasks if t not in TASKS]
        if unknown:
            raise ValueError(f"TrialsConfig.tasks: unknown task(s) {', '.join(unknown)}; choose from {', '.join(TASKS)}")
        twice = sorted({t for t in self.tasks if self.tasks.count(t) > 1})
        if twice:
            raise ValueError(f"TrialsConfig.tasks names {', '.join(twice)} more than once; give each task once")
        if self.seed < 0:
            raise ValueError(f"TrialsConfig.seed must be >= 0, got {self.seed}")
        if self.noise_scale is not None and self.noise_scale < 0:
            raise ValueError(f"TrialsConfig.noise_scale must be >= 0, got {self.noise_scale}")
        if self.latency_frames is not None and self.latency_frames < 0:
            raise ValueError(f"TrialsConfig.latency_frames must be >= 0, got {self.latency_frames}")
        check_trial_ranges("TrialsConfig", self.noise_scale, self.latency_frames)

    def check_run(self) -> None:
        """Raise ValueError naming the fields when they do not make a run together.

        Kept out of ``__post_init__`` so that a config file may leave a part to the command line
        (e.g. ``estimator: vfts`` in the file, ``--checkpoint`` given when it runs); the CLI
        checks the resolved config with it once.
        """
        vfts = self.estimator == "vfts"
        if vfts and self.checkpoint is None:
            raise ValueError("TrialsConfig.estimator vfts needs TrialsConfig.checkpoint (a VFTS-Net checkpoint file)")
        if self.backend == "onnx" and self.onnx is None:
            raise ValueError("TrialsConfig.backend onnx needs TrialsConfig.onnx (a model written by vfts-export)")
        if self.onnx is not None and self.backend != "onnx":
            raise ValueError("TrialsConfig.onnx is read only by TrialsConfig.backend onnx; add TrialsConfig.backend "
                             "onnx (or drop TrialsConfig.onnx)")
        if vfts and self.latency_frames is not None and self.latency_frames < 1:
            raise ValueError(f"TrialsConfig.latency_frames must be >= 1 with TrialsConfig.estimator vfts (an estimate "
                             f"follows its frame), got {self.latency_frames}")
        if self.checkpoint is not None and not vfts:
            raise ValueError("TrialsConfig.checkpoint is read only by TrialsConfig.estimator vfts; add "
                             "TrialsConfig.estimator vfts (or drop TrialsConfig.checkpoint)")
        if self.netft_host is not None and self.estimator != "netft":
            raise ValueError("TrialsConfig.netft_host is read only by TrialsConfig.estimator netft")
        safety = self.safety()
        for task in self.tasks:
            for name, force in skill_forces(task).items():
                if force >= safety.force_limit:
                    raise ValueError(f"TrialsConfig.force_limit {safety.force_limit:g} N is at or below the {name} "
                                     f"({force:g} N) the {task} task's skill works at: the monitor would stop the "
                                     "robot before the skill could reach it")
        if self.robot == "stretch":
            self._check_real_robot()
        else:
            if self.estimator == "netft":
                raise ValueError("TrialsConfig.estimator netft reads the ATI Net F/T on the real robot; "
                                 "give TrialsConfig.robot stretch (the simulated robot has its own sensor)")
            for name in ("plan", "camera"):
                if getattr(self, name) is not None:
                    raise ValueError(f"TrialsConfig.{name} is read only with TrialsConfig.robot stretch (the simulation "
                                     f"{'plans the wipe from its scene' if name == 'plan' else 'renders its own camera'})")

    def _check_real_robot(self) -> None:
        """The checks of a run on the real robot (``robot: stretch``)."""
        if self.estimator == "sim":
            raise ValueError("TrialsConfig.estimator sim is the simulated sensor, which TrialsConfig.robot stretch does "
                             "not have; give TrialsConfig.estimator vfts with TrialsConfig.checkpoint (the visual sensor "
                             "on the gripper camera) or TrialsConfig.estimator netft (the ATI Net F/T)")
        if self.noise_scale not in (None, 1.0):
            raise ValueError("TrialsConfig.noise_scale scales the simulated sensor's error; TrialsConfig.robot stretch "
                             "has none to scale")
        if self.latency_frames is not None:
            raise ValueError("TrialsConfig.latency_frames delays estimates on the simulated clock; on "
                             "TrialsConfig.robot stretch real time passes by itself")
        if self.gripper is not None:
            raise ValueError("TrialsConfig.gripper picks the simulated gripper; TrialsConfig.robot stretch has the one "
                             "it has (VFTS-Net reads the gripper its checkpoint was trained on)")
        if self.camera is not None and self.estimator != "vfts":
            raise ValueError("TrialsConfig.camera is read only by TrialsConfig.estimator vfts (the visual sensor)")
        cleaning = [t for t in self.tasks if t in ("forearm", "thigh")]
        if len(cleaning) > 1:
            raise ValueError("TrialsConfig.plan holds one limb's lines; run forearm and thigh separately on "
                             "TrialsConfig.robot stretch, each with its own TrialsConfig.plan")
        if cleaning and self.plan is None:
            raise ValueError(f"TrialsConfig.tasks {cleaning[0]} on TrialsConfig.robot stretch needs TrialsConfig.plan "
                             "(a YAML wipe plan: limb, and lines or across, odometry frame, m)")
        if self.plan is not None and not cleaning:
            raise ValueError("TrialsConfig.plan is read only by the cleaning tasks (forearm, thigh)")

    def safety(self) -> SafetyConfig:
        """The safety monitor's limits every skill of the run gets: the library's, with
        :attr:`force_limit` (N) when given."""
        return SafetyConfig() if self.force_limit is None else SafetyConfig(force_limit=self.force_limit)


def _default(function: Callable[..., object], name: str) -> float:
    return float(inspect.signature(function).parameters[name].default)


def skill_forces(task: str) -> dict[str, float]:
    """The forces (N) the skill of ``task`` works at with the defaults :func:`run_skill` runs
    it with, by the name the skill checks each under: a force limit must be above every one
    (the skill refuses to start otherwise, :meth:`controllers.SafetyConfig.check_force_setting`)."""
    if task == "grasp":
        return {"threshold": _default(grasp_blanket, "threshold")}
    if task == "cover":
        cover = CoverConfig()
        forces = {"threshold": _default(cover_manikin, "threshold"), "CoverConfig.probe_pull": cover.probe_pull}
        for name in ("force_threshold", "magnitude_threshold"):
            if getattr(cover.lower_stop, name) is not None:
                forces[f"CoverConfig.lower_stop.{name}"] = float(getattr(cover.lower_stop, name))
        return forces
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    contact = _default(clean_limb, "contact_force")
    wiping = replace(CleaningConfig().wiping, contact_force=contact)
    return {"contact_force": contact, "config.wiping.approach_force": float(wiping.approach_force_n)}


def trial_seed(base: int, task: str, index: int) -> int:
    """A seed for trial ``index`` of ``task`` that does not collide with other tasks' seeds."""
    return int(np.random.SeedSequence([base, TASKS.index(task), index]).generate_state(1)[0])


def make_robot(task: str, index: int, settings: TrialSettings) -> MockStretch:
    """The simulated robot for one trial, at the paper's start condition of ``task``
    (:func:`prepare`)."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    seed = trial_seed(settings.seed, task, index)
    scene = SceneConfig.randomized(np.random.default_rng(seed))
    robot = MockStretch(seed=seed, scene=scene, sensor=settings.sensor(),
                        config=MockConfig(camera=SimCameraConfig(gripper=settings.gripper)))
    prepare(task, robot)
    return robot


def prepare(task: str, robot: MockStretch) -> None:
    """Set the scene of ``task`` up as a person would before the paper's trials: the cover
    trials begin with the blanket in the gripper, the cleaning trials with a cloth in it and
    the limbs' markers freshly drawn."""
    if task == "cover":
        robot.hand_blanket()
    elif task != "grasp":
        if not robot.holding_cloth:
            robot.grasp_cloth()
        robot.world.reset_markers()


def run_skill(task: str, robot: MockStretch, sensor: WrenchSource | None = None,
              driver: StretchDriver | None = None, *, safety: SafetyConfig | None = None) -> SkillResult:
    """Run the skill of ``task`` with its defaults on a prepared robot; a cleaning task wipes the
    plan the scene gives (:func:`robot_io.sim.plan_wipe`). ``sensor``: the wrench source (None:
    the robot's own); ``driver``: what the skill commands (None: ``robot`` itself; e.g. a
    :class:`skills.harness.faults.FaultyDriver` around it); ``safety``: the safety monitor's
    limits (None: the library's, a 25 N force limit)."""
    on = robot if driver is None else driver
    if task == "grasp":
        return grasp_blanket(on, sensor=sensor, safety=safety)
    if task == "cover":
        return cover_manikin(on, sensor=sensor, safety=safety)
    return clean_limb(on, plan_wipe(robot, task), sensor=sensor, safety=safety)


def run_task(task: str, robot: MockStretch, sensor: WrenchSource | None = None, *,
             safety: SafetyConfig | None = None) -> tuple[SkillResult, Verdict]:
    """:func:`run_skill`, then the judge's ground truth (:func:`robot_io.sim.judge`, with the
    peak true contact force over the run and, for a cleaning task, the wipe's true force error
    from a :class:`~robot_io.sim.TruthLog` read at the cycles of the skill's trace)."""
    watch = ForceWatch().attach(robot)
    truth = TruthLog().attach(robot) if task not in ("grasp", "cover") else None
    result = run_skill(task, robot, sensor, safety=safety)
    return result, judge(task, robot, watch, result=result, truth=truth)


#: Builds the wrench source a trial's skill reads from its robot (None: the robot's own sensor).
SensorFactory = Callable[[MockStretch], WrenchSource]


def run_trial(
    task: str, index: int, settings: TrialSettings = TrialSettings(), sensor: SensorFactory | None = None, *,
    safety: SafetyConfig | None = None,
) -> dict[str, object]:
    """Run trial ``index`` of ``task`` and return its log record (JSON-serializable): the
    skill's own ``result`` and the judge's ground truth ``judged``.

    ``sensor`` builds the wrench source from the trial's robot, e.g. a
    :class:`~estimator.deployment.live.VisualWrenchSensor` on the simulated camera; by default the skill
    reads the simulated VFTS-like sensor the robot carries. ``safety``: the safety monitor's
    limits the skill runs under (None: the library's; ``vfts-tasks --force-limit`` lowers the
    force limit, :meth:`TrialsConfig.safety`).
    """
    robot = make_robot(task, index, settings)
    result, verdict = run_task(task, robot, sensor(robot) if sensor is not None else None, safety=safety)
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
        "judged": verdict.to_dict(),
        "verdict": VERDICT_WORLD,
    }


def verdict_of(record: Mapping[str, object]) -> str:
    """Whose verdict is the trial's success (:data:`VERDICT_WORLD` or :data:`VERDICT_SKILL`);
    records logged before the field were all simulated: the world's."""
    return str(record.get("verdict", VERDICT_WORLD))


def judged_success(record: Mapping[str, object]) -> bool:
    """The trial's success: the judge's verdict, or the skill's own where there is no judge (a
    real robot's records; records logged before judges, whose skills read the simulated
    world)."""
    judged = record.get("judged")
    source = judged if isinstance(judged, Mapping) else record["result"]
    return bool(source["success"])  # type: ignore[index]


def cleaned_of(record: Mapping[str, object]) -> float | None:
    """The trial's cleaned fraction (judge's, else the skill's in older records), or None."""
    for key in ("judged", "result"):
        part = record.get(key)
        if isinstance(part, Mapping):
            value = part.get("metrics", {}).get("cleaned_fraction")  # type: ignore[union-attr]
            if value is not None:
                return float(value)
    return None


def summarize(records: Iterable[dict[str, object]]) -> dict[str, dict[str, float]]:
    """Per task: trials, successes (the judge's; the skill's own in real-robot records, whose
    verdict is the skill's), the skill's own successes, false successes (the skill said done,
    the judge not) and false failures (the reverse) over the judged trials, ``skill_verdicts``
    (trials with no judge but the skill), and for cleaning tasks the mean cleaned fraction."""
    out: dict[str, dict[str, float]] = {}
    for rec in records:
        task = str(rec["task"])
        own = bool(rec["result"]["success"])  # type: ignore[index]
        true = judged_success(rec)
        s = out.setdefault(task, {"trials": 0, "successes": 0, "own_successes": 0, "false_successes": 0,
                                  "false_failures": 0, "skill_verdicts": 0, "cleaned_sum": 0.0, "cleaned_n": 0})
        s["trials"] += 1
        s["skill_verdicts"] += int(verdict_of(rec) == VERDICT_SKILL)
        s["successes"] += int(true)
        s["own_successes"] += int(own)
        s["false_successes"] += int(own and not true)
        s["false_failures"] += int(true and not own)
        cleaned = cleaned_of(rec)
        if cleaned is not None:
            s["cleaned_sum"] += cleaned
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
    """The summary as the paper's tables: true successes/trials and mean cleaned area per limb,
    beside how often the skill's own verdict was wrong (false successes, false failures).

    A task whose trials have only the skill's verdict (a real robot) prints ``n/a`` for the
    false successes and failures (they need a world to judge), and a line under the table says
    whose verdict the successes are."""
    lines = ["Task            | Success/Trials | Mean cleaned area | False success | False failure",
             "----------------|----------------|-------------------|---------------|--------------"]
    names = {"grasp": "Grasp Blanket", "cover": "Cover Manikin", "forearm": "Clean Forearm", "thigh": "Clean Thigh"}
    for task in TASKS:
        if task not in summary:
            continue
        s = summary[task]
        cleaned = "" if math.isnan(s["mean_cleaned"]) else f"{100 * s['mean_cleaned']:.1f} %"
        unjudged = s.get("skill_verdicts", 0) == s["trials"]
        wrong = ("n/a", "n/a") if unjudged else (s["false_successes"], s["false_failures"])
        lines.append(f"{names[task]:<16}| {s['successes']:>6}/{s['trials']:<7} | {cleaned:<17} | "
                     f"{wrong[0]:>13} | {wrong[1]:>13}")
    if any(s.get("skill_verdicts", 0) for s in summary.values()):
        lines.append("Success on the real robot is the skill's own verdict (no world to judge it: false "
                     "success/failure n/a)")
    return "\n".join(lines)
