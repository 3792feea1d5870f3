"""Stretch kinematics from the URDF: hand-computed poses, the authors' mapping, Jacobians, efforts."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robot_io import JOINTS, KinematicsError, StretchKinematics, urdf_path
from robot_io.kinematics import GRAVITY, R_BASE_SENSOR_LEVEL

MODELS = ("SE3", "RE2", "RE1")
#: The URDFs' joint axes are tilted by a few µrad (they are uncalibrated), so geometric
#: comparisons allow 1e-4 (m or unit vector components).
TOL = 1e-4


@pytest.fixture(scope="module", params=MODELS)
def kin(request) -> StretchKinematics:
    return StretchKinematics(request.param)


@pytest.fixture(scope="module")
def se3() -> StretchKinematics:
    return StretchKinematics("SE3")


def _random_joints(rng: np.random.Generator, kin: StretchKinematics) -> dict[str, float]:
    return {
        "base_x": rng.uniform(-1, 1),
        "base_theta": rng.uniform(-np.pi, np.pi),
        "lift": rng.uniform(0.1, 1.0),
        "arm": rng.uniform(0.0, 0.5),
        "wrist_yaw": rng.uniform(-1.2, 3.0),
        "wrist_pitch": rng.uniform(-1.4, 0.4),
        "wrist_roll": rng.uniform(-2.5, 2.5),
        "gripper": rng.uniform(-50, 50),
    }


def test_authors_mapping_at_zero_pitch_and_roll(kin: StretchKinematics) -> None:
    """base Fx = sensor Fy, base Fy = -sensor Fz, base Fz = -sensor Fx, wherever lift, arm and base are."""
    rng = np.random.default_rng(1)
    for _ in range(5):
        joints = {"base_x": rng.uniform(-1, 1), "lift": rng.uniform(0, 1.1), "arm": rng.uniform(0, 0.52)}
        r = kin.sensor_to_base(joints)
        f_s = rng.normal(size=3)
        f_b = r @ f_s
        np.testing.assert_allclose(f_b, [f_s[1], -f_s[2], -f_s[0]], atol=1e-9)
    np.testing.assert_allclose(kin.sensor_to_base({}), R_BASE_SENSOR_LEVEL, atol=1e-9)


def test_hand_computed_grasp_center_se3(se3: StretchKinematics) -> None:
    """Lift 0.6 m, arm 0.25 m (0.0625 m per segment), wrist at zero: the reference FK values."""
    p = se3.fk({"lift": 0.6, "arm": 0.25}, "grasp_center").translation
    np.testing.assert_allclose(p, [-0.0213, -0.6648, 0.7097], atol=5e-4)
    p0 = se3.fk({"lift": 0.0, "arm": 0.25}, "grasp_center").translation
    assert p0[2] == pytest.approx(0.1097, abs=5e-4)


def test_prismatic_joints_move_one_to_one(kin: StretchKinematics) -> None:
    a = kin.fk({"lift": 0.5, "arm": 0.1}, "sensor").translation
    b = kin.fk({"lift": 0.8, "arm": 0.1}, "sensor").translation
    c = kin.fk({"lift": 0.5, "arm": 0.4}, "sensor").translation
    np.testing.assert_allclose(b - a, [0, 0, 0.3], atol=TOL)  # lift raises straight up
    np.testing.assert_allclose(c - a, [0, -0.3, 0], atol=TOL)  # the arm extends toward -y


def test_base_pose_in_odom(kin: StretchKinematics) -> None:
    joints = {"lift": 0.7, "arm": 0.2}
    p_base = kin.fk(joints, "grasp_center").translation
    th, x, y = 0.7, 0.4, -0.2
    q = kin.configuration({**joints, "base_x": x, "base_theta": th}, base_y=y)
    p_odom = kin.fk(q, "grasp_center", "odom").translation
    rz = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    np.testing.assert_allclose(p_odom, rz @ p_base + [x, y, 0], atol=1e-9)
    # the base frame does not care where the base is
    np.testing.assert_allclose(kin.fk(q, "grasp_center").translation, p_base, atol=1e-9)


def test_wrist_pitch_tilts_the_gripper_down(kin: StretchKinematics) -> None:
    """Negative pitch points the gripper (sensor z) down; at -pi/2 straight down."""
    z_axis = lambda pitch: kin.sensor_to_base({"lift": 0.8, "wrist_pitch": pitch})[:, 2]
    assert z_axis(-np.pi / 4)[2] == pytest.approx(-np.sin(np.pi / 4), abs=TOL)
    np.testing.assert_allclose(z_axis(-np.pi / 2), [0, 0, -1], atol=1e-3)
    # pitch rotates about the horizontal axis along base x: sensor y (forward) stays put
    np.testing.assert_allclose(kin.sensor_to_base({"wrist_pitch": -0.7})[:, 1], [1, 0, 0], atol=TOL)


def test_wrist_yaw_turns_about_vertical(kin: StretchKinematics) -> None:
    g0 = kin.fk({"lift": 0.8, "arm": 0.2}, "grasp_center").translation
    for yaw in (0.5, 1.5, -1.0):
        pose = kin.fk({"lift": 0.8, "arm": 0.2, "wrist_yaw": yaw}, "grasp_center")
        assert pose.translation[2] == pytest.approx(g0[2], abs=TOL)
        assert kin.sensor_to_base({"wrist_yaw": yaw})[2, 2] == pytest.approx(0.0, abs=TOL)  # gripper stays level
    w = kin.fk({"lift": 0.8, "arm": 0.2}, "wrist").translation
    d0, d1 = g0[:2] - w[:2], kin.fk({"lift": 0.8, "arm": 0.2, "wrist_yaw": 1.0}, "grasp_center").translation[:2] - w[:2]
    assert np.linalg.norm(d1) == pytest.approx(np.linalg.norm(d0), rel=0.05)  # swings around the yaw axis


def test_wrist_roll_spins_about_the_gripper_axis(kin: StretchKinematics) -> None:
    r0 = kin.sensor_to_base({})
    r1 = kin.sensor_to_base({"wrist_roll": 0.8})
    np.testing.assert_allclose(r1[:, 2], r0[:, 2], atol=TOL)  # the tool axis stays
    assert r1[:, 0] @ r0[:, 0] == pytest.approx(np.cos(0.8), abs=TOL)


def test_frames_exist_and_camera_looks_at_the_gripper(kin: StretchKinematics) -> None:
    joints = {"lift": 0.7, "arm": 0.2}
    for name in StretchKinematics.FRAME_NAMES:
        assert np.all(np.isfinite(kin.fk(joints, name).translation))
    cam = kin.fk(joints, "camera", "sensor")
    assert cam.rotation[:, 2] @ [0, 0, 1] > 0.9  # optical axis along the gripper
    np.testing.assert_allclose(cam.rotation[:, 0], [0, -1, 0], atol=TOL)  # image right = sensor -y
    assert cam.rotation[0, 1] > 0.9  # image down is about sensor +x
    tips = [kin.fk(joints, f, "sensor").translation for f in ("fingertip_left", "fingertip_right")]
    assert all(t[2] > 0.15 for t in tips)  # fingertips lie out along sensor z


def _numeric_local_jacobian(kin: StretchKinematics, joints: dict[str, float], frame: str, eps: float = 1e-6) -> np.ndarray:
    q = kin.configuration(joints)
    m0 = kin.fk(q, frame, "odom")
    jac = np.zeros((6, len(JOINTS)))
    for k, name in enumerate(JOINTS):
        if name == "gripper":
            continue
        if name == "base_x":  # motion along the heading
            th = joints["base_theta"]
            qp = kin.configuration({**joints, "base_x": joints["base_x"] + eps * np.cos(th)}, base_y=eps * np.sin(th))
        else:
            qp = kin.configuration({**joints, name: joints[name] + eps})
        m1 = kin.fk(qp, frame, "odom")
        jac[:3, k] = m0.rotation.T @ (m1.translation - m0.translation) / eps
        jac[3:, k] = pin.log3(m0.rotation.T @ m1.rotation) / eps
    return jac


def test_jacobian_matches_finite_differences(kin: StretchKinematics) -> None:
    rng = np.random.default_rng(7)
    for _ in range(4):
        joints = _random_joints(rng, kin)
        for frame in ("sensor", "grasp_center"):
            np.testing.assert_allclose(
                kin.sensor_jacobian(joints, frame), _numeric_local_jacobian(kin, joints, frame), atol=2e-5
            )
    pose, jac = kin.fk_and_jacobian(joints)
    np.testing.assert_allclose(jac, kin.sensor_jacobian(joints), atol=1e-12)
    np.testing.assert_allclose(pose.translation, kin.fk(joints, "sensor").translation, atol=1e-12)
    assert np.all(jac[:, JOINTS.index("gripper")] == 0)


def test_joint_efforts_from_a_wrench(kin: StretchKinematics) -> None:
    """Jacobian transpose: a 10 N upward push loads the lift with +10 N; a pull outward loads the arm."""
    joints = {"lift": 0.7, "arm": 0.3}
    r = kin.sensor_to_base(joints)
    up = np.concatenate([r.T @ [0, 0, 10.0], np.zeros(3)])
    tau = kin.joint_efforts(joints, up)
    assert tau[JOINTS.index("lift")] == pytest.approx(10.0, abs=1e-3)
    assert tau[JOINTS.index("arm")] == pytest.approx(0.0, abs=1e-3)
    out = np.concatenate([r.T @ [0, -5.0, 0], np.zeros(3)])  # pulling along the extension direction
    assert kin.joint_efforts(joints, out)[JOINTS.index("arm")] == pytest.approx(5.0, abs=1e-3)
    fwd = np.concatenate([r.T @ [3.0, 0, 0], np.zeros(3)])
    assert kin.joint_efforts(joints, fwd)[JOINTS.index("base_x")] == pytest.approx(3.0, abs=1e-3)
    # virtual work: tau . qdot == w . twist for any joint rates
    rng = np.random.default_rng(3)
    w, qd = rng.normal(size=6), rng.normal(size=8)
    assert kin.joint_efforts(joints, w) @ qd == pytest.approx(w @ (kin.sensor_jacobian(joints) @ qd), rel=1e-9)
    with pytest.raises(KinematicsError, match="shape"):
        kin.joint_efforts(joints, np.zeros(3))


def test_gravity_wrench_of_the_gripper(kin: StretchKinematics) -> None:
    load = kin.gripper_load
    assert 0.1 < load.mass < 1.0  # roll link + gripper + fingers from the URDF
    w = kin.gravity_wrench({})
    np.testing.assert_allclose(w[:3], [load.mass * GRAVITY, 0, 0], atol=1e-9)  # sensor x points down
    np.testing.assert_allclose(w[3:], np.cross(load.com_sensor, w[:3]), atol=1e-12)
    down = kin.gravity_wrench({"wrist_pitch": -np.pi / 2})
    assert down[2] == pytest.approx(load.mass * GRAVITY, rel=1e-3)  # gripper hangs along +z


def test_bad_models_frames_and_files() -> None:
    with pytest.raises(KinematicsError, match="unknown Stretch model 'RE9'"):
        StretchKinematics("RE9")
    with pytest.raises(KinematicsError, match="does not exist"):
        urdf_path("SE3", "tool_banana")
    with pytest.raises(KinematicsError, match="not found"):
        StretchKinematics(urdf="/nonexistent/stretch.urdf")
    with pytest.raises(KinematicsError, match="dexterous wrist"):
        StretchKinematics(urdf=urdf_path("RE1", "tool_stretch_gripper"))
    kin = StretchKinematics("SE3")
    with pytest.raises(KinematicsError, match="unknown frame 'elbow'"):
        kin.fk({}, "elbow")
    with pytest.raises(KinematicsError, match="shape"):
        kin.fk(np.zeros(3), "sensor")
    with pytest.raises(KeyError, match="unknown joint 'elbow'"):
        kin.configuration({"elbow": 1.0})
