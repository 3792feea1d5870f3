"""The wipe's control cycle (:class:`WipeCycle`): the base-frame source and its tare, the tick,
reading the estimate and the status under the safety monitor, and the trace."""

from __future__ import annotations

from typing import Callable

import numpy as np

from robot_io import RobotStatus, StretchDriver, Tare, WrenchEstimate, WrenchSource
from robot_io.wrench import NewEstimates

from .frames import CompensatedWrench, GravityCompensation, collect_fresh
from .runtime import ControlAbort, base_frame_source, run_tare, tare_timeout, wait_for_estimate, wait_until_still
from .safety import SafetyMonitor, StopReason
from .tick import ControlTick, Overrun
from .trace import NO_WRENCH, TracePoint
from .wiping_config import WipingConfig

#: How long (s) the wipe waits for the robot to come to rest before its tare.
REST_TIMEOUT_S = 10.0


class _BaseTared:
    """A base-frame source with a base-frame tare applied."""

    def __init__(self, source: WrenchSource, tare: Tare) -> None:
        self.source = source
        self.tare_state = tare

    def read(self) -> WrenchEstimate | None:
        """The source's newest estimate less the tare; None before the first."""
        est = self.source.read()
        return None if est is None else self.tare_state.apply(est)


class WipeCycle:
    """One wipe's loop on ``robot``: every ``cfg.period`` s of driver time, read the base-frame
    source and the status, run ``monitor.check`` (a trip raises
    :class:`~controllers.runtime.ControlAbort`) and record a
    :class:`~controllers.trace.TracePoint`.

    Attributes:
        t0: driver time at the start (s).
        source: the tared base-frame source (after :meth:`prepare`).
        trace: the points recorded so far.
    """

    def __init__(self, robot: StretchDriver, cfg: WipingConfig, monitor: SafetyMonitor) -> None:
        self.robot = robot
        self.cfg = cfg
        self.monitor = monitor
        self.t0 = robot.now()
        # a late cycle drops the missed ticks: each cycle commands one period's motion, and a
        # burst of cycles without sleep would send several in no time
        self.ticks = ControlTick(robot, cfg.period, overrun=Overrun.SKIP, start=self.t0)
        self.source: WrenchSource | None = None
        self._sensor: WrenchSource | None = None
        self.estimates = NewEstimates()
        self.trace: list[TracePoint] = []

    # -------------------------------------------------------------- the source and its tare
    def prepare(self, sensor: WrenchSource, tare: bool, gravity: GravityCompensation | None) -> None:
        """Move the wrist (``wrist``), wait at rest, make the base-frame source
        (:func:`~controllers.runtime.base_frame_source`, the URDF's gripper load by default) and
        tare it: a base-frame source that is not a ``CompensatedWrench`` gets a base-frame tare."""
        cfg, robot = self.cfg, self.robot
        self._sensor = sensor
        if cfg.wrist:
            for joint, value in cfg.wrist.items():
                robot.move_to(joint, value)
        self._wait_still(sensor, REST_TIMEOUT_S)  # the tare needs the robot at rest
        frame = None if isinstance(sensor, CompensatedWrench) else self._wait_first(sensor).frame
        src = base_frame_source(sensor, robot, frame, gravity, default_gravity=True)
        if tare and isinstance(src, CompensatedWrench):
            compensated = src
            self._tare(lambda n: compensated.tare(n, timeout=tare_timeout(n, cfg.period)))
        elif tare:
            base = _BaseTared(sensor, Tare())

            def base_tare(n: int) -> Tare:
                base.tare_state = Tare.from_estimates(collect_fresh(sensor, robot, n, tare_timeout(n, cfg.period)))
                return base.tare_state

            self._tare(base_tare)
            src = base
        self.source = src

    def _wait_still(self, sensor: WrenchSource, timeout: float) -> None:
        """Wait until the robot is at rest (before the tare), under the monitor (raw estimates)."""

        def check() -> None:
            trip = self.monitor.check(sensor.read())
            if trip is not None:
                raise ControlAbort(trip.reason, trip.detail)

        if not wait_until_still(self.robot, timeout, self.cfg.period, each=check):
            raise ControlAbort(StopReason.EXCEPTION, f"the robot did not come to rest within {timeout} s")

    def _wait_first(self, sensor: WrenchSource) -> WrenchEstimate:
        """The source's first estimate, waited for at rest up to the monitor's
        ``first_estimate_wait`` (s: the longest delay allowed and the longest gap)."""
        got = wait_for_estimate(self.robot, sensor.read, poll=self.cfg.period / 4,
                                timeout=self.monitor.first_estimate_wait)
        if got.estimate is None:
            raise ControlAbort(StopReason.NO_ESTIMATE, "no estimate arrived before the start")
        return got.estimate

    def _tare(self, fn: Callable[[int], object]) -> None:
        """Run the tare ``fn(tare_samples)`` (:func:`~controllers.runtime.run_tare`, which also
        takes the delay it measured as the monitor's reference), then restart the monitor's
        clock and the control ticks."""
        run_tare(self.robot, self.monitor, lambda: fn(self.cfg.tare_samples), self._sensor, "tare: ")
        self.monitor.reset()
        self.restart_ticks()

    # -------------------------------------------------------------- the cycle
    def tick(self) -> None:
        """Sleep until the next control cycle (driver time; :meth:`ControlTick.wait
        <controllers.tick.ControlTick.wait>`, the missed ticks dropped after a late cycle)."""
        self.ticks.wait()

    def restart_ticks(self) -> None:
        """Make the present driver time the last tick (after a pause the loop did not tick
        through: the tare, the approach's guarded move)."""
        self.ticks.restart()

    def read(self) -> tuple[WrenchEstimate | None, RobotStatus, bool]:
        """Read the source and the status, run the monitor; return (estimate, status, is_new)."""
        assert self.source is not None, "prepare() makes the source"
        est = self.source.read()
        status = self.robot.get_status()
        trip = self.monitor.check(est, status)
        if trip is not None:
            raise ControlAbort(trip.reason, trip.detail)
        if est is not None and est.frame != "base":
            raise ValueError(f"the wrench source must give base-frame estimates, got frame {est.frame!r}")
        return est, status, self.estimates.take(est)

    def grasp_position(self, status: RobotStatus, relative_to: str = "base") -> np.ndarray:
        """The grasp centre (m) in ``relative_to`` (``"base"`` or ``"odom"``) at ``status``."""
        return self.robot.kinematics.fk(status, "grasp_center", relative_to).translation

    def record(self, phase: str, est: WrenchEstimate | None, position: np.ndarray) -> None:
        """Append this cycle's trace point: now, the estimate (NaN without one), the grasp
        centre (base frame, m) and ``phase``."""
        wrench = NO_WRENCH if est is None else tuple(est.wrench.tolist())
        self.trace.append(TracePoint(self.robot.now(), wrench, tuple(position.tolist()), phase))  # type: ignore[arg-type]


__all__ = ["REST_TIMEOUT_S", "WipeCycle"]
