"""Joint names, status records and errors shared by every Stretch driver.

Units are SI throughout (m, rad, s, N, N·m) with one exception kept for Stretch users: the
gripper position is stretch_body's ``pos_pct`` (about -100 = squeezed shut, 0 = fingertips
just touching, 100 = wide open). Its aperture in metres is reported beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

#: The eight joints every driver exposes, in this order.
JOINTS: tuple[str, ...] = (
    "base_x",
    "base_theta",
    "lift",
    "arm",
    "wrist_yaw",
    "wrist_pitch",
    "wrist_roll",
    "gripper",
)

#: The six efforts of the VFTS effort baseline, by the authors' names and in their order.
EFFORT_NAMES: tuple[str, ...] = (
    "lift_effort",
    "arm_effort",
    "roll_effort",
    "pitch_effort",
    "yaw_effort",
    "gripper_effort",
)

#: Joints that accept a velocity command (stretch_body ``set_velocity`` / base velocity).
VELOCITY_JOINTS: tuple[str, ...] = tuple(j for j in JOINTS if j != "gripper")


class DriverError(RuntimeError):
    """Base class of every error a driver raises on purpose."""


class UnknownJointError(DriverError, KeyError):
    """A joint name that is not one of :data:`JOINTS`."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0]) if self.args else "unknown joint"


class JointLimitError(DriverError, ValueError):
    """A command outside a joint's limits (position, speed or acceleration)."""


class InvalidCommandError(DriverError, ValueError):
    """A command that is NaN, infinite, of the wrong type, or otherwise malformed."""


class RunstopError(DriverError):
    """A motion command while the robot is run-stopped."""


class DriverClosedError(DriverError):
    """A command to a driver after its ``close()`` (or after its ``with`` block)."""


class RobotConnectionError(DriverError):
    """No usable connection to a real robot: it could not be opened (configuration missing,
    startup failed) or it was lost (status stopped arriving). The message says which."""


@dataclass(frozen=True)
class JointSpec:
    """Limits of one joint.

    Positions in m (prismatic, base_x), rad (revolute, base_theta) or pct (gripper); speeds in
    those units per second, accelerations per second squared. ``lower``/``upper`` are the soft
    limits a driver enforces; ``inf`` means unbounded (odometry).
    """

    name: str
    lower: float
    upper: float
    default_speed: float
    max_speed: float
    default_accel: float
    max_accel: float
    unit: str

    def check_position(self, value: float) -> float:
        """Return ``value`` as float, or raise a clear error naming joint, value and limit."""
        v = check_finite(self.name, "position", value)
        if v < self.lower:
            raise JointLimitError(
                f"{self.name}: position {v:.6g} {self.unit} is below the lower limit {self.lower:.6g} {self.unit}"
            )
        if v > self.upper:
            raise JointLimitError(
                f"{self.name}: position {v:.6g} {self.unit} is above the upper limit {self.upper:.6g} {self.unit}"
            )
        return v

    def check_speed(self, value: float | None) -> float:
        """Return a usable speed (default when None), or raise if it is not in (0, max_speed]."""
        if value is None:
            return self.default_speed
        v = check_finite(self.name, "speed", value)
        if v <= 0.0:
            raise InvalidCommandError(f"{self.name}: speed must be positive, got {v:.6g} {self.unit}/s")
        if v > self.max_speed:
            raise JointLimitError(
                f"{self.name}: speed {v:.6g} {self.unit}/s is above the limit {self.max_speed:.6g} {self.unit}/s"
            )
        return v

    def check_accel(self, value: float | None) -> float:
        """Return a usable acceleration (default when None), or raise if not in (0, max_accel]."""
        if value is None:
            return self.default_accel
        a = check_finite(self.name, "acceleration", value)
        if a <= 0.0:
            raise InvalidCommandError(f"{self.name}: acceleration must be positive, got {a:.6g} {self.unit}/s²")
        if a > self.max_accel:
            raise JointLimitError(
                f"{self.name}: acceleration {a:.6g} {self.unit}/s² is above the limit {self.max_accel:.6g} {self.unit}/s²"
            )
        return a

    def check_velocity(self, value: float) -> float:
        """Return a signed velocity, or raise if |value| exceeds ``max_speed``."""
        v = check_finite(self.name, "velocity", value)
        if abs(v) > self.max_speed:
            raise JointLimitError(
                f"{self.name}: velocity {v:.6g} {self.unit}/s exceeds the limit ±{self.max_speed:.6g} {self.unit}/s"
            )
        return v


def check_finite(joint: str, what: str, value: object) -> float:
    """Convert ``value`` to float, raising :class:`InvalidCommandError` on NaN, inf or non-numbers."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise InvalidCommandError(f"{joint}: {what} must be a number, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InvalidCommandError(f"{joint}: {what} must be a number, got {value!r}") from exc
    if not math.isfinite(v):
        raise InvalidCommandError(f"{joint}: {what} must be finite, got {v}")
    return v


def check_joint(name: object, allowed: tuple[str, ...] = JOINTS) -> str:
    """Return ``name`` if it is a known joint, else raise :class:`UnknownJointError`."""
    if not isinstance(name, str) or name not in allowed:
        raise UnknownJointError(f"unknown joint {name!r}; expected one of {', '.join(allowed)}")
    return name


@dataclass(frozen=True)
class JointState:
    """Position (joint unit), velocity (unit/s) and whether the joint is moving."""

    position: float
    velocity: float
    moving: bool


@dataclass(frozen=True)
class RobotStatus:
    """One snapshot of the robot, as :meth:`StretchDriver.get_status` returns it.

    ``time`` is the driver's clock (s). ``efforts`` holds the six efforts in stretch_body's
    units: lift and arm in % of the stepper's maximum current (``effort_pct``), wrist and
    gripper in Dynamixel %. ``gripper_aperture_m`` is the fingertip gap in m.
    """

    time: float
    joints: Mapping[str, JointState]
    efforts: Mapping[str, float]
    runstop: bool
    gripper_aperture_m: float = float("nan")
    extra: Mapping[str, object] = field(default_factory=dict)

    def position(self, joint: str) -> float:
        """Position of ``joint`` in its unit (m, rad or pct)."""
        return self.joints[check_joint(joint)].position

    def velocity(self, joint: str) -> float:
        """Velocity of ``joint`` in its unit per second."""
        return self.joints[check_joint(joint)].velocity

    def is_moving(self, joint: str | None = None) -> bool:
        """Whether ``joint`` (or, with None, any joint) is moving."""
        if joint is None:
            return any(s.moving for s in self.joints.values())
        return self.joints[check_joint(joint)].moving

    def positions(self) -> dict[str, float]:
        """All joint positions as a plain dict."""
        return {name: s.position for name, s in self.joints.items()}

    def to_dict(self) -> dict[str, object]:
        """A JSON-serializable dict of this status."""
        return {
            "time": self.time,
            "joints": {
                n: {"position": s.position, "velocity": s.velocity, "moving": s.moving} for n, s in self.joints.items()
            },
            "efforts": dict(self.efforts),
            "runstop": self.runstop,
            "gripper_aperture_m": self.gripper_aperture_m,
        }
