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

from ..specs import EffortConstants, stretch_joint_specs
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


def _within(spec: JointSpec, lo: float, hi: float) -> JointSpec:
    """``spec`` with its range narrowed to ``[lo, hi]`` (the robot's own soft limits)."""
    lower, upper = max(spec.lower, min(lo, hi)), min(spec.upper, max(lo, hi))
    if not lower < upper:
        raise DriverError(f"the robot's {spec.name} range [{lo:g}, {hi:g}] does not overlap the library's "
                          f"[{spec.lower:g}, {spec.upper:g}] {spec.unit}")
    return replace(spec, lower=lower, upper=upper)


def joint_specs(model: str, lift_params: Mapping[str, object], arm_params: Mapping[str, object],
                ranges: Mapping[str, tuple[float, float]] | None = None) -> dict[str, JointSpec]:
    """The library's limits for ``model``, the lift's and arm's narrowed to the robot's params
    (``range_m``, ``motion.max.vel_m``/``accel_m``) where those are tighter, and each joint named in
    ``ranges`` (library joint name -> (low, high) in its unit: rad for the wrist, pct for the
    gripper) narrowed to that range: the robot's own soft motion limits for its model."""
    specs = stretch_joint_specs(model)
    specs["lift"] = _narrowed(specs["lift"], lift_params)
    specs["arm"] = _narrowed(specs["arm"], arm_params)
    for joint, (lo, hi) in (ranges or {}).items():
        specs[joint] = _within(specs[joint], float(lo), float(hi))
    return specs


def servo_ranges(end_of_arm: object) -> dict[str, tuple[float, float]]:
    """The wrist's and gripper's ranges from their own servos' soft motion limits
    (``DynamixelHelloXL430.get_soft_motion_limits()``, world rad from the model's ``range_t``,
    ``zero_t``, ``gr`` and polarity); the gripper's turned into pct with its
    ``world_rad_to_pct`` (SE3 -100..about 178 pct, RE1/RE2 -100..about 54 pct)."""
    out: dict[str, tuple[float, float]] = {}
    for joint, name in END_OF_ARM_JOINTS.items():
        servo = end_of_arm.get_joint(name)  # type: ignore[attr-defined]
        lo, hi = (float(v) for v in servo.get_soft_motion_limits())
        if joint == "gripper":
            lo, hi = float(servo.world_rad_to_pct(lo)), float(servo.world_rad_to_pct(hi))
        out[joint] = (min(lo, hi), max(lo, hi))
    return out


def effort_constants(lift: object, arm: object) -> EffortConstants:
    """The robot's own stepper constants from its lift and arm devices: ``motor.gains['iMax_pos']``
    (A, what ``Stepper.current_to_effort_pct`` divides by), ``params['i_feedforward']`` (A) and
    ``params['force_N_per_A']`` (N per A)."""
    try:
        return EffortConstants(
            lift_i_max_a=float(lift.motor.gains["iMax_pos"]),  # type: ignore[attr-defined]
            arm_i_max_a=float(arm.motor.gains["iMax_pos"]),  # type: ignore[attr-defined]
            lift_i_feedforward_a=float(lift.params.get("i_feedforward", 0.0)),  # type: ignore[attr-defined]
            lift_force_n_per_a=float(lift.params["force_N_per_A"]),  # type: ignore[attr-defined]
            arm_force_n_per_a=float(arm.params["force_N_per_A"]),  # type: ignore[attr-defined]
        )
    except (KeyError, AttributeError, ValueError) as exc:
        raise DriverError(f"the robot's lift/arm parameters give no effort constants ({type(exc).__name__}: {exc})") from None


def stepper_moving(motor: Mapping[str, object]) -> bool:
    """Whether a stepper's own status says it moves (motion generator or measured motion)."""
    return bool(motor.get("is_mg_moving")) or bool(motor.get("is_moving"))
