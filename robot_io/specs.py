"""Joint limits and motion limits of the Stretch.

Sources (stretch_body's published parameters): lift and arm ranges, speeds and
accelerations are stretch_body's SE3 nominal parameters (lift 0.11 m/s default, 0.15 m/s max,
0.2 / 0.3 m/s²; arm 0.14 m/s and 0.14 m/s² default, 0.4 / 0.4 max; base 0.12 m/s default,
0.3 m/s max). Wrist ranges are the SE3 DW3 soft limits after padding, intersected with the URDF
limits. The values stretch_body does not publish in those facts (base acceleration and
rotation, Dynamixel wrist and gripper profiles) are conservative guesses, marked below.
The same table serves SE3, RE2 and RE1: the facts at hand give SE3 values only, and the three
share the lift and arm ranges and the dexterous wrist's URDF limits.
"""

from __future__ import annotations

import math

from dataclasses import dataclass

from .types import JointSpec

_INF = math.inf

#: The gripper camera's frame rate (Hz): the authors' eye-in-hand USB camera at 640x480, the
#: simulated camera, and so the rate of new wrench estimates and of the control loops that
#: follow them.
CAMERA_RATE_HZ = 30.0


def stretch_joint_specs(model: str = "SE3") -> dict[str, JointSpec]:
    """Joint specs for ``model`` (``SE3``, ``RE2``, ``RE1``; one table for all), keyed by joint name.

    Units: m, m/s, m/s² (base_x, lift, arm); rad, rad/s, rad/s² (base_theta, wrist);
    pct, pct/s, pct/s² (gripper, stretch_body's ``pos_pct``).
    """
    if model not in ("SE3", "RE2", "RE2V0", "RE1", "RE1V0"):
        raise ValueError(f"unknown Stretch model {model!r}; expected SE3, RE2 or RE1")
    lift_max_v, lift_max_a = (0.15, 0.3)
    specs = [
        # base acceleration: guess (stretch_body default and max accelerations not in the facts)
        JointSpec("base_x", -_INF, _INF, 0.12, 0.3, 0.12, 0.3, "m"),
        # base rotation: guess
        JointSpec("base_theta", -_INF, _INF, 0.5, 1.0, 1.0, 2.0, "rad"),
        JointSpec("lift", 0.0, 1.1, 0.11, lift_max_v, 0.2, lift_max_a, "m"),
        JointSpec("arm", 0.0, 0.52, 0.14, 0.4, 0.14, 0.4, "m"),
        # Dynamixel wrist profiles: guesses (stretch_body sets them per servo in its YAML)
        JointSpec("wrist_yaw", -1.409, 4.0, 1.0, 3.0, 2.0, 8.0, "rad"),
        JointSpec("wrist_pitch", -1.57, 0.451, 1.0, 3.0, 2.0, 8.0, "rad"),
        JointSpec("wrist_roll", -2.911, 2.918, 1.0, 3.0, 2.0, 8.0, "rad"),
        # gripper in pct: -100 squeezed shut, 0 fingertips touching, 100 open (RE1/RE2 range)
        JointSpec("gripper", -100.0, 100.0, 100.0, 200.0, 400.0, 1000.0, "pct"),
    ]
    return {s.name: s for s in specs}


#: stretch_body's linear map of the gripper (SE3 ``GripperConversion``): aperture 0.09 m at
#: ``open_robotis`` 70 pct, and 0 m at 0 pct (fingertips touching); negative pct squeezes.
GRIPPER_OPEN_APERTURE_M = 0.09
GRIPPER_OPEN_PCT = 70.0


def gripper_aperture_m(pct: float) -> float:
    """Fingertip gap (m) for a gripper position in pct; 0 for 0 pct and below."""
    return max(0.0, pct) * GRIPPER_OPEN_APERTURE_M / GRIPPER_OPEN_PCT


def gripper_pct_for_aperture(aperture_m: float) -> float:
    """The gripper position (pct) whose fingertip gap is ``aperture_m`` (m, >= 0): the inverse
    of :func:`gripper_aperture_m` above 0 pct."""
    return aperture_m * GRIPPER_OPEN_PCT / GRIPPER_OPEN_APERTURE_M


#: Stepper effort conversion (stretch_body SE3): effort_pct = 100 * current / iMax.
STEPPER_I_MAX_A = 4.4
#: Lift gravity feed-forward current (A): a static lift reads about +27 % on SE3.
LIFT_I_FEEDFORWARD_A = 1.2
#: stretch_body's legacy force constants (N per A) for lift and arm.
LIFT_FORCE_N_PER_A = 75.0
ARM_FORCE_N_PER_A = 55.9


