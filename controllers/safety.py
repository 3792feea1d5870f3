"""The safety monitor every controller runs under.

It stops the robot and says why (a :class:`StopReason`, a string enum a log can count) when:

- the run-stop is engaged (``runstop``);
- no estimate has ever arrived within ``first_estimate_timeout`` of the start
  (``no_estimate``), or a source that delivered estimates returns None again (``stream_lost``);
- no new estimate has arrived for ``stale_timeout``, or the source flags its estimate stale
  (``stale_estimate``: a burst of dropped frames, a camera that stopped, a network that fell
  behind). A steady delay between capture and arrival is not staleness: the gap between
  arrivals is judged, not the age of the newest capture;
- the newest estimate's delay (capture to arrival) exceeds the one measured at the tare by
  more than the margin, or ``max_delay`` before a tare (``late_estimate``: the pipeline
  slowed down, so every decision would act on older news than the controller allows for);
- an estimate is not a finite 6-vector (``invalid_estimate``) or its source marked it unusable
  (``invalid_image`` for an image the model was not trained for, else ``invalid_estimate``);
- the force magnitude exceeds a limit (default 25 N, as in the authors' demos: ``force_limit``),
  on the mean of the newest three estimates (0.1 s), or on one estimate by half as much again;
- new estimates stop moving (``frozen_estimate``, :class:`~controllers.plausibility.FrozenDetector`);
- the motor efforts report a load the estimate does not explain (``effort_mismatch``,
  :class:`~controllers.effort_check.EffortCrossCheck`);
- a joint leaves its soft limits, or tighter task limits (``joint_limit``);
- the driver raises (``driver_error``, any :class:`~robot_io.DriverError`) or anything else
  does inside the controller (``exception``).

A vision-only robot has no other F/T safety, so the monitor judges the estimate it is given
and cross-checks it with the efforts; it never looks at a ground-truth sensor.

Typical use inside a controller::

    monitor = SafetyMonitor(robot)
    with monitor.guard():                 # any exception: robot stopped, trip recorded, re-raised
        while ...:
            est = source.read()
            trip = monitor.check(est)     # stops the robot itself on a trip
            if trip:
                return Result(stop_reason=trip.reason, ...)
"""

from __future__ import annotations

import contextlib
import math
from collections import deque
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from robot_io import JOINTS, DriverError, RobotStatus, RunstopError, StretchDriver, WrenchEstimate
from robot_io.util import numeric
from robot_io.util.reasons import Reason

from .delay import DelayStats
from .status_history import StatusHistory
from .effort_check import EffortCrossCheck
from .plausibility import FrozenDetector, sensor_frame_vectors
from .safety_config import SafetyConfig


class StopReason(Reason):
    """Why the robot was stopped. A ``str`` enum: each member equals its value (``"force_limit"``),
    so results and JSON logs hold the plain string."""

    FORCE_LIMIT = "force_limit"
    NO_ESTIMATE = "no_estimate"
    STREAM_LOST = "stream_lost"
    STALE_ESTIMATE = "stale_estimate"
    LATE_ESTIMATE = "late_estimate"
    INVALID_ESTIMATE = "invalid_estimate"
    INVALID_IMAGE = "invalid_image"
    FROZEN_ESTIMATE = "frozen_estimate"
    EFFORT_MISMATCH = "effort_mismatch"
    JOINT_LIMIT = "joint_limit"
    RUNSTOP = "runstop"
    DRIVER_ERROR = "driver_error"
    EXCEPTION = "exception"
    #: Not a trip: a tare measured a delay beyond ``SafetyConfig.max_delay``, so the
    #: controller refuses to move (:meth:`SafetyMonitor.set_delay`).
    ESTIMATE_TOO_LATE = "estimate_too_late"


