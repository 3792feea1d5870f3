"""Robots and devices: the Stretch driver interface, its kinematics, the wrench estimate, the real
Stretch (:mod:`robot_io.stretch`), its camera (:mod:`robot_io.usb_camera`) and the ATI Net F/T
client (:mod:`robot_io.netft`). The simulated Stretch is :mod:`robot_io.sim`, which this package
never imports.

Knows nothing of skills. ``docs/conventions.md`` states the conventions (SI units, wrench order
``[Fx, Fy, Fz, Tx, Ty, Tz]``, frames ``sensor`` and ``base``, the driver's clock).
"""

from .driver import CameraFrame, StretchDriver
from robot_io.wrench.error_figures import DEFAULT_ERROR_FRACTION, PAPER_AXIS_RMSE, default_error_std, paper_error_std
from .forwarding import ForwardingDriver
from .kinematics import GripperLoad, KinematicsError, Pose, StretchKinematics, urdf_path
from .netft import NetFTClient, NetFTConfig, NetFTError, NetFTScaling, NetFTStats, NetFTUnitError
from .specs import stretch_joint_specs
from .types import (
    EFFORT_NAMES,
    JOINTS,
    VELOCITY_JOINTS,
    DriverClosedError,
    DriverError,
    InvalidCommandError,
    JointLimitError,
    JointSpec,
    JointState,
    RobotConnectionError,
    RobotStatus,
    RunstopError,
    UnknownJointError,
)
from .wrench import WRENCH_AXES, DelayStats, InvalidWrenchError, Tare, WrenchEstimate, WrenchSource, as_wrench

__all__ = [
    "CameraFrame",
    "DriverClosedError",
    "DriverError",
    "EFFORT_NAMES",
    "ForwardingDriver",
    "GripperLoad",
    "InvalidCommandError",
    "InvalidWrenchError",
    "JOINTS",
    "JointLimitError",
    "JointSpec",
    "JointState",
    "KinematicsError",
    "NetFTClient",
    "NetFTConfig",
    "NetFTError",
    "NetFTScaling",
    "NetFTStats",
    "NetFTUnitError",
    "Pose",
    "RobotConnectionError",
    "RobotStatus",
    "RunstopError",
    "DelayStats",
    "Tare",
    "StretchDriver",
    "StretchKinematics",
    "UnknownJointError",
    "VELOCITY_JOINTS",
    "WRENCH_AXES",
    "WrenchEstimate",
    "WrenchSource",
    "as_wrench",
    "stretch_joint_specs",
    "open_stretch",
    "urdf_path",
]


def open_stretch(**kwargs: object) -> "StretchDriver":
    """Open the real Stretch through stretch_body (the ``stretch`` extra): see
    :meth:`robot_io.stretch.StretchBodyDriver.open` for the arguments and errors. stretch_body is
    imported only here, never by ``import robot_io``."""
    from .stretch import StretchBodyDriver

    return StretchBodyDriver.open(**kwargs)  # type: ignore[arg-type]
