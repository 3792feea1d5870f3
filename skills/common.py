"""Pieces the skills share: argument checks, the tared base-frame wrench source, monitored
waits, relieving a contact after a failure, the trace.

The skills' contract for bad arguments, one for all: a value that is not a finite number, out
of range, or that cannot be safe (a threshold or contact force at or above the safety
monitor's force limit, a negative speed, a lift height the lift has no room for) raises
``ValueError`` (``TypeError`` for a wrong type) naming it, before the robot moves. Anything that
goes wrong once the robot runs ends the skill with a :class:`~skills.SkillResult` whose
``success`` is False and whose ``reason`` says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from controllers import CompensatedWrench, GravityCompensation, GuardedMoveResult, SafetyConfig, SafetyMonitor
from controllers.frames import TARE_SAMPLES
from controllers.retreat import DEFAULT_BACKOFF_M, back_off, halt
from controllers.hold_still import HeldStill, hold_still
from controllers.runtime import ControlAbort, base_frame_source, run_tare, tare_timeout, wait_for_estimate, wait_until_still
from controllers.safety import BACKOFF_REASONS, StopReason, exception_reason
from robot_io import StretchDriver, WrenchEstimate, WrenchSource
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.validation import check_number
from robot_io.wrench import NewEstimates

from .reasons import SkillReason
from .result import SkillResult, TracePoint


# --------------------------------------------------------------------------------------- arguments
def check_positive(name: str, value: object) -> float:
    """``value`` as a finite float > 0, or ValueError naming ``name``."""
    return check_number(name, value, positive=True)


def check_nonneg(name: str, value: object) -> float:
    """``value`` as a finite float >= 0, or ValueError naming ``name``."""
    return check_number(name, value, nonneg=True)


def check_force(name: str, value: object, safety: SafetyConfig) -> float:
    """A force setting (N): finite, > 0 and below the monitor's force limit, or ValueError."""
    return safety.check_force_setting(name, value)  # type: ignore[arg-type]


def check_speed(name: str, value: object, robot: StretchDriver, joint: str) -> float:
    """A speed (joint units/s): finite, > 0 (the skill picks the direction; a negative speed is
    refused, not flipped) and within ``joint``'s max speed, or ValueError."""
    v = check_number(name, value)
    if v <= 0:
        raise ValueError(f"{name} must be > 0 {robot.spec(joint).unit}/s (the skill chooses the direction), got {v:g}")
    limit = robot.spec(joint).max_speed
    if v > limit:
        raise ValueError(f"{name} = {v:g} {robot.spec(joint).unit}/s exceeds the {joint}'s max speed {limit:g}")
    return v


