"""The safety monitor every controller runs under.

It stops the robot and says why when: the force magnitude exceeds a limit (default 25 N, as in
the authors' demos), no fresh estimate arrived for longer than a timeout (default 0.2 s), an
estimate is NaN or infinite, a joint leaves its soft limits (or tighter task limits), or an
exception is raised inside the controller. A vision-only robot has no other F/T safety, so the
monitor judges the estimate it is given, never a ground-truth sensor.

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
from dataclasses import dataclass, field
from typing import Iterator, Mapping

import numpy as np

from robot_io import JOINTS, RobotStatus, StretchDriver, WrenchEstimate

#: Reasons a monitor trips, as they appear in results.
FORCE_LIMIT = "force_limit"
STALE_ESTIMATE = "stale_estimate"
INVALID_ESTIMATE = "invalid_estimate"
JOINT_LIMIT = "joint_limit"
EXCEPTION = "exception"
RUNSTOP = "runstop"


@dataclass(frozen=True)
class SafetyConfig:
    """Limits of the safety monitor.

    Attributes:
        force_limit: largest allowed ‖F‖ of an estimate (N).
        stale_timeout: longest allowed time without a fresh estimate (s): measured from the
            newest estimate's capture time, or from the start of monitoring before the first.
        joint_limits: tighter (lower, upper) limits per joint for the task (joint units); the
            driver's soft limits always apply too.
        limit_tolerance: slack on the soft limits (joint units) for sensor rounding.
    """

    force_limit: float = 25.0
    stale_timeout: float = 0.2
    joint_limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    limit_tolerance: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("force_limit", "stale_timeout"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"SafetyConfig.{name} must be a positive number, got {v!r}")
        for joint, lim in self.joint_limits.items():
            if joint not in JOINTS:
                raise ValueError(f"SafetyConfig.joint_limits: unknown joint {joint!r}")
            if len(lim) != 2 or not lim[0] < lim[1]:
                raise ValueError(f"SafetyConfig.joint_limits[{joint!r}] must be (lower, upper) with lower < upper, got {lim!r}")


@dataclass(frozen=True)
class SafetyTrip:
    """Why the monitor stopped the robot: ``reason`` (one of the constants above), a human
    readable ``detail``, and the driver time ``t`` (s)."""

    reason: str
    detail: str
    t: float

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return {"reason": self.reason, "detail": self.detail, "t": self.t}


class SafetyMonitor:
    """Watches estimates and joint state; stops ``robot`` on the first violation.

    The first trip is kept in :attr:`trip`; later checks return it again without re-stopping.
    """

    def __init__(self, robot: StretchDriver, config: SafetyConfig | None = None) -> None:
        self.robot = robot
        self.config = config or SafetyConfig()
        self.trip: SafetyTrip | None = None
        self._started = robot.now()

    def reset(self) -> None:
        """Forget a trip and restart the freshness clock (e.g. before the next motion)."""
        self.trip = None
        self._started = self.robot.now()

    def check(self, estimate: WrenchEstimate | None, status: RobotStatus | None = None) -> SafetyTrip | None:
        """Check one estimate (any frame) and the joint state; on a violation stop and return the trip."""
        if self.trip is not None:
            return self.trip
        now = self.robot.now()
        cfg = self.config
        if status is None:
            status = self.robot.get_status()
        if status.runstop:
            return self._stop(RUNSTOP, "the run-stop is engaged", now)
        if estimate is None:
            if now - self._started > cfg.stale_timeout:
                return self._stop(STALE_ESTIMATE, f"no estimate arrived within {cfg.stale_timeout} s", now)
        else:
            w = np.asarray(estimate.wrench, dtype=float)
            if w.shape != (6,) or not np.all(np.isfinite(w)):
                return self._stop(INVALID_ESTIMATE, f"estimate is not a finite 6-vector: {w.tolist()}", now)
            age = now - estimate.t
            if estimate.stale or age > cfg.stale_timeout:
                return self._stop(STALE_ESTIMATE, f"newest estimate is {age:.3f} s old (limit {cfg.stale_timeout} s)", now)
            f = float(np.linalg.norm(w[:3]))
            if f > cfg.force_limit:
                return self._stop(FORCE_LIMIT, f"|F| = {f:.2f} N exceeds {cfg.force_limit} N", now)
        tol = cfg.limit_tolerance
        for joint in JOINTS:
            p = status.position(joint)
            spec = self.robot.spec(joint)
            lo, hi = cfg.joint_limits.get(joint, (spec.lower, spec.upper))
            lo, hi = max(lo, spec.lower), min(hi, spec.upper)
            if not lo - tol <= p <= hi + tol:
                return self._stop(JOINT_LIMIT, f"{joint} at {p:.4f} is outside [{lo:.4f}, {hi:.4f}]", now)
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
                    self.trip = SafetyTrip(EXCEPTION, f"{type(exc).__name__}: {exc}", self._safe_now())
            raise

    def _safe_now(self) -> float:
        try:
            return self.robot.now()
        except Exception:  # noqa: BLE001 - the clock itself may be what failed
            return math.nan

    def _stop(self, reason: str, detail: str, now: float) -> SafetyTrip:
        self.robot.stop()
        self.trip = SafetyTrip(reason, detail, now)
        return self.trip
