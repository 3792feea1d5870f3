"""The abstract Stretch driver that skills and controllers talk to.

Every driver (the simulated :class:`robot_io.MockStretch`, the stretch_body adapter) subclasses
:class:`StretchDriver` and implements the ``_``-prefixed hooks. The public methods check their
arguments here, once, so every driver rejects the same bad commands with the same errors.

Method names follow stretch_body where a Stretch user knows them (``move_to``, ``move_by``,
``set_velocity``, ``get_status``, ``stop``). All waiting goes through :meth:`sleep` and all
time through :meth:`now`, so a simulated driver can run faster than real time.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from types import TracebackType
from typing import Mapping

import numpy as np

from .kinematics import StretchKinematics
from .types import (
    JOINTS,
    VELOCITY_JOINTS,
    InvalidCommandError,
    JointSpec,
    RobotStatus,
    RunstopError,
    check_finite,
    check_joint,
)
from .wrench import WrenchSource


@dataclass(frozen=True)
class CameraFrame:
    """One eye-in-hand image: BGR uint8, H x W x 3, with its capture time (s, driver clock)."""

    image: np.ndarray
    t: float
    seq: int = 0


class StretchDriver(abc.ABC):
    """A Stretch robot, real or simulated.

    Use it as a context manager: the robot is stopped when the block exits, also on an exception::

        with MockStretch(seed=0) as robot:
            robot.move_to("lift", 0.8)
            robot.wait_until_stopped()
    """

    #: Soft limits and speed limits of each joint in :data:`robot_io.JOINTS`.
    joint_specs: Mapping[str, JointSpec]
    #: Stretch model (``SE3``, ``RE2``, ``RE1``) whose URDF gives :attr:`kinematics`.
    model_name: str = "SE3"
    _kinematics: StretchKinematics | None = None

    @property
    def kinematics(self) -> StretchKinematics:
        """The kinematic model of this robot (built from the URDF on first use)."""
        if self._kinematics is None:
            self._kinematics = StretchKinematics(self.model_name)
        return self._kinematics

    # ----------------------------------------------------------------- hooks for subclasses
    @abc.abstractmethod
    def _get_status(self) -> RobotStatus: ...

    @abc.abstractmethod
    def _move_to(self, joint: str, position: float, speed: float, accel: float) -> None: ...

    @abc.abstractmethod
    def _set_velocity(self, joint: str, velocity: float, accel: float) -> None: ...

    @abc.abstractmethod
    def _stop(self) -> None: ...

    @abc.abstractmethod
    def now(self) -> float:
        """The driver's clock in seconds."""

    @abc.abstractmethod
    def _sleep(self, seconds: float) -> None: ...

    @abc.abstractmethod
    def get_frame(self) -> CameraFrame:
        """The newest eye-in-hand image with its capture time."""

    @property
    @abc.abstractmethod
    def runstopped(self) -> bool:
        """Whether the run-stop is engaged."""

    @abc.abstractmethod
    def runstop(self) -> None:
        """Engage the run-stop: every joint stops and motion commands are refused."""

    @abc.abstractmethod
    def reset_runstop(self) -> None:
        """Release the run-stop."""

    # ----------------------------------------------------------------- public API
    @property
    def wrench_sensor(self) -> WrenchSource | None:
        """The wrench source this robot carries (None when it has none)."""
        return None

    def get_status(self) -> RobotStatus:
        """A snapshot of every joint, the six efforts and the run-stop."""
        return self._get_status()

    def spec(self, joint: str) -> JointSpec:
        """The limits of ``joint``."""
        return self.joint_specs[check_joint(joint)]

    def move_to(self, joint: str, position: float, speed: float | None = None, accel: float | None = None) -> None:
        """Start moving ``joint`` to ``position`` (m, rad or gripper pct) at ``speed`` (unit/s).

        ``speed`` and ``accel`` (unit/s²) default to the joint's defaults (stretch_body's
        ``v_m``/``a_m``). Returns at once; use :meth:`wait_until_stopped` to wait. Raises
        :class:`~robot_io.JointLimitError` beyond the soft limits, and
        :class:`~robot_io.RunstopError` while run-stopped.
        """
        spec = self.spec(joint)
        target = spec.check_position(position)
        v = spec.check_speed(speed)
        a = spec.check_accel(accel)
        self._refuse_if_runstopped(joint)
        self._move_to(joint, target, v, a)

    def move_by(self, joint: str, delta: float, speed: float | None = None, accel: float | None = None) -> None:
        """Start moving ``joint`` by ``delta`` from its present position (same units as :meth:`move_to`)."""
        spec = self.spec(joint)
        d = check_finite(joint, "delta", delta)
        current = self.get_status().position(joint)
        target = current + d
        if not spec.lower <= target <= spec.upper:
            spec.check_position(target)  # raises with joint, value and limit
        self.move_to(joint, target, speed, accel)

    def set_velocity(self, joint: str, velocity: float, accel: float | None = None) -> None:
        """Drive ``joint`` at ``velocity`` (unit/s) until stopped or a soft limit is reached.

        ``accel`` (unit/s²) is the acceleration used to reach ``velocity`` (default: the joint's).
        """
        check_joint(joint, VELOCITY_JOINTS)
        spec = self.spec(joint)
        v = spec.check_velocity(velocity)
        a = spec.check_accel(accel)
        self._refuse_if_runstopped(joint)
        self._set_velocity(joint, v, a)

    def open_gripper(self, speed: float | None = None) -> None:
        """Open the gripper fully."""
        self.move_to("gripper", self.spec("gripper").upper, speed)

    def close_gripper(self, speed: float | None = None) -> None:
        """Close the gripper to its tightest squeeze."""
        self.move_to("gripper", self.spec("gripper").lower, speed)

    def stop(self) -> None:
        """Halt every joint at once (each brakes at its maximum deceleration)."""
        self._stop()

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of driver time (simulated drivers advance the world)."""
        s = check_finite("sleep", "seconds", seconds)
        if s < 0:
            raise InvalidCommandError(f"sleep: seconds must be >= 0, got {s}")
        self._sleep(s)

    def wait_until_stopped(self, timeout: float = 15.0, poll: float = 0.01, joints: tuple[str, ...] = JOINTS) -> bool:
        """Sleep in ``poll`` steps until none of ``joints`` moves; False if ``timeout`` (s) passed first."""
        for j in joints:
            check_joint(j)
        deadline = self.now() + timeout
        while True:
            status = self.get_status()
            if not any(status.is_moving(j) for j in joints):
                return True
            if self.now() >= deadline:
                return False
            self.sleep(poll)

    def _refuse_if_runstopped(self, joint: str) -> None:
        if self.runstopped:
            raise RunstopError(f"{joint}: the robot is run-stopped; call reset_runstop() before commanding motion")

    # ----------------------------------------------------------------- context manager
    def __enter__(self) -> "StretchDriver":
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
        self.close()

    def close(self) -> None:
        """Release the robot's resources. The default does nothing."""