#: Reasons that say the estimate cannot be trusted (a skill then backs off blind).
SENSOR_FAULTS = frozenset({StopReason.NO_ESTIMATE, StopReason.STREAM_LOST, StopReason.STALE_ESTIMATE,
                           StopReason.LATE_ESTIMATE, StopReason.INVALID_ESTIMATE, StopReason.INVALID_IMAGE,
                           StopReason.FROZEN_ESTIMATE, StopReason.EFFORT_MISMATCH})


#: Endings after which a controller backs off (it may be pressing, and cannot trust the
#: estimate to say it is not): the sensor faults, the force limit, the run-stop (reported: a
#: run-stopped robot cannot move), exceptions and driver errors.
BACKOFF_REASONS = frozenset(SENSOR_FAULTS | {StopReason.FORCE_LIMIT, StopReason.RUNSTOP, StopReason.EXCEPTION,
                                             StopReason.DRIVER_ERROR})


def exception_reason(exc: BaseException) -> StopReason:
    """``runstop`` for a command refused while run-stopped, ``driver_error`` for any other
    :class:`~robot_io.DriverError`, else ``exception``."""
    if isinstance(exc, RunstopError):
        return StopReason.RUNSTOP
    return StopReason.DRIVER_ERROR if isinstance(exc, DriverError) else StopReason.EXCEPTION


@dataclass(frozen=True)
class SafetyTrip:
    """Why the monitor stopped the robot: ``reason`` (a :class:`StopReason`), a human
    readable ``detail``, and the driver time ``t`` (s)."""

    reason: str
    detail: str
    t: float

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return {"reason": str(self.reason), "detail": self.detail, "t": self.t}


