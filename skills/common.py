"""Pieces the skills share: the tared base-frame wrench source, monitored waits, the trace."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controllers import CompensatedWrench, GravityCompensation, GuardedMoveResult, SafetyConfig, SafetyMonitor
from robot_io import StretchDriver, WrenchSource

from .result import TracePoint

#: Control period of the skills' own loops (s): the camera rate.
PERIOD = 1 / 30


class SkillAbort(Exception):
    """Raised inside a skill to end it with a reason (the robot has been stopped)."""

    def __init__(self, reason: str, detail: str = "") -> None:
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason
        self.detail = detail


@dataclass
class SkillContext:
    """The robot, a tared base-frame wrench source, the safety monitor and the growing trace."""

    robot: StretchDriver
    source: CompensatedWrench
    monitor: SafetyMonitor
    trace: list[TracePoint] = field(default_factory=list)
    phase: str = "start"
    t0: float = 0.0

    @classmethod
    def open(
        cls,
        robot: StretchDriver,
        sensor: WrenchSource | None,
        safety: SafetyConfig | None = None,
        gravity: GravityCompensation | None = None,
    ) -> "SkillContext":
        """Wrap ``sensor`` (default: the robot's own) into a base-frame source under a monitor."""
        sensor = sensor if sensor is not None else robot.wrench_sensor
        if sensor is None:
            raise ValueError("no wrench source: pass sensor=... (this robot carries none)")
        source = CompensatedWrench(sensor, robot, frame="base", gravity=gravity)
        return cls(robot, source, SafetyMonitor(robot, safety), t0=robot.now())

    def tare(self, n: int = 15) -> None:
        """Zero the wrench at the present pose (at rest, out of contact)."""
        self.phase = "tare"
        try:
            self.source.tare(n=n, timeout=max(1.0, 4 * n * PERIOD))
        except TimeoutError as exc:
            self.robot.stop()
            raise SkillAbort("stale_estimate", str(exc)) from exc

    def sample(self) -> np.ndarray | None:
        """Read the source, check safety (raising :class:`SkillAbort` on a trip), and record a trace point."""
        est = self.source.read()
        status = self.robot.get_status()
        trip = self.monitor.check(est, status)
        if trip is not None:
            raise SkillAbort(trip.reason, trip.detail)
        pos = self.robot.kinematics.fk(status, "grasp_center").translation
        wrench = est.wrench if est is not None else np.full(6, np.nan)
        self.trace.append(TracePoint(self.robot.now(), tuple(wrench.tolist()), tuple(pos.tolist()), self.phase))
        return None if est is None else est.wrench

    def wait_until_stopped(self, timeout: float) -> None:
        """Sleep in control periods, under the monitor, until no joint moves (SkillAbort on timeout)."""
        deadline = self.robot.now() + timeout
        while self.robot.get_status().is_moving():
            if self.robot.now() > deadline:
                self.robot.stop()
                raise SkillAbort("timeout", f"{self.phase}: still moving after {timeout} s")
            self.robot.sleep(PERIOD)
            self.sample()

    def add_guarded(self, result: GuardedMoveResult, phase: str, start: np.ndarray, motion: np.ndarray) -> None:
        """Append a guarded move's trace; the grasp-centre position is ``start`` plus its travel
        along the unit base-frame ``motion`` direction (exact for the prismatic joints)."""
        for p in result.trace:
            pos = start + p.travel * motion
            self.trace.append(TracePoint(p.t, tuple(p.wrench), tuple(pos.tolist()), phase))

    def grasp_position(self) -> np.ndarray:
        """Grasp-centre position in the base frame (m)."""
        return self.robot.kinematics.fk(self.robot.get_status(), "grasp_center").translation

    def elapsed(self) -> float:
        """Driver time since the skill began (s)."""
        return self.robot.now() - self.t0
