"""Reading a stretch_body status dict: the robot's model, the joints' limits from its params,
and when a joint counts as moving.

Joint mapping (``s = robot.get_status()``): ``lift``/``arm`` ``s['lift'|'arm']['pos']`` (m) and
``['vel']`` (m/s); ``base_theta`` ``s['base']['theta']`` (rad); ``base_x`` the distance driven
along the heading (m), integrated from the odometry ``s['base']['x']``, ``['y']`` (equal to the
odometry x while the heading stays 0; the odometry itself goes to ``RobotStatus.extra``);
wrist yaw, pitch, roll ``s['end_of_arm'][name]['pos']`` (rad), ``['vel']`` (rad/s); gripper
``s['end_of_arm']['stretch_gripper']['pos_pct']`` (pct), its ``vel`` (rad/s) turned into pct/s.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Mapping

from ..specs import stretch_joint_specs
from ..types import DriverError, JointSpec

#: stretch_body's ``robot.params['model_name']`` for each model the library knows.
MODEL_NAMES: dict[str, str] = {"SE3": "SE3", "RE2V0": "RE2", "RE1V0": "RE1"}
#: The library's joint behind each stretch_body end-of-arm joint.
END_OF_ARM_JOINTS: dict[str, str] = {
    "wrist_yaw": "wrist_yaw",
    "wrist_pitch": "wrist_pitch",
    "wrist_roll": "wrist_roll",
    "gripper": "stretch_gripper",
}
#: Stepper devices whose status (``status[device]['timestamp_pc']``) must keep arriving.
STEPPER_DEVICES: tuple[str, ...] = ("lift", "arm", "base")


def model_from_params(params: Mapping[str, object]) -> str:
    """The library's model name (``SE3``, ``RE2``, ``RE1``) from ``robot.params['model_name']``."""
    name = params.get("model_name")
    if name not in MODEL_NAMES:
        raise DriverError(f"unsupported Stretch model {name!r} (robot.params['model_name']); "
                          f"expected one of {', '.join(MODEL_NAMES)}")
    return MODEL_NAMES[str(name)]


def check_end_of_arm(status: Mapping[str, Mapping], tool: object) -> None:
    """Raise :class:`~robot_io.DriverError` unless the status has every end-of-arm joint the
    library drives (a dexterous wrist with a gripper), naming what is missing."""
    eoa = status.get("end_of_arm") or {}
    if not eoa:
        raise DriverError("stretch_body's status['end_of_arm'] is empty: call robot.startup() before "
                          "building the driver around it")
    missing = [name for name in END_OF_ARM_JOINTS.values() if name not in eoa]
    if missing:
        raise DriverError(f"the end of arm ({tool!r}) has no {', '.join(missing)}: the driver needs a "
                          "dexterous wrist with a gripper (tool_stretch_dex_wrist, eoa_wrist_dw3_tool_sg3)")


def _narrowed(spec: JointSpec, params: Mapping[str, object]) -> JointSpec:
    """``spec`` with its range and speeds narrowed to a prismatic joint's stretch_body params."""
    lower, upper = spec.lower, spec.upper
    if "range_m" in params:
        lo, hi = params["range_m"]  # type: ignore[misc]
        lower, upper = max(lower, float(lo)), min(upper, float(hi))
    motion = params.get("motion") or {}
    top = motion.get("max", {}) if isinstance(motion, Mapping) else {}
    max_v = min(spec.max_speed, float(top.get("vel_m", spec.max_speed)))
    max_a = min(spec.max_accel, float(top.get("accel_m", spec.max_accel)))
    return replace(spec, lower=lower, upper=upper, max_speed=max_v, max_accel=max_a,
                   default_speed=min(spec.default_speed, max_v), default_accel=min(spec.default_accel, max_a))


def joint_specs(model: str, lift_params: Mapping[str, object], arm_params: Mapping[str, object]) -> dict[str, JointSpec]:
    """The library's limits for ``model``, the lift's and arm's narrowed to the robot's params
    (``range_m``, ``motion.max.vel_m``/``accel_m``) where those are tighter."""
    specs = stretch_joint_specs(model)
    specs["lift"] = _narrowed(specs["lift"], lift_params)
    specs["arm"] = _narrowed(specs["arm"], arm_params)
    return specs


def stepper_moving(motor: Mapping[str, object]) -> bool:
    """Whether a stepper's own status says it moves (motion generator or measured motion)."""
    return bool(motor.get("is_mg_moving")) or bool(motor.get("is_moving"))