class SafetyMonitor:
    """Watches estimates and joint state; stops ``robot`` on the first violation.

    The first trip is kept in :attr:`trip`; later checks return it again without re-stopping.
    Whether the source has ever delivered an estimate is remembered across :meth:`reset`, so a
    source that goes quiet mid-skill reads ``stream_lost``, not ``no_estimate``; so is the delay
    measured at a tare (:meth:`set_delay`).
    """

    def __init__(self, robot: StretchDriver, config: SafetyConfig | None = None) -> None:
        self.robot = robot
        self.config = config or SafetyConfig()
        self.trip: SafetyTrip | None = None
        self._started = robot.now()
        self.received = False
        self._frozen = FrozenDetector(self.config.frozen) if self.config.frozen is not None else None
        self._efforts = (EffortCrossCheck.for_robot(robot, self.config.effort_check)
                         if self.config.effort_check is not None else None)
        self._forces: deque[tuple[float, np.ndarray]] = deque(maxlen=self.config.force_window)
        self._bounds: list[tuple[str, float, float, float, float]] | None = None
        #: the delay measured at the tare (:meth:`set_delay`), None before one
        self.delay: DelayStats | None = None
        # the newest capture seen: its time, when it arrived, its delay (s)
        self._newest: tuple[float, float, float] | None = None
        self._history = StatusHistory()

    @property
    def first_estimate_wait(self) -> float:
        """How long (s) a wait at rest for a stream's first estimate may take: the longest
        delay the controllers allow plus the longest gap between arrivals."""
        return self.config.max_delay + self.config.stale_timeout

    def delay_limit(self) -> float:
        """The largest delay (s) an estimate may have now: the tare's median plus the margin
        (at least four times its spread), or ``max_delay`` before a tare."""
        cfg = self.config
        if self.delay is None:
            return cfg.max_delay
        return self.delay.median + max(cfg.delay_margin, 4.0 * self.delay.spread)

    def set_delay(self, stats: DelayStats | None) -> None:
        """Take the delay measured at a tare (``None``: the source does not say, and the
        monitor keeps judging by ``max_delay``). Raises :class:`ValueError` naming it when it
        is beyond ``max_delay``: the caller refuses to move (nothing is stopped here)."""
        if stats is not None and stats.p95 > self.config.max_delay + 1e-9:
            raise ValueError(f"the estimates arrive {stats.describe()} after their capture, beyond the "
                             f"{1000 * self.config.max_delay:.0f} ms the controllers are built for "
                             "(SafetyConfig.max_delay; docs/hardware.md says how to shorten it)")
        self.delay = stats

    def reset(self) -> None:
        """Forget a trip, restart the freshness clock and re-reference the plausibility checks
        (before the next motion, with the robot at rest)."""
        self.trip = None
        self._started = self.robot.now()
        self._newest = None
        self._forces.clear()
        if self._frozen is not None:
            self._frozen.reset()
        if self._efforts is not None:
            self._efforts.reset()

    def check(self, estimate: WrenchEstimate | None, status: RobotStatus | None = None) -> SafetyTrip | None:
        """Check one estimate (any frame) and the joint state; on a violation stop and return the trip."""
        if self.trip is not None:
            return self.trip
        now = self.robot.now()
        cfg = self.config
        if status is None:
            status = self.robot.get_status()
        self._history.add(status)
        if status.runstop:
            return self._stop(StopReason.RUNSTOP, "the run-stop is engaged", now)
        if estimate is None:
            if self.received:
                return self._stop(StopReason.STREAM_LOST,
                                  "the wrench source returned no estimate after delivering some", now)
            if now - self._started > cfg.first_estimate_timeout:
                return self._stop(StopReason.NO_ESTIMATE,
                                  f"no estimate has ever arrived (waited {now - self._started:.3f} s, "
                                  f"limit {cfg.first_estimate_timeout:g} s)", now)
        else:
            self.received = True
            w = np.asarray(getattr(estimate, "wrench", None), dtype=float)
            if w.shape != (6,) or not np.isfinite(w).all():
                return self._stop(StopReason.INVALID_ESTIMATE, f"estimate is not a finite 6-vector: {w.tolist()}", now)
            flag = getattr(estimate, "invalid", None)
            if flag is not None:
                reason = StopReason.INVALID_IMAGE if str(flag).startswith("image") else StopReason.INVALID_ESTIMATE
                return self._stop(reason, f"the source marked the estimate invalid: {flag}", now)
            late = self._freshness(estimate, now)
            if late is not None:
                return self._stop(*late, now)
            detail = self._force_check(estimate.t, w[:3])
            if detail is not None:
                return self._stop(StopReason.FORCE_LIMIT, detail, now)
            if self._frozen is not None or self._efforts is not None:
                # back into the sensor frame with the state it was captured in, as
                # CompensatedWrench expressed it
                vectors = sensor_frame_vectors(estimate, self.robot.kinematics,
                                               self._history.at(estimate.t) or status)
                if vectors is not None:
                    w_s, v_s, cov_s = vectors
                    if self._frozen is not None:
                        std_s = np.sqrt(np.maximum(np.diag(cov_s), 0.0))  # what np.clip(., 0.0, None) calls
                        detail = self._frozen.update(estimate.t, estimate.seq, v_s, std_s)
                        if detail is not None:
                            return self._stop(StopReason.FROZEN_ESTIMATE, detail, now)
                    if self._efforts is not None:
                        # the measurement (raw), as the efforts are: a filter's lag on a fast
                        # change is not blindness, and a blind source's raw is blind as well
                        detail = self._efforts.update(status, v_s, estimate.t, estimate.seq, cov_s)
                        if detail is not None:
                            return self._stop(StopReason.EFFORT_MISMATCH, detail, now)
        joints = status.joints
        for joint, lo, hi, lo_tol, hi_tol in self._joint_bounds():
            p = joints[joint].position
            if not lo_tol <= p <= hi_tol:
                return self._stop(StopReason.JOINT_LIMIT, f"{joint} at {p:.4f} is outside [{lo:.4f}, {hi:.4f}]", now)
        return None

    def _freshness(self, estimate: WrenchEstimate, now: float) -> tuple[StopReason, str] | None:
        """Whether the stream is alive (new estimates keep arriving) and on time (their delay
        within :meth:`delay_limit`): None when it is, else the reason and detail to stop on."""
        cfg = self.config
        t = float(estimate.t)
        newest = self._newest
        if newest is None or t > newest[0]:
            # a source that does not say when it arrived is taken to have arrived at capture:
            # its age is judged, as a delay cannot be told apart from staleness without it
            arrived = getattr(estimate, "arrived", None)
            arrival = t if arrived is None else float(arrived)
            newest = self._newest = (t, arrival, max(0.0, arrival - t))
        _, arrival, delay = newest
        gap = now - arrival
        if estimate.stale or gap > cfg.stale_timeout:
            why = "the source marks it stale" if estimate.stale and gap <= cfg.stale_timeout else \
                f"limit {cfg.stale_timeout:g} s"
            return StopReason.STALE_ESTIMATE, (f"no new estimate for {gap:.3f} s ({why}; the newest was captured "
                                               f"{now - t:.3f} s ago)")
        limit = self.delay_limit()
        if delay > limit + 1e-9:
            measured = f"measured {1000 * self.delay.median:.0f} ms at the tare" if self.delay is not None \
                else "no tare measured it"
            return StopReason.LATE_ESTIMATE, (f"the newest estimate arrived {1000 * delay:.0f} ms after its capture, "
                                              f"over the {1000 * limit:.0f} ms allowed ({measured})")
        return None

    def _joint_bounds(self) -> list[tuple[str, float, float, float, float]]:
        """Per joint: the limits the monitor holds it to (the task's within the driver's soft
        limits, which do not change) and those widened by the tolerance; computed once."""
        if self._bounds is None:
            cfg = self.config
            tol = cfg.limit_tolerance
            bounds = []
            for joint in JOINTS:
                spec = self.robot.spec(joint)
                lo, hi = cfg.joint_limits.get(joint, (spec.lower, spec.upper))
                lo, hi = max(lo, spec.lower), min(hi, spec.upper)
                bounds.append((joint, lo, hi, lo - tol, hi + tol))
            self._bounds = bounds
        return self._bounds

    def _force_check(self, t: float, force: np.ndarray) -> str | None:
        """The force limit on the mean of the newest ``force_window`` estimates (an estimate
        read again is not counted twice), and on this one alone at ``spike_factor`` times it."""
        cfg = self.config
        f = numeric.norm(force)
        if f > cfg.spike_factor * cfg.force_limit:
            return f"|F| = {f:.2f} N of one estimate exceeds {cfg.spike_factor:g} x {cfg.force_limit:g} N"
        if not self._forces or self._forces[-1][0] != t:
            self._forces.append((t, np.array(force, dtype=float)))
        mean = numeric.norm(numeric.mean_rows([v for _, v in self._forces]))
        if mean > cfg.force_limit:
            n = len(self._forces)
            return f"|F| = {mean:.2f} N (mean of the newest {n} estimate{'s' if n > 1 else ''}) exceeds {cfg.force_limit} N"
        return None

    def fail(self, reason: str, detail: str) -> SafetyTrip:
        """Stop the robot for a reason found by the controller itself and record it."""
        return self._stop(reason, detail, self.robot.now())

    @contextlib.contextmanager
    def guard(self) -> Iterator["SafetyMonitor"]:
        """Run a block so that any exception stops the robot (and is recorded, then re-raised)."""
        try:
            yield self
        except BaseException as exc:
            try:
                self.robot.stop()
            finally:
                if self.trip is None:
                    self.trip = SafetyTrip(exception_reason(exc), f"{type(exc).__name__}: {exc}", self._safe_now())
            raise

    def _safe_now(self) -> float:
        try:
            return self.robot.now()
        except Exception:  # noqa: BLE001 - the clock itself may be what failed
            return math.nan

    def _stop(self, reason: str, detail: str, now: float) -> SafetyTrip:
        self.trip = SafetyTrip(reason, detail, now)
        try:
            self.robot.stop()
        except Exception as exc:  # noqa: BLE001 - the trip is kept; the failure to stop is told
            self.trip = SafetyTrip(reason, f"{detail} (and stopping failed: {type(exc).__name__}: {exc})", now)
        return self.trip
