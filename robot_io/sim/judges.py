"""Ground truth after a skill, from the simulated world: what a person watching would say.

A skill's own ``success`` is what its sensing can know (the trip, the aperture after closing,
the pull at the stop, the wiped path). The judges here read the simulated world instead, so a
trial can count how often a skill believed it succeeded when it did not (a false success) and
the reverse (a false failure). How hard a wipe truly pressed is scored the same way, from a
:class:`TruthLog` of the true contact force read at the cycles of the skill's own trace
(:func:`judge_wipe`, :func:`judge_clean_lines`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from controllers.trace import TracePoint
from controllers.wiping_result import APPROACH, LAW_PHASES, REVERSE
from skills.result import SkillResult

from .mock import MockStretch

#: What :func:`judge_clean` asks of a limb's marker by default (fraction cleaned).
MIN_CLEANED = 0.8


@dataclass(frozen=True)
class Verdict:
    """A judge's ground truth for one trial.

    Attributes:
        success: whether the task was done in the world.
        reason: ``"done"`` or what was not (e.g. ``"not_lifted"``, ``"not_covered"``).
        metrics: the world's figures behind it (e.g. ``cleaned_fraction``, ``peak_true_force_n``).
    """

    success: bool
    reason: str
    metrics: dict[str, object] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return {"success": bool(self.success), "reason": self.reason, "metrics": dict(self.metrics)}


class ForceWatch:
    """Records the largest true contact force (N, ‖F‖ of the contacts alone) over a run: attach
    with :meth:`attach` before the skill, read :attr:`peak_n` after."""

    def __init__(self) -> None:
        self.peak_n = 0.0

    def attach(self, robot: MockStretch) -> "ForceWatch":
        """Observe ``robot`` from now on (every physics step); returns self."""
        robot.add_observer(self._observe)
        return self

    def _observe(self, robot: MockStretch) -> None:
        w = robot.contact_wrench()
        f = math.sqrt(float(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]))
        if f > self.peak_n:
            self.peak_n = f


class TruthLog:
    """Records the simulation's truth at every physics step, the contact wrench (the contacts
    alone, without the gripper's weight) and the robot's configuration, to read them at a
    trace's times afterwards (:meth:`wrench_at`, :meth:`grasp_at`): attach with :meth:`attach`
    before the skill. A run is scored from outside this way, at the cycles its own trace names,
    the controller never seeing the truth."""

    def __init__(self) -> None:
        self._robot: MockStretch | None = None
        self._dt = 0.0
        self._steps: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # step -> (sensor-frame wrench, configuration)

    def attach(self, robot: MockStretch) -> "TruthLog":
        """Observe ``robot`` from now on (every physics step, and its state now); returns self."""
        self._robot = robot
        self._dt = float(robot.config.physics_dt)
        self._observe(robot)
        robot.add_observer(self._observe)
        return self

    def _observe(self, robot: MockStretch) -> None:
        # the configuration array is replaced, never changed in place, when a joint moves
        self._steps[round(robot.now() / self._dt)] = (robot.contact_wrench(), robot._q)

    def wrench_at(self, t: float) -> np.ndarray:
        """The true contact wrench (N, N·m, base frame) at driver time ``t`` (s): the state of
        the physics step a driver reading at ``t`` saw.

        Raises:
            KeyError: ``t`` is not a time this log observed (before :meth:`attach`).
        """
        w, q = self._state(t)
        r = self._robot.kinematics.sensor_to_base(q)  # type: ignore[union-attr]
        return np.concatenate([r @ w[:3], r @ w[3:]])

    def grasp_at(self, t: float, frame: str = "odom") -> np.ndarray:
        """Where the grasp centre truly was (m) at driver time ``t`` (s), in ``"odom"`` (the
        world) or ``"base"``.

        Raises:
            KeyError: as :meth:`wrench_at`.
        """
        return self._robot.kinematics.fk(self._state(t)[1], "grasp_center", frame).translation  # type: ignore[union-attr]

    def _state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if self._robot is None:
            raise KeyError("the truth log is not attached to a robot")
        step = round(t / self._dt)
        if step not in self._steps:
            raise KeyError(f"no physics step observed at t = {t} s (the log observes from its attach on)")
        return self._steps[step]


@dataclass(frozen=True)
class WipeTruth:
    """How one wipe went by the truth, at the cycles its law stepped on.

    Attributes:
        force_error: mean ``| ||F|| - k_F |`` (N) of the true contact force over those cycles
            in true contact (true ``||F||`` >= 0.5 k_F), None when there were none.
        contact_fraction: per pass with cycles, the fraction of its cycles in true contact.
    """

    force_error: float | None
    contact_fraction: list[float]


def judge_wipe(trace: Sequence[TracePoint], log: TruthLog, contact_force: float) -> WipeTruth:
    """Score one wipe's ``trace`` (:attr:`controllers.WipingResult.trace`, or one run of a skill's
    trace, whose phases carry a suffix) against the true contact force the ``log`` recorded: at
    each of the law's cycles (``"wipe"``, ``"reverse"``; a ``"reverse"`` ends its pass) the
    true ``||F||`` against ``contact_force`` (N), "in contact" from 0.5 of it, as the
    controller's own figures count its estimate (:class:`controllers.wiping_result.PassStats`)."""
    threshold = 0.5 * contact_force
    cycles, contact = [0], [0]
    errors: list[float] = []
    for p in trace:
        phase = p.phase.split(" ", 1)[0]
        if phase not in LAW_PHASES:
            continue
        true_w = log.wrench_at(p.t)
        tm = float(np.linalg.norm(true_w[:3]))
        cycles[-1] += 1
        if tm >= threshold:
            contact[-1] += 1
            errors.append(abs(tm - contact_force))
        if phase == REVERSE:
            cycles.append(0)
            contact.append(0)
    return WipeTruth(float(np.mean(errors)) if errors else None, [c / n for c, n in zip(contact, cycles) if n > 0])


