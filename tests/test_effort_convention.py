"""One effort convention, stretch_body's (docs/conventions.md): the model's conversions agree
with the real driver's legacy forces and with each other, for each Stretch model."""

from __future__ import annotations

import pytest

from robot_io.specs import (
    DYNAMIXEL_EFFORT_SIGN,
    EFFORT_CONSTANTS,
    EFFORT_OF_JOINT,
    PITCH_TICKS_PER_PCT,
    XL430_TICKS_PER_PCT,
    effort_to_joint_force,
    effort_to_motor_force,
    joint_force_to_effort,
    model_effort_constants,
    robot_effort_constants,
)
from robot_io.stretch import LegacyForceModel, legacy_force_n


@pytest.mark.parametrize("model", sorted(EFFORT_CONSTANTS))
@pytest.mark.parametrize("pct", [-60.0, -5.0, 0.0, 12.0, 27.0, 80.0])
def test_motor_force_is_the_drivers_legacy_force_and_minus_the_load(model: str, pct: float) -> None:
    """The simulated recorder's lift and arm N (from the %) are what the stretch_body driver
    writes from the motor current that % stands for (``Stepper.effort_pct_to_current``)."""
    c = EFFORT_CONSTANTS[model]
    lift_a, arm_a = pct / 100.0 * c.lift_i_max_a, pct / 100.0 * c.arm_i_max_a
    assert effort_to_motor_force("lift", pct, c) == pytest.approx(
        legacy_force_n(lift_a, LegacyForceModel(c.lift_force_n_per_a, c.lift_i_feedforward_a)), abs=1e-9)
    assert effort_to_motor_force("arm", pct, c) == pytest.approx(
        legacy_force_n(arm_a, LegacyForceModel(c.arm_force_n_per_a, 0.0)), abs=1e-9)
    for joint in ("lift", "arm"):
        assert effort_to_motor_force(joint, pct, c) == pytest.approx(-effort_to_joint_force(joint, pct, c), abs=1e-9)


def test_a_press_down_reads_as_stretch_body_reads_it() -> None:
    """15 N from the bed pushing the gripper up: the lift's current drops 0.2 A below its 1.2 A
    feed-forward (SE3), a lift motor force of -15 N; the arm pushed in by 5 N reads +2.03 %."""
    lift = joint_force_to_effort("lift", 15.0)
    assert lift == pytest.approx(100.0 * (1.2 - 15.0 / 75.0) / 4.4)
    assert effort_to_motor_force("lift", lift) == pytest.approx(-15.0)
    arm = joint_force_to_effort("arm", -5.0)
    assert arm == pytest.approx(100.0 * 5.0 / 55.9 / 4.4) and arm > 0
    assert effort_to_motor_force("arm", arm) == pytest.approx(5.0)


@pytest.mark.parametrize("model", sorted(EFFORT_CONSTANTS))
@pytest.mark.parametrize("joint", sorted(EFFORT_OF_JOINT))
def test_effort_and_load_invert_each_other(model: str, joint: str) -> None:
    c = EFFORT_CONSTANTS[model]
    for load in (-3.0, 0.0, 0.4, 2.5):
        assert effort_to_joint_force(joint, joint_force_to_effort(joint, load, c), c) == pytest.approx(load, abs=1e-12)


def test_servo_efforts_are_in_the_servos_direction() -> None:
    """A load tilting the joint toward negative positions is held by the motor turning it toward
    positive ones: the roll reads that positive, the yaw and pitch (flipped servos) negative."""
    assert DYNAMIXEL_EFFORT_SIGN == {"wrist_yaw": -1.0, "wrist_pitch": -1.0, "wrist_roll": 1.0, "gripper": 1.0}
    assert joint_force_to_effort("wrist_roll", -0.7) == pytest.approx(50.0)
    assert joint_force_to_effort("wrist_yaw", -0.7) == pytest.approx(-50.0)
    assert joint_force_to_effort("wrist_pitch", -2.05) == pytest.approx(-50.0)
    assert PITCH_TICKS_PER_PCT / XL430_TICKS_PER_PCT == pytest.approx(1.999, abs=1e-3)  # the 2022 pitch scale


def test_the_robots_constants_or_the_se3s() -> None:
    assert model_effort_constants("RE1V0") == model_effort_constants("RE1") == EFFORT_CONSTANTS["RE1"]
    with pytest.raises(ValueError, match="'RE3'"):
        model_effort_constants("RE3")
    assert robot_effort_constants(object()) == EFFORT_CONSTANTS["SE3"]
    assert robot_effort_constants(type("R", (), {"effort_constants": EFFORT_CONSTANTS["RE2"]})()) == EFFORT_CONSTANTS["RE2"]
    with pytest.raises(TypeError, match="effort_constants"):
        robot_effort_constants(type("R", (), {"effort_constants": {"lift_i_max_a": 4.4}})())
    with pytest.raises(ValueError, match="'gripper'"):
        effort_to_motor_force("gripper", 10.0)
