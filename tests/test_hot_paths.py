"""The per-sample shortcuts give what the checked, uncached paths give, bit for bit.

The kinematics cache (keyed on the configuration), the status memo, the unchecked estimate
constructors, the small-input numerics, the remembered braking distance, the mock's reuse of
its efforts and joint states: each is compared here with a fresh computation, and the public
boundaries are shown to still refuse bad input.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from controllers.motion_profile import _braking_distance, braking_distance
from controllers.vectors import unit
from controllers.wiping_law import _wiping_step, wiping_step
from robot_io import InvalidWrenchError, JointState, RobotStatus, StretchKinematics, Tare, WrenchEstimate
from robot_io.sim import MockStretch
from robot_io.util import numeric
from robot_io.wrench import estimate_unchecked, replace_unchecked


@pytest.fixture(scope="module")
def kin() -> StretchKinematics:
    return StretchKinematics("SE3")


def _joints(rng: np.random.Generator) -> dict[str, float]:
    return {"base_x": rng.uniform(-1, 1), "base_theta": rng.uniform(-np.pi, np.pi), "lift": rng.uniform(0.1, 1.0),
            "arm": rng.uniform(0.0, 0.5), "wrist_yaw": rng.uniform(-1.2, 3.0), "wrist_pitch": rng.uniform(-1.4, 0.4),
            "wrist_roll": rng.uniform(-2.5, 2.5), "gripper": 0.0}


def _fresh(kin: StretchKinematics, q: np.ndarray, frame: str, relative_to: str) -> tuple[np.ndarray, np.ndarray]:
    """The pose as fk computed it before the cache: framesForwardKinematics on new data."""
    data = kin.model.createData()
    pin.framesForwardKinematics(kin.model, data, q)
    o_f = data.oMf[kin._fid(frame)]
    ref = pin.SE3.Identity() if relative_to == "odom" else data.oMf[kin._fid(relative_to)]
    rel = ref.actInv(o_f)
    return rel.rotation.copy(), rel.translation.copy()


def _status(joints: dict[str, float], t: float = 0.0) -> RobotStatus:
    return RobotStatus(time=t, joints={n: JointState(v, 0.0, False) for n, v in joints.items()}, efforts={}, runstop=False)


def test_fk_cache_equals_fresh_computation_bit_for_bit(kin: StretchKinematics) -> None:
    rng = np.random.default_rng(0)
    configs = [kin.configuration(_joints(rng)) for _ in range(2 * 4 + 3)]  # more than the cache holds
    for _ in range(3):  # hits, evictions and misses in turn
        for q in configs:
            for frame, rel in (("sensor", "base"), ("grasp_center", "odom"), ("camera", "wrist")):
                pose = kin.fk(q, frame, rel)
                r, p = _fresh(kin, q, frame, rel)
                assert pose.rotation.tobytes() == r.tobytes() and pose.translation.tobytes() == p.tobytes()
            full = pin.computeFrameJacobian(kin.model, kin.model.createData(), q, kin._fid("sensor"), pin.LOCAL)
            assert kin.sensor_jacobian(q).tobytes() == (full @ kin._selection).tobytes()


def test_fk_cache_follows_a_joint_change_and_a_mutated_input(kin: StretchKinematics) -> None:
    joints = _joints(np.random.default_rng(1))
    q = kin.configuration(joints)
    before = kin.fk(q, "grasp_center").translation
    q[kin._q_order[4]] += 0.05  # the lift, changed in place in the caller's array
    after = kin.fk(q, "grasp_center").translation
    assert after[2] == pytest.approx(before[2] + 0.05, abs=1e-9)
    assert after.tobytes() == _fresh(kin, q, "grasp_center", "base")[1].tobytes()
    moved = dict(joints, lift=joints["lift"] + 0.05)
    assert kin.fk(moved, "grasp_center").translation.tobytes() == after.tobytes()


def test_fk_results_are_the_callers_own(kin: StretchKinematics) -> None:
    q = kin.configuration(_joints(np.random.default_rng(2)))
    pose = kin.fk(q, "sensor")
    pose.translation[:] = 0.0  # the caller may scribble on its copy
    pose.rotation[:] = 0.0
    jac = kin.sensor_jacobian(q)
    jac[:] = 0.0
    r, p = _fresh(kin, q, "sensor", "base")
    assert kin.fk(q, "sensor").translation.tobytes() == p.tobytes()
    assert kin.sensor_to_base(q).tobytes() == r.tobytes()
    assert np.any(kin.sensor_jacobian(q) != 0.0)


def test_status_memo_follows_a_changed_joint_state(kin: StretchKinematics) -> None:
    joints = _joints(np.random.default_rng(3))
    status = _status(joints)
    first = kin.fk(status, "grasp_center").translation
    assert first.tobytes() == kin.fk(joints, "grasp_center").translation.tobytes()
    status.joints["lift"] = JointState(joints["lift"] + 0.1, 0.0, False)  # a mutated status
    moved = kin.fk(status, "grasp_center").translation
    assert moved[2] == pytest.approx(first[2] + 0.1, abs=1e-9)
    assert moved.tobytes() == kin.fk(dict(joints, lift=joints["lift"] + 0.1), "grasp_center").translation.tobytes()


def test_configuration_still_refuses_unknown_joints_and_bad_shapes(kin: StretchKinematics) -> None:
    with pytest.raises(KeyError, match="unknown joint"):
        kin.fk({"lift": 0.5, "elbow": 1.0}, "sensor")
    with pytest.raises(ValueError, match="shape"):
        kin.fk(np.zeros(3), "sensor")
    with pytest.raises(ValueError, match="unknown frame"):
        kin.fk(kin.configuration({}), "nowhere")


def _same(a: WrenchEstimate, b: WrenchEstimate) -> bool:
    """Field by field, arrays by their bytes."""
    def key(e: WrenchEstimate) -> list:
        return [v.tobytes() if isinstance(v, np.ndarray) else v for v in (getattr(e, f.name) for f in dataclasses.fields(e))]
    return type(a) is type(b) and key(a) == key(b)


def test_unchecked_estimates_equal_checked_ones() -> None:
    w, cov = np.arange(6.0), np.eye(6) * 0.5
    checked = WrenchEstimate(t=1.0, wrench=w.copy(), covariance=cov.copy(), seq=3, age=0.1, raw=w.copy())
    fast = estimate_unchecked(t=1.0, wrench=w.copy(), covariance=cov.copy(), seq=3, age=0.1, raw=w.copy())
    assert _same(fast, checked) and fast.to_dict() == checked.to_dict()
    moved = replace_unchecked(checked, wrench=w + 1.0, frame="base")
    assert _same(moved, dataclasses.replace(checked, wrench=w + 1.0, frame="base"))
    assert moved.raw is checked.raw and checked.frame == "sensor"
    assert _same(Tare(np.ones(6)).apply(checked), dataclasses.replace(checked, wrench=w - 1.0))
    with pytest.raises(InvalidWrenchError):  # the constructor still checks
        WrenchEstimate(t=0.0, wrench=[np.nan, 0, 0, 0, 0, 0], covariance=cov)


def test_small_numerics_match_numpy_bit_for_bit() -> None:
    rng = np.random.default_rng(4)
    for n in range(1, 11):
        for _ in range(300):
            rows = [rng.standard_normal(3) * 10.0 ** rng.integers(-6, 6) for _ in range(n)]
            if rng.random() < 0.1:
                rows = [rng.choice([0.0, -0.0], size=3) for _ in range(n)]
            assert numeric.mean_rows(rows).tobytes() == np.mean(rows, axis=0).tobytes()
            vals = [float(r[0]) for r in rows]
            assert np.float64(numeric.mean(vals)).tobytes() == np.float64(np.mean(vals)).tobytes()
            assert numeric.norm(rows[0]) == float(np.linalg.norm(rows[0]))


def test_wiping_core_equals_the_checked_law() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        f, d, last, normal = (rng.standard_normal(3) * s for s in (5.0, 1.0, 1.0, 1.0))
        kw = dict(gain=0.002, step=0.01, last_normal=last, min_force=0.5, max_normal_step=0.001, search_step=0.002,
                  integral=float(rng.normal(0, 1e-3)), normal=normal, along_normal=bool(rng.random() < 0.5),
                  max_force=10.0)
        ref = wiping_step(f, 5.0, d, **kw)
        fast = _wiping_step(f, 5.0, unit("d", d), 0.002, 0.01, 0.5, 0.001, 0.002, kw["integral"], np.radians(10.0),
                            unit("l", last), unit("n", normal), kw["along_normal"], 10.0)
        for name in ("displacement", "normal_part", "tangential_part", "normal"):
            assert getattr(fast, name).tobytes() == getattr(ref, name).tobytes()
        assert (fast.in_contact, fast.force_magnitude) == (ref.in_contact, ref.force_magnitude)
    with pytest.raises(ValueError, match="gain"):  # the public law still checks its arguments
        wiping_step([1.0, 0, 0], 5.0, [0, 1.0, 0], gain=-1.0, step=0.01)


def test_remembered_braking_distance_is_ruckigs() -> None:
    _braking_distance.cache_clear()
    first = braking_distance(0.05, 0.3, 3.0, 0.01)
    assert braking_distance(0.05, 0.3, 3.0, 0.01) == first and _braking_distance.cache_info().hits == 1
    _braking_distance.cache_clear()
    assert braking_distance(np.float64(0.05), 0.3, 3.0, 0.01) == first  # computed afresh
    assert braking_distance(0.0, 0.3, 3.0) == 0.0


def test_mock_status_reuse_matches_fresh_values() -> None:
    robot = MockStretch(seed=0)
    z0 = robot.true_grasp_position("odom")[2]
    a, b = robot.get_status(), robot.get_status()  # the same instant: same noiseless efforts, new noise
    assert a.joints["lift"] is b.joints["lift"]  # a held joint's state object is kept
    assert a.efforts != b.efforts
    robot.move_by("lift", 0.01)
    robot.sleep(0.1)
    c = robot.get_status()
    assert c.joints["lift"] is not a.joints["lift"] and c.position("lift") != a.position("lift")
    # the status's lift is the simulation's own: the grasp centre rose by as much (the lift is vertical)
    assert robot.true_grasp_position("odom")[2] - z0 == pytest.approx(c.position("lift") - a.position("lift"), abs=1e-12)


def test_mock_effort_memo_gives_the_same_readings_as_none() -> None:
    memo, fresh = MockStretch(seed=3), MockStretch(seed=3)
    for robot in (memo, fresh):
        robot.move_by("lift", -0.02, speed=0.05)
    for _ in range(40):
        for _ in range(2):  # the second reading at one instant comes from the memo
            fresh._effort_model._memo = None
            assert memo.get_status().efforts == fresh.get_status().efforts
        for robot in (memo, fresh):
            robot.sleep(0.02)


def test_simulator_boundaries_still_check_their_input() -> None:
    from robot_io.sim import SimSensorConfig, SimulatedWrenchSensor
    from robot_io.sim.contact import total_wrench, wrench_about

    sensor = SimulatedWrenchSensor(lambda: 0.0, SimSensorConfig(), seed=0)
    with pytest.raises(InvalidWrenchError):
        sensor.update(0.0, np.array([0.0, np.inf, 0.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="about_point"):
        total_wrench([], [0.0, np.nan, 0.0])
    assert total_wrench([], [0.0, 0.0, 0.0]).tobytes() == wrench_about([], 0.0, 0.0, 0.0).tobytes()


def test_fk_and_jacobian_places_the_frame_in_its_own_base(kin: StretchKinematics) -> None:
    rng = np.random.default_rng(6)
    q1, q2 = kin.configuration(_joints(rng)), kin.configuration(_joints(rng))
    kin.fk(q1, "sensor")  # another configuration's base pose in the shared data before
    pose, jac = kin.fk_and_jacobian(q2, "grasp_center")
    r, p = _fresh(kin, q2, "grasp_center", "base")
    assert pose.rotation.tobytes() == r.tobytes() and pose.translation.tobytes() == p.tobytes()
    assert jac.tobytes() == kin.sensor_jacobian(q2, "grasp_center").tobytes()