@dataclass(frozen=True)
class EffortConstants:
    """The motor constants behind a stepper effort (stretch_body's per-model parameters).

    Attributes:
        lift_i_max_a: the lift stepper's ``gains.iMax_pos`` (A): 100 % effort.
        arm_i_max_a: the arm stepper's ``gains.iMax_pos`` (A).
        lift_i_feedforward_a: the lift's gravity feed-forward current ``i_feedforward`` (A).
        lift_force_n_per_a: the lift's ``force_N_per_A`` (N per A).
        arm_force_n_per_a: the arm's ``force_N_per_A`` (N per A).
    """

    lift_i_max_a: float = STEPPER_I_MAX_A
    arm_i_max_a: float = STEPPER_I_MAX_A
    lift_i_feedforward_a: float = LIFT_I_FEEDFORWARD_A
    lift_force_n_per_a: float = LIFT_FORCE_N_PER_A
    arm_force_n_per_a: float = ARM_FORCE_N_PER_A

    def __post_init__(self) -> None:
        for name in ("lift_i_max_a", "arm_i_max_a", "lift_force_n_per_a", "arm_force_n_per_a"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if not (isinstance(self.lift_i_feedforward_a, (int, float)) and math.isfinite(self.lift_i_feedforward_a)):
            raise ValueError(f"lift_i_feedforward_a must be a finite number, got {self.lift_i_feedforward_a!r}")


#: Each model's constants as stretch_body 0.7.31's nominal parameters give them
#: (``robot_params_SE3/RE2V0/RE1V0``: ``hello-motor-lift``/``-arm`` ``gains.iMax_pos``, ``lift.i_feedforward``,
#: ``force_N_per_A``). A robot's own values (its calibrated YAML) come from
#: :func:`robot_io.stretch.effort_constants` instead.
EFFORT_CONSTANTS: dict[str, EffortConstants] = {
    "SE3": EffortConstants(4.4, 4.4, 1.2, 75.0, 55.9),
    "RE2": EffortConstants(4.35, 4.35, 1.2, 75.0, 55.9),
    "RE1": EffortConstants(3.2, 3.2, 0.54, 75.0, 55.9),
}
_SE3 = EFFORT_CONSTANTS["SE3"]


def model_effort_constants(model: str) -> EffortConstants:
    """The nominal :data:`EFFORT_CONSTANTS` of a Stretch model (``SE3``, ``RE2``/``RE2V0``,
    ``RE1``/``RE1V0``); ValueError naming the model otherwise."""
    key = model[:-2] if isinstance(model, str) and model.endswith("V0") else model
    if key not in EFFORT_CONSTANTS:
        raise ValueError(f"no effort constants for Stretch model {model!r}; expected SE3, RE2(V0) or RE1(V0)")
    return EFFORT_CONSTANTS[key]


def robot_effort_constants(robot: object) -> EffortConstants:
    """The constants a driver's efforts are computed with: its ``effort_constants`` attribute (the
    stretch_body driver reads them from the robot's own parameters, the simulated Stretch from its
    model) when it has one, else the SE3's."""
    c = getattr(robot, "effort_constants", None)
    if c is None:
        return _SE3
    if not isinstance(c, EffortConstants):
        raise TypeError(f"robot.effort_constants must be an EffortConstants, got {type(c).__name__}")
    return c


#: Dynamixel torque (N·m) that reads 100 % effort: XL430 stall torque (yaw, roll, gripper)
#: and XM430 (pitch). Approximate datasheet stall torques at 12 V.
DYNAMIXEL_FULL_TORQUE_NM = {"wrist_yaw": 1.4, "wrist_pitch": 4.1, "wrist_roll": 1.4, "gripper": 1.4}
#: Ticks per % of load of the XL430 present-load register (``ticks_to_pct_load``), the scale the
#: authors' 2022 dex wrist used for every servo, pitch included.
XL430_TICKS_PER_PCT = 10.24
#: Ticks per % of current stretch_body's wrist pitch (``WristPitch.ticks_to_pct_load``: the XM430's
#: current at 2.69 mA per tick, 100 % at 2047 ticks): half the 2022 % for the same ticks.
PITCH_TICKS_PER_PCT = 20.47
#: The sign of a Dynamixel effort relative to the motor's torque along its joint's positive
#: direction. stretch_body reports each servo's own load register (``effort = ticks / 10.24``,
#: pitch its current) in the servo's direction, while it flips the *position* of the servos with
#: ``flip_encoder_polarity: 1``: the wrist yaw and pitch on SE3, RE2 and RE1 alike (roll and gripper
#: 0). So a yaw or pitch effort is negative while its motor turns the joint toward positive
#: positions (the pitch's ``current_float_A`` of -0.13 A holds the gripper up when straight out);
#: a roll or gripper effort is positive then (the gripper reads negative while it squeezes). See
#: docs/conventions.md.
DYNAMIXEL_EFFORT_SIGN: dict[str, float] = {"wrist_yaw": -1.0, "wrist_pitch": -1.0, "wrist_roll": 1.0, "gripper": 1.0}

#: Joints whose effort :func:`effort_to_joint_force` converts, with the effort name stretch_body uses.
EFFORT_OF_JOINT: dict[str, str] = {
    "lift": "lift_effort",
    "arm": "arm_effort",
    "wrist_yaw": "yaw_effort",
    "wrist_pitch": "pitch_effort",
    "wrist_roll": "roll_effort",
}


def _no_model(joint: str) -> ValueError:
    return ValueError(f"no effort model for joint {joint!r}; expected one of {', '.join(EFFORT_OF_JOINT)}")


def joint_force_to_effort(joint: str, load: float, constants: EffortConstants | None = None) -> float:
    """The effort (stretch_body %) a motor reads while it holds ``load`` still.

    ``load`` is the generalized force the world puts on ``joint`` (N for ``lift`` and ``arm``,
    N·m for the wrist joints; the Jᵀ w convention of
    :meth:`~robot_io.StretchKinematics.joint_efforts`): the motor supplies the opposite, and
    stretch_body's effort has the sign of the motor's force along the joint's positive direction
    for the lift (up), the arm (out) and the wrist roll, the opposite sign for the wrist yaw and
    pitch (:data:`DYNAMIXEL_EFFORT_SIGN`). The lift adds its gravity feed-forward current. So the
    gripper pressing down on a bed lowers the lift's effort, and the arm pushed in raises its effort.
    Unsaturated (the caller clips to ±100 %). ``constants``: the robot's motor constants (default
    the SE3's, :data:`EFFORT_CONSTANTS`).
    """
    c = _SE3 if constants is None else constants
    if joint == "lift":
        return 100.0 * (c.lift_i_feedforward_a - load / c.lift_force_n_per_a) / c.lift_i_max_a
    if joint == "arm":
        return -100.0 * load / c.arm_force_n_per_a / c.arm_i_max_a
    if joint in EFFORT_OF_JOINT:
        return -DYNAMIXEL_EFFORT_SIGN[joint] * 100.0 * load / DYNAMIXEL_FULL_TORQUE_NM[joint]
    raise _no_model(joint)


def effort_to_joint_force(joint: str, effort_pct: float, constants: EffortConstants | None = None) -> float:
    """Inverse of :func:`joint_force_to_effort`: the load (N or N·m) the world puts on ``joint``
    that an effort (stretch_body %) means, with the robot's motor ``constants`` (default the SE3's).
    The opposite of the motor's force (:func:`effort_to_motor_force`) for the lift and arm."""
    c = _SE3 if constants is None else constants
    if joint == "lift":
        return c.lift_force_n_per_a * (c.lift_i_feedforward_a - effort_pct * c.lift_i_max_a / 100.0)
    if joint == "arm":
        return -effort_pct * c.arm_force_n_per_a * c.arm_i_max_a / 100.0
    if joint in EFFORT_OF_JOINT:
        return -DYNAMIXEL_EFFORT_SIGN[joint] * effort_pct * DYNAMIXEL_FULL_TORQUE_NM[joint] / 100.0
    raise _no_model(joint)


def effort_to_motor_force(joint: str, effort_pct: float, constants: EffortConstants | None = None) -> float:
    """The lift's or arm's force (N) as stretch_body up to 0.3.4 reported it (``status['force']``,
    the authors' ``lift_effort``/``arm_effort``): ``force_N_per_A * (current - i_feedforward)`` with
    the motor current ``effort_pct / 100 * iMax`` (A) of the robot's ``constants`` (default SE3).

    Positive when the motor pushes the carriage up or the arm out beyond the lift's gravity
    feed-forward: the gripper pressing down on a bed gives a negative lift force, the arm pushed
    in a positive arm force. It is minus :func:`effort_to_joint_force`. ValueError for another joint.
    """
    c = _SE3 if constants is None else constants
    if joint == "lift":
        return c.lift_force_n_per_a * (effort_pct * c.lift_i_max_a / 100.0 - c.lift_i_feedforward_a)
    if joint == "arm":
        return c.arm_force_n_per_a * effort_pct * c.arm_i_max_a / 100.0
    raise ValueError(f"no motor force for joint {joint!r}; expected 'lift' or 'arm'")
