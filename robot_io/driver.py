"""The abstract Stretch driver that skills and controllers talk to.

Every driver (the simulated :class:`robot_io.sim.MockStretch`, the stretch_body adapter) subclasses
:class:`StretchDriver` and implements the ``_``-prefixed hooks. The public methods check their
arguments here, once, so every driver rejects the same bad commands with the same errors.

Method names follow stretch_body where a Stretch user knows them (``move_to``, ``move_by``,
``set_velocity``, ``get_status``, ``stop``). All waiting goes through :meth:`~StretchDriver.sleep` and all
time through :meth:`~StretchDriver.now`, so a simulated driver can run faster than real time.
"""

from __future__ import annotations

import abc
import functools
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Callable, Mapping, TypeVar

import numpy as np

from .kinematics import StretchKinematics
from .types import (
    JOINTS,
    VELOCITY_JOINTS,
    DriverClosedError,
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


F = TypeVar("F", bound=Callable[..., Any])

#: The commands a closed driver refuses (:class:`~robot_io.DriverClosedError`), also where a
#: driver class defines them itself.
COMMANDS: tuple[str, ...] = (
    "get_status", "move_to", "move_by", "set_velocity", "open_gripper", "close_gripper", "stop", "sleep",
    "wait_until_stopped", "get_frame", "runstop", "reset_runstop",
)


def _when_open(method: F) -> F:
    """``method`` of a driver, refused with :class:`~robot_io.DriverClosedError` naming it once
    the driver is closed."""
    if getattr(method, "_checks_open", False):
        return method

    @functools.wraps(method)
    def command(self: "StretchDriver", *args: Any, **kwargs: Any) -> Any:
        if self._closed_driver:
            raise DriverClosedError(f"{method.__name__}: this {type(self).__name__} is closed (close() was called or "
                                    "its with-block ended); open a new driver to command the robot")
        return method(self, *args, **kwargs)

    command._checks_open = True  # type: ignore[attr-defined]
    return command  # type: ignore[return-value]


def _closing(method: F) -> F:
    """A driver's own ``close``: run once, and the driver is closed afterwards (also when it
    raised); a second call does nothing."""
    if getattr(method, "_marks_closed", False):
        return method

    @functools.wraps(method)
    def close(self: "StretchDriver") -> None:
        if self._closed_driver:
            return
        try:
            method(self)
        finally:
            self._closed_driver = True

    close._marks_closed = True  # type: ignore[attr-defined]
    return close  # type: ignore[return-value]


class StretchDriver(abc.ABC):
    """A Stretch robot, real or simulated.

    Use it as a context manager: the robot is stopped when the block exits, also on an exception::

        with MockStretch(seed=0) as robot:
            robot.move_to("lift", 0.8)
            robot.wait_until_stopped()

    After :meth:`close` (which the block's end calls) every command (:data:`COMMANDS`) raises
    :class:`~robot_io.DriverClosedError` naming it, in every driver class: a subclass's own
    definitions of these methods and of ``close`` are wrapped when the class is made.
    """

    _closed_driver: bool = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for name in COMMANDS:
            if name in cls.__dict__ and callable(cls.__dict__[name]):
                setattr(cls, name, _when_open(cls.__dict__[name]))
        if "close" in cls.__dict__:
            setattr(cls, "close", _closing(cls.__dict__["close"]))

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called (every command then raises :class:`~robot_io.DriverClosedError`)."""
        return self._closed_driver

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

    @_when_open
    def get_status(self) -> RobotStatus:
        """A snapshot of every joint, the six efforts and the run-stop."""
        return self._get_status()

    def spec(self, joint: str) -> JointSpec:
        """The limits of ``joint``."""
        return self.joint_specs[check_joint(joint)]

    @_when_open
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

    @_when_open
    def move_by(self, joint: str, delta: float, speed: float | None = None, accel: float | None = None) -> None:
        """Start moving ``joint`` by ``delta`` from its present position (same units as :meth:`move_to`)."""
        spec = self.spec(joint)
        d = check_finite(joint, "delta", delta)
        current = self.get_status().position(joint)
        target = current + d
        if not spec.lower <= target <= spec.upper:
            spec.check_position(target)  # raises with joint, value and limit
        self.move_to(joint, target, speed, accel)

    @_when_open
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

    @_when_open
    def open_gripper(self, speed: float | None = None) -> None:
        """Open the gripper fully."""
        self.move_to("gripper", self.spec("gripper").upper, speed)

    @_when_open
    def close_gripper(self, speed: float | None = None) -> None:
        """Close the gripper to its tightest squeeze."""
        self.move_to("gripper", self.spec("gripper").lower, speed)

    @_when_open
    def stop(self) -> None:
        """Halt every joint at once (each brakes at its maximum deceleration)."""
        self._stop()

    @_when_open
    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of driver time (simulated drivers advance the world)."""
        s = check_finite("sleep", "seconds", seconds)
        if s < 0:
            raise InvalidCommandError(f"sleep: seconds must be >= 0, got {s}")
        self._sleep(s)

    @_when_open
    def wait_until_stopped(self, timeout: float = 15.0, poll: float = 0.01, joints: tuple[str, ...] = JOINTS) -> bool:
        """Sleep in ``poll`` steps (s, > 0) until none of ``joints`` moves; False if ``timeout``
        (s, >= 0) passed first. A ``poll`` of 0 or less (the clock would never advance) or a
        non-finite one raises :class:`~robot_io.InvalidCommandError`, as does a bad ``timeout``."""
        for j in joints:
            check_joint(j)
        poll = check_finite("wait_until_stopped", "poll", poll)
        if poll <= 0:
            raise InvalidCommandError(f"wait_until_stopped: poll must be > 0 s (the time between status reads), got {poll}")
        timeout = check_finite("wait_until_stopped", "timeout", timeout)
        if timeout < 0:
            raise InvalidCommandError(f"wait_until_stopped: timeout must be >= 0 s, got {timeout}")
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
        if not self.closed:
            self.stop()
        self.close()

    def close(self) -> None:
        """Release the robot's resources (the default has none); every command refuses from then
        on (:class:`~robot_io.DriverClosedError`). Calling it again does nothing."""


StretchDriver.close = _closing(StretchDriver.close)  # type: ignore[method-assign]