def wiper_runs(trace: Sequence[TracePoint]) -> list[list[TracePoint]]:
    """A cleaning skill's trace cut into its wiper runs: each run begins with its approach (a
    point whose phase starts with ``"approach"`` after one that does not) and holds the points
    up to the next run's (those of the skill's own phases between runs are no law cycles)."""
    runs: list[list[TracePoint]] = []
    before = ""
    for p in trace:
        phase = p.phase.split(" ", 1)[0]
        if phase == APPROACH and before != APPROACH:
            runs.append([])
        if runs:
            runs[-1].append(p)
        before = phase
    return runs


def judge_clean_lines(result: SkillResult, log: TruthLog) -> list[WipeTruth]:
    """Per wiper run of a :func:`skills.clean_limb` result (one per entry of its
    ``metrics["lines"]``), :func:`judge_wipe` at its ``contact_force_n``; a run that ended
    before its approach traced anything has no figures."""
    runs = wiper_runs(result.trace)
    count = len(result.metrics.get("lines", ()))
    if len(runs) > count:
        raise ValueError(f"the skill's trace holds {len(runs)} wiper runs, its metrics {count} lines")
    k_f = float(result.metrics["contact_force_n"])
    judged = [judge_wipe(run, log, k_f) for run in runs]
    return judged + [WipeTruth(None, [])] * (count - len(runs))


def judge_grasp(robot: MockStretch, lift_height: float = 0.10) -> Verdict:
    """The blanket is held and was lifted by at least half of ``lift_height`` (m)."""
    state = robot.world.blanket_state()
    metrics: dict[str, object] = {"blanket_held": bool(state.grasped), "blanket_lifted_m": float(state.lifted_height)}
    if not state.grasped:
        return Verdict(False, "not_grasped", metrics)
    if state.lifted_height < 0.5 * lift_height:
        return Verdict(False, "not_lifted", metrics)
    return Verdict(True, "done", metrics)


def judge_cover(robot: MockStretch) -> Verdict:
    """The blanket was let go and lies over the manikin up to the cover line."""
    state = robot.world.blanket_state()
    covers = bool(robot.world.blanket_covers_target())
    metrics: dict[str, object] = {"blanket_held": bool(state.grasped), "edge_x_m": float(state.edge_x),
                                  "covers_target": covers}
    if state.grasped:
        return Verdict(False, "still_held", metrics)
    return Verdict(covers, "done" if covers else "not_covered", metrics)


def judge_clean(robot: MockStretch, limb: str, min_cleaned: float = MIN_CLEANED) -> Verdict:
    """At least ``min_cleaned`` of ``limb``'s marker is clean."""
    cleaned = float(robot.cleaned_fraction(limb))
    ok = cleaned >= min_cleaned
    return Verdict(ok, "done" if ok else "not_clean", {"cleaned_fraction": cleaned})


def judge(task: str, robot: MockStretch, watch: ForceWatch | None = None, *, result: SkillResult | None = None,
          truth: TruthLog | None = None) -> Verdict:
    """The judge of ``task`` (``"grasp"``, ``"cover"`` or a limb's name), with the watch's peak
    true force added to its metrics when one is given. For a limb, with the skill's ``result``
    and a :class:`TruthLog` ``truth`` attached before it ran, also the true force error of the wipe
    (:func:`judge_clean_lines`): ``lines_true_force_error_n`` per wiper run (None for a run
    with no cycle in true contact) and ``true_force_error_n``, their mean (None without any)."""
    if task == "grasp":
        v = judge_grasp(robot)
    elif task == "cover":
        v = judge_cover(robot)
    else:
        v = judge_clean(robot, task)
        if result is not None and truth is not None:
            errors = [line.force_error for line in judge_clean_lines(result, truth)]
            known = [e for e in errors if e is not None]
            v.metrics["lines_true_force_error_n"] = errors
            v.metrics["true_force_error_n"] = float(np.mean(known)) if known else None
    if watch is not None:
        v.metrics["peak_true_force_n"] = watch.peak_n
    return v
