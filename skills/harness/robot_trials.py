"""Scripted task trials on a real robot: no scene, no judge, the skill's own verdict.

On the simulated Stretch a trial's success is the judge's ground truth
(:func:`skills.harness.trials.run_trial`). A real robot has no world to ask: :func:`run_robot_trial`
runs one task's skill on a driver (e.g. :class:`robot_io.stretch.StretchBodyDriver`) with a
wrench source (the live visual sensor, :class:`estimator.deployment.live.VisualWrenchSensor`, or the
ATI Net F/T, :class:`robot_io.netft.NetFTClient`) and logs the skill's own verdict as the
trial's: ``judged`` null, ``verdict`` ``"skill"`` (:data:`~skills.harness.trials.VERDICT_SKILL`), so
:func:`~skills.harness.trials.summarize` counts it and :func:`~skills.harness.trials.format_summary` says so.

The operator sets the scene up before each trial (:data:`SCENE_SETUP`): a ``prompt`` callable
says what to set up and waits (default :func:`default_prompt`, ``input()``; None: no wait).
Cleaning needs the user's wipe plan (:class:`~skills.wipe_plan.WipePlan`, e.g. from a YAML
file with :meth:`~skills.wipe_plan.WipePlan.from_yaml`); the blanket tasks need none.

Fails safe: any exception or Ctrl-C during a trial stops the robot before it propagates (the
skills stop it too; this covers the prompt and the code around them).
"""

from __future__ import annotations

from typing import Callable

from controllers import SafetyConfig
from robot_io import StretchDriver, WrenchSource
from skills.wipe_plan import WipePlan

from skills.blanket import cover_manikin, grasp_blanket
from skills.limb import clean_limb
from skills.result import SkillResult
from skills.harness.trials import TASKS, VERDICT_SKILL

#: The tasks that wipe a limb (they need a :class:`WipePlan`).
CLEANING_TASKS: tuple[str, ...] = ("forearm", "thigh")

#: What the operator sets up before a trial of each task (the paper's start conditions).
SCENE_SETUP: dict[str, str] = {
    "grasp": "the blanket on the bed, the gripper open a few cm above its edge",
    "cover": "the blanket's corner in the gripper, the head of the bed ahead of the base",
    "forearm": "a cloth in the gripper, the forearm's marker freshly drawn, the plan's lines on it",
    "thigh": "a cloth in the gripper, the thigh's marker freshly drawn, the plan's lines on it",
}

#: Asks the operator and waits: called with what to set up (one line), returns when done.
Prompt = Callable[[str], object]


def default_prompt(message: str) -> None:
    """Print ``message`` and wait for Enter on the terminal (``input()``)."""
    input(f"{message}; reset the scene and press Enter ")


def run_robot_skill(task: str, driver: StretchDriver, sensor: WrenchSource | None = None,
                    plan: WipePlan | None = None, *, safety: SafetyConfig | None = None) -> SkillResult:
    """Run the skill of ``task`` with its defaults on ``driver``, reading ``sensor`` (None: the
    driver's own ``wrench_sensor``), under the safety monitor's limits ``safety`` (None: the
    library's, a 25 N force limit); a cleaning task wipes ``plan`` (required there, refused
    for the blanket tasks). Raises ValueError for an unknown task or a missing/extra plan."""
    check_plan(task, plan)
    if task == "grasp":
        return grasp_blanket(driver, sensor=sensor, safety=safety)
    if task == "cover":
        return cover_manikin(driver, sensor=sensor, safety=safety)
    assert plan is not None
    return clean_limb(driver, plan, sensor=sensor, safety=safety)


def check_plan(task: str, plan: WipePlan | None) -> None:
    """Raise ValueError unless ``task`` is known and has a plan exactly when it wipes a limb."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    if task in CLEANING_TASKS and plan is None:
        raise ValueError(f"task {task} wipes a limb: it needs a WipePlan (where to wipe, odometry frame, m)")
    if task not in CLEANING_TASKS and plan is not None:
        raise ValueError(f"task {task} takes no WipePlan (only {' and '.join(CLEANING_TASKS)} wipe)")
    if plan is not None and not isinstance(plan, WipePlan):
        raise TypeError(f"plan must be a WipePlan, got {type(plan).__name__}")


def run_robot_trial(
    task: str,
    index: int,
    driver: StretchDriver,
    sensor: WrenchSource | None = None,
    *,
    plan: WipePlan | None = None,
    prompt: Prompt | None = default_prompt,
    robot: str = "stretch",
    wrench_source: str | None = None,
    safety: SafetyConfig | None = None,
) -> dict[str, object]:
    """Run trial ``index`` of ``task`` on a real robot and return its log record
    (JSON-serializable).

    ``prompt`` (None: none) is asked first with what to set up (:data:`SCENE_SETUP`); then the
    skill runs (:func:`run_robot_skill`, under ``safety``; None: the library's limits). The record: ``task``, ``trial``, ``robot``, ``model``
    (the driver's ``model_name``, e.g. ``"SE3"``; None if it has none), ``wrench_source`` (a
    label; default the sensor's class name), ``plan`` (the wipe plan's data, cleaning only),
    ``result`` (the skill's, without its trace), ``judged`` None and ``verdict`` ``"skill"``.

    On any exception or ``KeyboardInterrupt`` the robot is told to stop before it propagates.
    """
    check_plan(task, plan)
    source = wrench_source or type(sensor if sensor is not None else driver.wrench_sensor).__name__
    try:
        if prompt is not None:
            prompt(f"{task} trial {index}: set up {SCENE_SETUP[task]}")
        result = run_robot_skill(task, driver, sensor, plan, safety=safety)
    except BaseException:
        _stop(driver)
        raise
    record: dict[str, object] = {
        "task": task,
        "trial": int(index),
        "robot": robot,
        "model": getattr(driver, "model_name", None),
        "wrench_source": source,
        "result": result.to_dict(with_trace=False),
        "judged": None,
        "verdict": VERDICT_SKILL,
    }
    if plan is not None:
        record["plan"] = plan.to_dict()
    return record


def _stop(driver: StretchDriver) -> None:
    """Tell the robot to stop, as well as it still can (the error that got here is the news)."""
    try:
        driver.stop()
    except Exception:  # noqa: BLE001 - a failed driver cannot be stopped any better
        pass


__all__ = ["CLEANING_TASKS", "Prompt", "SCENE_SETUP", "check_plan", "default_prompt", "run_robot_skill",
           "run_robot_trial"]