def check_count(name: str, value: object, minimum: int) -> int:
    """An int >= ``minimum``, or ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an int >= {minimum}, got {value!r}")
    return int(value)


def check_lift_room(name: str, robot: StretchDriver, up: float) -> None:
    """ValueError unless the lift can rise ``up`` (m) above its present height."""
    lift = robot.get_status().position("lift")
    upper = robot.spec("lift").upper
    if lift + up > upper + 1e-9:
        raise ValueError(f"{name} = {up:g} m: the lift is at {lift:.3f} m and can rise only to {upper:g} m "
                         f"({upper - lift:.3f} m of room)")


def check_common(robot: StretchDriver, sensor: WrenchSource | None, safety: SafetyConfig | None,
                 gravity: GravityCompensation | None) -> SafetyConfig:
    """Check the arguments every skill takes; return the safety config in force."""
    if not isinstance(robot, StretchDriver):
        raise TypeError(f"robot must be a StretchDriver, got {type(robot).__name__}")
    if sensor is not None and not callable(getattr(sensor, "read", None)):
        raise TypeError(f"sensor must have a read() method returning WrenchEstimate or None, got {type(sensor).__name__}")
    if safety is not None and not isinstance(safety, SafetyConfig):
        raise TypeError(f"safety must be a SafetyConfig, got {type(safety).__name__}")
    if gravity is not None and not isinstance(gravity, GravityCompensation):
        raise TypeError(f"gravity must be a GravityCompensation, got {type(gravity).__name__}")
    return safety or SafetyConfig()


#: How much wider (m) than an empty closed grasp a closed gripper must report for something to
#: lie between its fingertips (a pinched blanket's edge gives about a centimetre).
HELD_MARGIN_M = 0.003
#: Wider than this (m) a gripper is open, not closed on a blanket.
HELD_APERTURE_MAX_M = 0.03


def holds_something(aperture_m: float, empty_closed_aperture_m: float = 0.0) -> bool:
    """Whether a closed gripper whose fingertip gap reads ``aperture_m`` (m) holds something:
    wider than an empty grasp (``empty_closed_aperture_m`` + :data:`HELD_MARGIN_M`), narrower
    than an open gripper (:data:`HELD_APERTURE_MAX_M`)."""
    return empty_closed_aperture_m + HELD_MARGIN_M < aperture_m < HELD_APERTURE_MAX_M


#: Control period of the skills' own loops (s): one per camera frame, so one per new estimate.
PERIOD = 1 / CAMERA_RATE_HZ


#: Standard deviations of the force noise at rest that must fit between a skill's working
#: force and the force limit, else it refuses before moving (docs/controllers.md).
NOISE_SIGMAS = 3.0

#: The force noise at rest (N, the norm of the tare's per-axis spread) the skills' averaging
#: times are set for (about the paper's error); a noisier estimate averages ``(noise / this)²``
#: times as long (:meth:`SkillContext.averaging_time`).
REFERENCE_NOISE_N = 3.0
#: The longest tare, as a multiple of its samples at the paper's error (4: 8 s instead of 2 s).
LONGEST_TARE_FACTOR = 4.0


@dataclass
class SkillContext:
    """The robot, a tared base-frame wrench source, the safety monitor and the growing trace."""

    robot: StretchDriver
    source: CompensatedWrench
    monitor: SafetyMonitor
    trace: list[TracePoint] = field(default_factory=list)
    phase: str = "start"
    t0: float = 0.0
    #: the last motion toward a contact (joint rates per unit travel), backed off on a failure
    approach: Mapping[str, float] | None = None
    backoff: float = DEFAULT_BACKOFF_M
    #: distance backed off after failures so far (m)
    backed_off: float = 0.0
    backoff_detail: str = ""
    #: the force noise at rest (N, norm of the tare's per-axis spread); None before the tare
    noise: float | None = None

    @classmethod
    def open(
        cls,
        robot: StretchDriver,
        sensor: WrenchSource | None,
        safety: SafetyConfig | None = None,
        gravity: GravityCompensation | None = None,
    ) -> "SkillContext":
        """Wrap ``sensor`` (default: the robot's own; a sensor-frame source) into a
        gravity-compensated (default: the URDF's gripper load) base-frame source
        (:func:`controllers.runtime.base_frame_source`) under a monitor; :meth:`tare` tares it."""
        sensor = sensor if sensor is not None else robot.wrench_sensor
        if sensor is None:
            raise ValueError("no wrench source: pass sensor=... (this robot carries none)")
        # the wrist moves between phases (clean_limb turns the cloth down): without gravity
        # compensation the gripper's weight change (up to 5 N) would read as force
        source = base_frame_source(sensor, robot, "sensor", gravity, default_gravity=True)
        return cls(robot, source, SafetyMonitor(robot, safety), t0=robot.now())  # type: ignore[arg-type]

    def wait_for_estimate(self, timeout: float = 1.0) -> None:
        """Wait, at rest, for the first fresh estimate: nothing moves before one arrived.

        Raises :class:`~controllers.runtime.ControlAbort` with ``no_estimate`` (none ever arrived) or
        ``stale_estimate`` (only old ones) after ``timeout`` s of driver time."""
        self.phase = "wait for estimate"
        stale_timeout = self.monitor.config.stale_timeout

        def fresh(est: WrenchEstimate) -> bool:  # arrived lately (its delay is the tare's to judge)
            arrived = est.arrived if est.arrived is not None else est.t
            return not est.stale and est.invalid is None and self.robot.now() - arrived <= stale_timeout

        got = wait_for_estimate(self.robot, self.source.source.read, poll=PERIOD / 4, timeout=timeout, accept=fresh)
        if got.estimate is not None:
            self.monitor.received = True
            return
        self.robot.stop()
        if not got.seen:
            raise ControlAbort(StopReason.NO_ESTIMATE, f"no estimate arrived within {timeout} s; the robot did not move")
        flag = None if got.last is None else got.last.invalid
        reason = (StopReason.STALE_ESTIMATE if flag is None
                  else StopReason.INVALID_IMAGE if flag.startswith("image") else StopReason.INVALID_ESTIMATE)
        raise ControlAbort(reason, f"no fresh, valid estimate within {timeout} s (last: {flag or 'old'}); "
                                 "the robot did not move")

    def tare(self, n: int = TARE_SAMPLES, working_force: float | None = None) -> None:
        """Zero the wrench at the present pose (at rest, out of contact), on the mean of ``n``
        new estimates (default :data:`TARE_SAMPLES`), or more for a noisy estimate.

        The tare's spread is the noise at rest (:attr:`noise`); when it exceeds
        :data:`REFERENCE_NOISE_N` the tare is taken again over ``(noise / 3 N)²`` times as many
        estimates (at most :data:`LONGEST_TARE_FACTOR` times), since its own error stays in
        every later reading.

        With ``working_force`` (N, the force the skill will press or pull with), refuse a
        sensor too noisy for the skill: :class:`~controllers.runtime.ControlAbort` with
        ``estimate_too_noisy`` when
        :data:`NOISE_SIGMAS` standard deviations of the force magnitude's noise at rest (the
        tare's spread) would reach the safety monitor's force limit from that force, since the
        monitor would then stop the skill on noise alone. Nothing has moved at that point."""
        self.phase = "tare"
        self._tare_once(n)
        longer = self.averaging_samples(n)
        if longer > n:
            self._tare_once(longer)
            n = longer
        if working_force is not None and self.noise is not None:
            sigma = self.noise
            room = self.monitor.config.force_limit - working_force
            if NOISE_SIGMAS * sigma > room:
                self.robot.stop()
                raise ControlAbort(SkillReason.ESTIMATE_TOO_NOISY,
                                 f"the force estimate's noise at rest is {sigma:.1f} N (spread of {n} estimates); "
                                 f"{NOISE_SIGMAS:g} times that exceeds the {room:.1f} N between the working force "
                                 f"({working_force:g} N) and the force limit ({self.monitor.config.force_limit:g} N): "
                                 "the robot did not move")

    def _tare_once(self, n: int) -> None:
        tare = run_tare(self.robot, self.monitor, lambda: self.source.tare(n=n, timeout=tare_timeout(n, PERIOD)),
                        self.source.source)
        if tare.spread is not None:
            self.noise = float(np.linalg.norm(tare.spread[:3]))

    def averaging_samples(self, n: int) -> int:
        """How many estimates to average where ``n`` suffice at the paper's error: ``n`` times
        ``(noise / REFERENCE_NOISE_N)²``, at least ``n``, at most :data:`LONGEST_TARE_FACTOR`
        times ``n``."""
        return int(round(n * self.averaging_time(1.0, LONGEST_TARE_FACTOR)))

    def averaging_time(self, base: float, longest: float) -> float:
        """How long (s) to average at rest where ``base`` s suffice at the paper's error:
        ``base`` times ``(noise / REFERENCE_NOISE_N)²`` (the noise measured by the tare), at least
        ``base`` and at most ``longest``; ``base`` before a tare."""
        if self.noise is None:
            return base
        return float(min(longest, max(base, base * (self.noise / REFERENCE_NOISE_N) ** 2)))

    def sample(self) -> np.ndarray | None:
        """Read the source, check safety (raising :class:`~controllers.runtime.ControlAbort` on a
        trip), and record a trace point."""
        est = self._sample()
        return None if est is None else est.wrench

    def _sample(self) -> WrenchEstimate | None:
        est = self.source.read()
        status = self.robot.get_status()
        trip = self.monitor.check(est, status)
        if trip is not None:
            raise ControlAbort(trip.reason, trip.detail)
        pos = self.robot.kinematics.fk(status, "grasp_center").translation
        wrench = est.wrench if est is not None else np.full(6, np.nan)
        self.trace.append(TracePoint(self.robot.now(), tuple(wrench.tolist()), tuple(pos.tolist()), self.phase))
        return est

    def hold_still(self, settle: float, duration: float, minimum: float,
                   measure: Callable[[np.ndarray], float]) -> HeldStill:
        """Stand still for ``settle + duration`` s under the monitor, average the base-frame
        wrench (N, N·m) of the new estimates captured in the last ``duration`` s and confirm a
        contact when ``measure(mean wrench)`` reaches ``minimum`` (N):
        :func:`controllers.hold_still.hold_still`, one cycle per :data:`PERIOD`, each traced.

        Raises :class:`ControlAbort` on a safety trip, or with ``stale_estimate`` when no new
        estimate arrived."""
        estimates = NewEstimates()

        def cycle() -> tuple[WrenchEstimate | None, bool]:
            self.robot.sleep(PERIOD)
            est = self._sample()
            new = estimates.take(est) and not est.stale and est.invalid is None  # type: ignore[union-attr]
            return est, new

        held = hold_still(self.robot, cycle, lambda est: est.wrench, settle=settle, duration=duration,
                          minimum=minimum, measure=measure)
        if held.count == 0:
            self.robot.stop()
            raise ControlAbort(StopReason.STALE_ESTIMATE, f"{self.phase}: no new estimate within {duration} s at rest")
        return held

    def wait_until_stopped(self, timeout: float) -> None:
        """Sleep in control periods, under the monitor, until no joint moves
        (:class:`~controllers.runtime.ControlAbort` with ``timeout`` after ``timeout`` s)."""
        if not wait_until_still(self.robot, timeout, PERIOD, each=self.sample):
            self.robot.stop()
            raise ControlAbort("timeout", f"{self.phase}: still moving after {timeout} s")

    def add_guarded(self, result: GuardedMoveResult, phase: str, start: np.ndarray, motion: np.ndarray) -> None:
        """Append a guarded move's trace; the grasp-centre position is ``start`` plus its travel
        along the unit base-frame ``motion`` direction (exact for the prismatic joints). A cycle
        without an estimate records NaN. The move's own back-off counts as the skill's."""
        nan6 = (math.nan,) * 6
        for p in result.trace:
            pos = start + p.travel * motion
            self.trace.append(TracePoint(p.t, tuple(p.wrench) if p.wrench is not None else nan6, tuple(pos.tolist()), phase))
        self.backed_off += result.backed_off
        self.backoff_detail = result.backoff_detail or self.backoff_detail

    def relieve(self, reason: str) -> None:
        """After a failure (``reason``): stop and wait (bounded) until the robot is at rest; if
        it may be pressing, back the last approaching motion off by :attr:`backoff` without
        trusting the estimate (:func:`controllers.retreat.back_off`)."""
        if self.approach is not None and reason in BACKOFF_REASONS and self.backoff > 0:
            self.phase = "back off"
            res = back_off(self.robot, self.approach, self.backoff, period=PERIOD)
            self.backed_off += res.distance
            self.backoff_detail = res.detail
            return
        halt(self.robot, timeout=3.0, period=PERIOD)  # a driver error here: the failure is already reported

    def final_position(self) -> tuple[float, float, float] | None:
        """Grasp-centre position in the base frame (m) now, or None if the driver cannot say."""
        try:
            return tuple(self.grasp_position().tolist())  # type: ignore[return-value]
        except Exception:  # noqa: BLE001 - a failed driver: nothing to report
            return None

    def grasp_position(self) -> np.ndarray:
        """Grasp-centre position in the base frame (m)."""
        return self.robot.kinematics.fk(self.robot.get_status(), "grasp_center").translation

    def elapsed(self) -> float:
        """Driver time since the skill began (s)."""
        return self.robot.now() - self.t0

    def result(self, skill: str, ok: bool, reason: str, metrics: dict[str, object], error: str | None = None) -> SkillResult:
        """The skill's record: ``metrics`` plus ``backed_off_m``, ``noise_at_rest_n`` (the force
        noise its tare measured, N; once tared), ``estimate_delay`` (the delay from capture to
        arrival its tare measured: median, 95th percentile and spread in s) and ``error`` when
        given."""
        metrics = {**metrics, "backed_off_m": self.backed_off}
        if self.noise is not None:
            metrics["noise_at_rest_n"] = self.noise
        if self.monitor.delay is not None:
            metrics["estimate_delay"] = self.monitor.delay.to_dict()
        if self.backoff_detail:
            metrics["backoff_detail"] = self.backoff_detail
        if error:
            metrics["error"] = error
        return SkillResult(skill, ok, str(reason), self.elapsed(), metrics, tuple(self.trace), self.final_position())

    def run(self, skill: str, metrics: dict[str, object], body: Callable[[], SkillResult]) -> SkillResult:
        """Run a skill's ``body`` under the monitor's guard. A
        :class:`~controllers.runtime.ControlAbort` or an exception
        ends it with ``success=False`` and its reason, after relieving a possible contact
        (:meth:`relieve`); a ``KeyboardInterrupt`` stops the robot and propagates."""
        try:
            with self.monitor.guard():
                self.wait_for_estimate()
                return body()
        except ControlAbort as abort:
            self.relieve(abort.reason)
            return self.result(skill, False, abort.reason, metrics, abort.detail)
        except Exception as exc:  # noqa: BLE001 - the monitor stopped the robot; report, do not crash a trial run
            reason = exception_reason(exc)
            self.relieve(reason)
            return self.result(skill, False, reason, metrics, f"{type(exc).__name__}: {exc}")
