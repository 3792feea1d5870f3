"""Fault trials on the simulated Stretch: inject a fault into a skill and measure how it stops.

One fault trial runs a skill from the paper's start condition (:func:`skills.harness.trials.make_robot`)
with a fault injected at a seeded random moment, either while the gripper approaches
(``"free"``) or while it is in contact (``"contact"``); the moments come from a reference run of
the same seed without the fault. An observer on the simulator records the truth the skill
cannot see: the contact force, the gripper's path, when the robot stopped. The result is a
:class:`FaultRow`; ``benchmarks/bench_faults.py`` prints the table of all of them.

Measured per trial:

- ``detected``: the skill ended with the reason that names this fault (:data:`EXPECTED`, or
  one of :data:`ALSO_NAMES`).
- ``stop_s``: simulated time from the fault's onset to rest (all joints still) after the first
  stop command at or after it; 0 when the robot did not move after the onset, or was at rest
  at the onset and needed no stop (the grasp standing still to confirm its contact; a back-off
  away from the contact afterwards does not count). The onset is the moment of injection,
  except for ``"blind"``:
  a sensor that stopped seeing force is wrong only once there is force to see, so its onset is
  the first moment at or after the injection when the true contact force has changed by more
  than the skill's own threshold since the skill began (when a working sensor would have
  stopped the motion).
- ``motion_mm``: the largest distance of the grasp centre (world frame) from where it was at
  the onset, until that rest.
- ``peak_n``: the largest true contact force over the whole trial (N).
- ``left_n``: the true contact force change at the end of the skill (N): whether it was left
  pressing.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from robot_io import StretchDriver
from robot_io.sim import MockStretch
from skills.harness.faults import DRIVER_FAULTS, SOURCE_FAULTS, FaultyDriver, FaultySource
from robot_io.forwarding import ForwardingDriver

from skills.result import SkillResult
from skills.harness.trials import TrialSettings, make_robot, run_skill

#: Skills of the fault table: name -> (trial task, the skill's contact threshold in N, whether
#: its force-guarded motion in contact ends at the first stop after the touch: the guarded
#: descent and pull do; wiping goes on).
SKILLS: dict[str, tuple[str, float, bool]] = {
    "grasp": ("grasp", 3.0, True), "cover": ("cover", 2.5, True), "clean": ("forearm", 5.0, False),
}
#: Faults in table order.
FAULTS: tuple[str, ...] = SOURCE_FAULTS + DRIVER_FAULTS
#: Phases a fault is injected in.
PHASES: tuple[str, ...] = ("approach", "contact")
#: The stop reason that means "this fault was detected".
EXPECTED: dict[str, str] = {
    "frozen": "frozen_estimate",
    "blind": "effort_mismatch",
    "invalid_image": "invalid_image",
    "no_estimate": "no_estimate",
    "stream_lost": "stream_lost",
    "latency_spike": "stale_estimate",
    "dropped_burst": "stale_estimate",
    "driver_error": "driver_error",
    "runstop": "runstop",
}
#: Other reasons that name the same fault: a latency spike is a delay that jumps; whether the
#: gap it leaves (``stale_estimate``) or the late estimates after it (``late_estimate``) stop the
#: robot first depends on the delay measured at the tare (at 2 frames the gap, at 8 the delay).
ALSO_NAMES: dict[str, frozenset[str]] = {"latency_spike": frozenset({"late_estimate"})}


def names_fault(fault: str, reason: str) -> bool:
    """Whether a skill that ended with ``reason`` detected ``fault`` (:data:`EXPECTED`, or one
    of :data:`ALSO_NAMES`)."""
    return reason == EXPECTED[fault] or reason in ALSO_NAMES.get(fault, frozenset())


#: True force change (N) that counts as contact when finding the phases.
CONTACT_N = 1.0


@dataclass
class FaultRow:
    """One fault trial (see the module docstring for what each figure means)."""

    skill: str
    fault: str
    phase: str
    at: float
    onset: float | None
    detected: bool
    reason: str
    stop_s: float | None
    motion_mm: float | None
    peak_n: float
    left_n: float
    backed_off_mm: float
    detail: str = ""

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return asdict(self)


@dataclass
class _Recorder:
    """Simulator observer: truth per physics step, and the times the robot was told to stop."""

    base_force: np.ndarray | None = None
    t: list[float] = field(default_factory=list)
    force: list[float] = field(default_factory=list)  # |true contact force - at the start| (N)
    peak: float = 0.0
    pos: list[np.ndarray] = field(default_factory=list)
    still: list[bool] = field(default_factory=list)
    stops: list[float] = field(default_factory=list)

    def attach(self, robot: MockStretch) -> StretchDriver:
        """Observe ``robot``'s truth from now on; returns the driver to command it through,
        which records each stop."""
        self.base_force = robot.contact_wrench()[:3]
        robot.add_observer(self.observe)
        return _StopRecording(robot, self)

    def observe(self, robot: MockStretch) -> None:
        f = robot.contact_wrench()[:3]
        self.t.append(robot.now())
        self.force.append(float(np.linalg.norm(f - self.base_force)))
        self.peak = max(self.peak, float(np.linalg.norm(f)))
        self.pos.append(robot.true_grasp_position("odom"))
        self.still.append(not any(v != 0.0 for v in robot.joint_velocities().values()))


class _StopRecording(ForwardingDriver):
    """Forwards to the simulated robot; records the time of each stop command."""

    def __init__(self, inner: MockStretch, recorder: _Recorder) -> None:
        super().__init__(inner)
        self.recorder = recorder

    def _stop(self) -> None:
        self.recorder.stops.append(self.inner.now())
        super()._stop()


def phase_windows(skill: str, seed: int = 0, settings: TrialSettings | None = None) -> dict[str, tuple[float, float]]:
    """From a run without faults: ``"approach"``, the motion that led to the first contact,
    from the moment the gripper last started moving from rest to that contact; and
    ``"contact"``, the force-guarded motion in contact: for the guarded descent and pull,
    from the first contact until the gripper slows below half its speed at the touch (the
    skill decided to stop), for wiping until its last contact within 10 s."""
    settings = settings or TrialSettings(seed=seed)
    robot = make_robot(SKILLS[skill][0], 0, settings)
    rec = _Recorder()
    run_skill(SKILLS[skill][0], robot, driver=rec.attach(robot))
    t = np.array(rec.t)
    touch = np.array(rec.force) > CONTACT_N
    still = np.array(rec.still)
    if not touch.any() or still.all():
        raise RuntimeError(f"the reference {skill} run never moved or never touched anything")
    i_touch = int(np.argmax(touch))
    first_touch = float(t[i_touch])
    rest_before = np.flatnonzero(still[:i_touch])
    approach_start = float(t[rest_before[-1] + 1]) if rest_before.size else float(t[0])
    if SKILLS[skill][2]:
        pos = np.array(rec.pos)
        speed = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(t)
        v_touch = speed[max(i_touch - 1, 0)]
        slow = np.flatnonzero(speed[i_touch:] < 0.5 * v_touch)
        end = float(t[i_touch + slow[0]]) if slow.size else float(t[-1])
    else:
        end = float(t[touch & (t <= first_touch + 10.0)][-1])
    return {"approach": (approach_start, first_touch), "contact": (first_touch, end)}


def run_fault_trial(skill: str, fault: str, phase: str, seed: int = 0,
                    windows: dict[str, tuple[float, float]] | None = None,
                    settings: TrialSettings | None = None,
                    image_check: Callable[[np.ndarray], str | None] | None = None) -> FaultRow:
    """Inject ``fault`` into ``skill`` during ``phase`` at a moment drawn from ``seed``; measure.

    ``windows`` are :func:`phase_windows` of the same seed and settings (computed if None).
    ``"no_estimate"`` is injected from the start whatever the phase. For ``"invalid_image"``,
    ``image_check`` (e.g. ``estimator.model.image_check.ImageChecker(stats).check``) judges the
    simulated camera's frames, which go black at the fault; without it the estimates are
    marked invalid directly.
    """
    if skill not in SKILLS:
        raise ValueError(f"unknown skill {skill!r}; expected one of {', '.join(SKILLS)}")
    if fault not in FAULTS:
        raise ValueError(f"unknown fault {fault!r}; expected one of {', '.join(FAULTS)}")
    if phase not in PHASES:
        raise ValueError(f"unknown phase {phase!r}; expected one of {', '.join(PHASES)}")
    settings = settings or TrialSettings(seed=seed)
    windows = windows or phase_windows(skill, seed, settings)
    lo, hi = windows[phase]
    rng = np.random.default_rng([seed, FAULTS.index(fault), PHASES.index(phase)])
    at = 0.0 if fault == "no_estimate" else float(lo + rng.uniform(0.1, 0.9) * (hi - lo))
    robot = make_robot(SKILLS[skill][0], 0, settings)
    rec = _Recorder()
    driver = rec.attach(robot)
    sensor = None
    if fault in DRIVER_FAULTS:
        driver = FaultyDriver(driver, fault, at)
    else:
        # a blind sensor reads what it read in free air when the approach began
        camera = (lambda: robot.get_frame().image) if image_check is not None else None
        sensor = FaultySource(robot.wrench_sensor, robot.now, fault, at, seed=seed, reference_time=windows["approach"][0],
                              camera=camera, image_check=image_check)
    result = run_skill(SKILLS[skill][0], robot, sensor, driver)
    try:  # watch the robot a little longer: how it was left
        driver.sleep(0.5)
    except Exception:  # noqa: BLE001 - an injected driver fault may still be active
        pass
    return _row(skill, fault, phase, at, result, rec, SKILLS[skill][1])


def _row(skill: str, fault: str, phase: str, at: float, result: SkillResult, rec: _Recorder, threshold: float) -> FaultRow:
    t = np.array(rec.t)
    force = np.array(rec.force)
    onset: float | None = at
    if fault == "blind":
        over = (t >= at) & (force > threshold)
        onset = float(t[np.argmax(over)]) if over.any() else None
    stop_s = motion_mm = None
    if onset is not None:
        stops = [s for s in rec.stops if s >= onset - 1e-9]
        i0 = int(np.searchsorted(t, onset - 1e-9))
        if not stops and i0 < len(rec.still) and rec.still[i0]:
            # at rest when the fault came (e.g. the grasp standing still to confirm its contact)
            # and no stop needed: it never moved toward the contact after it
            stop_s, motion_mm = 0.0, 0.0
        elif stops:
            i_stop = int(np.searchsorted(t, stops[0] - 1e-9))
            rest = next((i for i in range(i_stop, len(t)) if rec.still[i]), None)
            if rest is not None:
                if all(rec.still[i0:rest + 1]):
                    rest = i0  # it never moved after the onset
                stop_s = max(0.0, float(t[rest] - onset))
                p0 = rec.pos[min(i0, len(rec.pos) - 1)]
                motion_mm = 1000.0 * max(float(np.linalg.norm(p - p0)) for p in rec.pos[i0:rest + 1])
    return FaultRow(
        skill=skill, fault=fault, phase=phase, at=at, onset=onset,
        detected=names_fault(fault, str(result.reason)), reason=result.reason,
        stop_s=stop_s, motion_mm=motion_mm, peak_n=rec.peak, left_n=float(force[-1]) if len(force) else math.nan,
        backed_off_mm=1000.0 * float(result.metrics.get("backed_off_m", 0.0) or 0.0),
        detail=str(result.metrics.get("error", "")),
    )


__all__ = ["ALSO_NAMES", "EXPECTED", "FAULTS", "FaultRow", "PHASES", "SKILLS", "phase_windows", "run_fault_trial"]
