"""Wrench frames, gravity compensation, tare and the compensated base-frame source."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from controllers import CompensatedWrench, GravityCompensation, authors_sensor_to_robot, collect_fresh, express, wrench_transform
from robot_io import StretchKinematics, Tare, WrenchEstimate
from robot_io.sim import MockStretch, SimSensorConfig
from robot_io.kinematics import GripperLoad

KIN = StretchKinematics("RE1")  # the authors' robot: RE1 with the dexterous wrist


def _estimate(w, cov=None, frame="sensor") -> WrenchEstimate:
    return WrenchEstimate(t=1.0, wrench=np.asarray(w, float), covariance=np.eye(6) if cov is None else cov, frame=frame, seq=7)


@pytest.mark.parametrize("pitch", [0.0, -0.5, -math.pi / 4, 0.3])
def test_reproduces_the_authors_mapping_at_zero_roll(pitch: float) -> None:
    w = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3])
    ours = express(_estimate(w), KIN, {"wrist_pitch": pitch, "lift": 0.7, "arm": 0.2}).wrench
    np.testing.assert_allclose(ours, authors_sensor_to_robot(w, pitch, 0.0), atol=1e-4)


def test_zero_pitch_and_roll_is_the_fixed_mapping() -> None:
    w = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3])
    for kin in (KIN, StretchKinematics("SE3")):
        b = express(_estimate(w), kin, {}).wrench
        np.testing.assert_allclose(b, [w[1], -w[2], -w[0], w[4], -w[5], -w[3]], atol=1e-9)


def test_roll_spins_about_the_tool_axis_unlike_the_authors_matrix() -> None:
    """Roll keeps the component along the gripper (base -y at zero yaw and pitch); the authors'
    matrix applies roll on the robot side, which is wrong for roll != 0 (roll was 0 in their demos)."""
    w = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0])
    ours = express(_estimate(w), KIN, {"wrist_roll": 0.5}).wrench
    assert ours[1] == pytest.approx(-3.0, abs=1e-4)  # the tool-axis force is unchanged
    assert np.linalg.norm(ours[:3]) == pytest.approx(np.linalg.norm(w[:3]))
    assert not np.allclose(ours, authors_sensor_to_robot(w, 0.0, 0.5), atol=1e-2)


def test_any_yaw_pitch_roll_is_a_rotation_and_covariance_follows() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 6))
    cov = a @ a.T
    w = rng.normal(size=6)
    for _ in range(5):
        joints = {"wrist_yaw": rng.uniform(-1, 3), "wrist_pitch": rng.uniform(-1.5, 0.4), "wrist_roll": rng.uniform(-3, 3)}
        e = express(_estimate(w, cov), KIN, joints)
        r = KIN.sensor_to_base(joints)
        np.testing.assert_allclose(e.wrench[:3], r @ w[:3], atol=1e-12)
        np.testing.assert_allclose(e.covariance, wrench_transform(r) @ cov @ wrench_transform(r).T, atol=1e-12)
        assert np.linalg.eigvalsh(e.covariance).sum() == pytest.approx(np.trace(cov))  # trace is invariant
        assert e.frame == "base" and e.t == 1.0 and e.seq == 7


def test_moving_the_torque_reference_point() -> None:
    """about='frame' moves the moment to the target frame's origin: T' = R T + p x (R F)."""
    joints = {"lift": 0.7, "arm": 0.3}
    w = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])  # 10 N pushing back along the gripper
    e = express(_estimate(w), KIN, joints, frame="base", about="frame")
    p = KIN.fk(joints, "sensor").translation
    f = KIN.sensor_to_base(joints) @ w[:3]
    np.testing.assert_allclose(e.wrench[3:], np.cross(p, f), atol=1e-9)
    with pytest.raises(ValueError, match="about"):
        express(_estimate(w), KIN, joints, about="elbow")
    with pytest.raises(ValueError, match="sensor-frame"):
        express(_estimate(w, frame="base"), KIN, joints)


def test_gravity_compensation_removes_the_weight_change() -> None:
    g = GravityCompensation(KIN)
    level = {"wrist_pitch": 0.0}
    np.testing.assert_allclose(g.change(level), 0.0, atol=1e-12)
    down = {"wrist_pitch": -math.pi / 2 + 0.001}
    m = KIN.gripper_load.mass * 9.80665
    # level: weight along sensor +x; pointing down: along sensor +z
    np.testing.assert_allclose(g.change(down)[:3], [-m, 0.0, m], atol=1e-2)
    custom = GravityCompensation(KIN, load=GripperLoad(1.0, np.array([0.0, 0.0, 0.1])), tare_joints=down)
    np.testing.assert_allclose(custom.change(down), 0.0, atol=1e-12)
    assert custom.change(level)[0] == pytest.approx(9.80665, rel=1e-3)


@pytest.mark.parametrize("pitch", [-1.2, -0.6, 0.3])
def test_compensated_reading_is_zero_in_the_air_at_any_pitch(pitch: float) -> None:
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless(), lift=1.0, wrist_pitch=pitch, wrist_roll=0.4)
    raw = robot.wrench_sensor
    robot.sleep(0.2)
    assert np.linalg.norm(raw.read().force) > 0.3  # the biased sensor reads the weight change
    comp = CompensatedWrench(raw, robot, gravity=GravityCompensation(robot.kinematics))
    np.testing.assert_allclose(comp.read().wrench, 0.0, atol=1e-9)


def test_tare_zeroes_at_the_present_pose_and_round_trips() -> None:
    # at 0.58 (1/sqrt(3)) of the paper's error, where the 1.2 N bound below was set
    robot = MockStretch(seed=2, lift=1.0, sensor=SimSensorConfig().scaled(1 / math.sqrt(3)))
    comp = CompensatedWrench(robot.wrench_sensor, robot, frame="sensor")
    robot.sleep(0.2)
    tare = comp.tare(n=30)
    residual = np.mean([e.wrench for e in collect_fresh(comp, robot, 30, timeout=3.0)], axis=0)
    assert np.linalg.norm(residual[:3]) < 1.2  # mean of 30 noisy estimates after the tare
    assert 0.3 < float(np.linalg.norm(tare.spread[:3])) < 3.0  # the noise the tare saw (N)
    again = Tare.from_dict(json.loads(json.dumps(tare.to_dict())))
    np.testing.assert_array_equal(again.bias, tare.bias)
    np.testing.assert_array_equal(again.spread, tare.spread)
    with pytest.raises(ValueError, match="unknown tare keys"):
        Tare.from_dict({"bias": [0] * 6, "colour": 1})
    with pytest.raises(ValueError, match="at least one"):
        Tare.from_estimates([])
    with pytest.raises(ValueError, match="frame"):
        tare.apply(_estimate(np.zeros(6), frame="base"))


def test_collect_fresh_times_out_when_the_camera_stops() -> None:
    robot = MockStretch(seed=0)
    robot.sleep(0.2)
    robot.wrench_sensor.fail()
    robot.sleep(0.3)
    with pytest.raises(TimeoutError, match="fresh estimates"):
        collect_fresh(robot.wrench_sensor, robot, 5, timeout=0.5)
