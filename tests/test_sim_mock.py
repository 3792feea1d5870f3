"""The simulated Stretch: contact forces, blanket tether, efforts, determinism, sensor and camera."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot_io import JOINTS, JointLimitError, UnknownJointError
from robot_io.sim import MockConfig, MockStretch, SceneConfig, SimSensorConfig
from robot_io.sim.mock import FINGERTIP_RADIUS_M
from robot_io.specs import EFFORT_CONSTANTS, LIFT_I_FEEDFORWARD_A, STEPPER_I_MAX_A

NOISELESS = SimSensorConfig.noiseless()


def _lowest_tip_z(robot: MockStretch, lift: float) -> float:
    pos = robot.get_status().positions()
    pos["lift"] = lift
    q = robot.kinematics.configuration(pos)
    return min(robot.kinematics.fk(q, f, "odom").translation[2] for f in ("fingertip_left", "fingertip_right"))


def _pressed_robot(depth: float, pitch: float = -1.57) -> MockStretch:
    """Gripper over the bare mattress (head end, no blanket, no limb), fingertips ``depth`` deep."""
    robot = MockStretch(seed=0, sensor=NOISELESS, base_x=1.2, lift=0.9, arm=0.3, wrist_pitch=pitch, gripper=0.0)
    # fingertip spheres touch when their centre is one radius above the mattress
    z_touch = robot.scene.bed_height + FINGERTIP_RADIUS_M
    lift = 0.9 - (_lowest_tip_z(robot, 0.9) - z_touch) - depth
    robot.move_to("lift", lift, speed=0.05)
    assert robot.wait_until_stopped(timeout=20)
    robot.sleep(0.2)
    return robot


@pytest.mark.parametrize("depth", [0.002, 0.005])
def test_pressing_into_the_mattress_gives_the_stiffness_force(depth: float) -> None:
    robot = _pressed_robot(depth)
    k = robot.scene.mattress_stiffness
    contacts = robot.contacts
    assert sorted(c.sphere for c in contacts) == ["fingertip_left", "fingertip_right"]
    assert all(c.surface == "mattress" for c in contacts)
    for c in contacts:
        assert c.depth == pytest.approx(depth, abs=1e-5)
        assert c.normal_force == pytest.approx(k * depth, rel=1e-3)
    # base frame: the mattress pushes the gripper up with 2 k d
    r = robot.kinematics.sensor_to_base(robot.get_status())
    f_base = r @ robot.contact_wrench()[:3]
    np.testing.assert_allclose(f_base, [0.0, 0.0, 2 * k * depth], atol=2e-3 * k * depth)
    # sensor frame: the gripper points down (sensor z down), so the push reads as -Fz
    f_sensor = robot.contact_wrench()[:3]
    assert f_sensor[2] == pytest.approx(-2 * k * depth, rel=2e-3)
    assert abs(f_sensor[0]) < 0.02 and abs(f_sensor[1]) < 0.02  # pitch -1.57 is 0.8 mrad short of straight down


def test_sensor_reads_contact_plus_weight_change_like_a_biased_ati() -> None:
    robot = _pressed_robot(0.004)
    kin = robot.kinematics
    status = robot.get_status()
    level = dict(status.positions(), wrist_pitch=0.0, wrist_roll=0.0)
    expected = robot.contact_wrench() + kin.gravity_wrench(status) - kin.gravity_wrench(level)
    np.testing.assert_allclose(robot.true_wrench(), expected, atol=1e-9)
    est = robot.wrench_sensor.read()
    assert est is not None and est.frame == "sensor"
    np.testing.assert_allclose(est.wrench, robot.true_wrench(), atol=1e-9)  # noiseless and at rest
    # in the level pose and in the air, the biased sensor reads zero
    air = MockStretch(seed=0, sensor=NOISELESS, lift=1.0, wrist_pitch=0.0)
    np.testing.assert_allclose(air.true_wrench(), np.zeros(6), atol=1e-9)


def test_lift_effort_drops_when_pressing_down() -> None:
    air = MockStretch(seed=0, sensor=NOISELESS, lift=1.0, wrist_pitch=0.0, config=MockConfig(effort_noise_pct=0.0))
    static = 100 * LIFT_I_FEEDFORWARD_A / STEPPER_I_MAX_A
    assert air.get_status().efforts["lift_effort"] == pytest.approx(static, abs=1e-6)  # ≈ 27 %, as on an SE3
    pressed = _pressed_robot(0.006)
    pressed.config = MockConfig(effort_noise_pct=0.0)
    assert pressed.get_status().efforts["lift_effort"] < static - 2.0  # the bed carries part of the load


def _grasp_blanket(robot: MockStretch) -> None:
    robot.set_velocity("lift", -0.03)
    while robot.true_wrench("base")[2] < 3.0:
        robot.sleep(0.01)
        assert robot.now() < 20, "never reached the blanket"
    robot.stop()
    robot.close_gripper()
    robot.wait_until_stopped()
    assert robot.world.blanket_state().grasped
    robot.move_by("lift", 0.05, speed=0.05)
    robot.wait_until_stopped()


def test_blanket_tether_tightens_once_the_slack_is_used_up() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS)
    _grasp_blanket(robot)
    robot.set_velocity("base_x", 0.05)
    taut_at = robot.scene.blanket_foot_x + robot.world.tether_length
    slack_fx, taut_fx = [], []
    while robot.now() < 60:
        robot.sleep(0.05)
        grasp_x = robot.true_grasp_position("odom")[0]
        fx = -robot.true_wrench("base")[0]  # the blanket pulls the gripper back (-x)
        state = robot.world.blanket_state()
        if state.tension == 0.0:
            slack_fx.append(fx)
        else:
            taut_fx.append((grasp_x, fx, state.tension))
        if state.tension > 8.0:
            break
    robot.stop()
    assert slack_fx and max(slack_fx) < 1.5  # only drag while slack
    assert taut_fx, "the tether never went taut"
    xs, fxs, tens = map(np.array, zip(*taut_fx))
    assert xs[0] > taut_at - 0.25  # taut only near the geometric tether length
    assert fxs[-1] > 2.5 + max(slack_fx)  # a 2.5 N horizontal threshold trips once taut
    assert np.all(np.diff(tens) > -0.5)  # rising
    assert robot.world.blanket_state().edge_x > robot.scene.blanket_top_x + 0.3  # the blanket was pulled up


def _script(robot: MockStretch) -> list[np.ndarray]:
    out = []
    robot.set_velocity("lift", -0.04)
    for _ in range(40):
        robot.sleep(0.1)
        est = robot.wrench_sensor.read()
        out.append(np.concatenate([est.wrench, list(robot.get_status().efforts.values())]))
    robot.stop()
    return out


def test_same_seed_same_run_and_different_seed_differs() -> None:
    a, b = _script(MockStretch(seed=3)), _script(MockStretch(seed=3))
    np.testing.assert_array_equal(np.array(a), np.array(b))
    c = _script(MockStretch(seed=4))
    assert not np.allclose(np.array(a), np.array(c))


def test_randomized_scene_is_reproducible() -> None:
    s1 = SceneConfig.randomized(np.random.default_rng(5))
    s2 = SceneConfig.randomized(np.random.default_rng(5))
    assert s1 == s2
    r = MockStretch(seed=5, scene=s1, sensor=NOISELESS)
    assert r.scene.bed_height == s1.bed_height != SceneConfig().bed_height
    # the default start puts the grasp centre over the blanket's top edge, wherever the edge is
    g = r.true_grasp_position("odom")
    assert g[0] == pytest.approx(s1.blanket_top_x - 0.04, abs=1e-6)
    assert r.world.surface_height(g[0], g[1]) == pytest.approx(s1.bed_height + s1.blanket_thickness)


def test_the_default_start_is_a_height_over_the_bed() -> None:
    """The default start's lift moves with the bed, so the fingertips hang the same ~13.6 cm over
    the mattress on a low or a high bed; at a fixed 0.80 m lift a 0.75 m bed would start the
    trial with the fingertips in the mattress. A given lift is kept as it is."""
    heights = []
    for bed in (0.45, 0.60, 0.75):
        r = MockStretch(seed=0, scene=SceneConfig(bed_height=bed), sensor=NOISELESS)
        status = r.get_status()
        assert status.position("lift") == pytest.approx(0.80 + bed - 0.60)
        tip = r.kinematics.fk(r.kinematics.configuration(status.positions()), "fingertip_left", "base").translation
        heights.append(tip[2] - bed)
        assert np.linalg.norm(r.true_contact_wrench()) == 0.0  # nothing touches at the start
    assert max(heights) - min(heights) < 1e-9 and 0.10 < heights[0] < 0.15
    assert MockStretch(seed=0, scene=SceneConfig(bed_height=0.75), lift=0.9).get_status().position("lift") == 0.9
    # a bed the default start cannot clear is refused by the scene, naming the lift's reach
    with pytest.raises(ValueError, match=r"SceneConfig.bed_height = 0.95 is outside .* \[0.2, 0.9\] .*lift reaches 1.1 m"):
        SceneConfig(bed_height=0.95)
    top = MockStretch(seed=0, scene=SceneConfig(bed_height=0.9), sensor=NOISELESS)  # the highest bed: lift at the top
    assert top.get_status().position("lift") == pytest.approx(top.joint_specs["lift"].upper)


def test_the_scenes_bed_bound_is_the_default_starts_reach() -> None:
    from robot_io.sim.mock_config import DEFAULT_START, DEFAULT_START_BED_HEIGHT
    from robot_io.sim.scene import _RANGES, LIFT_MAX_M, START_LIFT_OVER_BED_M

    assert START_LIFT_OVER_BED_M == pytest.approx(DEFAULT_START["lift"] - DEFAULT_START_BED_HEIGHT)
    assert _RANGES["bed_height"][1] == pytest.approx(LIFT_MAX_M - START_LIFT_OVER_BED_M)
    assert LIFT_MAX_M == MockStretch(seed=0, sensor=NOISELESS).joint_specs["lift"].upper


def test_start_pose_and_config_are_validated() -> None:
    with pytest.raises(JointLimitError, match="lift: position 2 m is above the upper limit 1.1 m"):
        MockStretch(lift=2.0)
    with pytest.raises(UnknownJointError, match="elbow"):
        MockStretch(elbow=0.3)
    with pytest.raises(ValueError, match="physics_dt"):
        MockConfig(physics_dt=0.5)
    with pytest.raises(ValueError, match="effort_noise_pct"):
        MockConfig(effort_noise_pct=-1)
    # a seed is a non-negative int: 1.7 must not quietly become 1, -1 is named, not numpy's error
    for bad in (1.7, -1, "3", True):
        with pytest.raises(ValueError, match="seed must be a non-negative int"):
            MockStretch(seed=bad)
    assert MockStretch(seed=np.int64(3), sensor=NOISELESS).seed == 3
    # a NaN start position is blamed on its own joint, not on base_x derived from it
    with pytest.raises(ValueError, match=r"MockConfig.start\['lift'\]: expected a finite float, got nan"):
        MockStretch(lift=float("nan"))


def test_simulated_time_and_camera() -> None:
    robot = MockStretch(seed=0)
    assert robot.now() == 0.0
    robot.sleep(1.0)
    assert robot.now() == pytest.approx(1.0)
    f = robot.get_frame()
    assert f.image.shape == (480, 640, 3) and f.image.dtype == np.uint8
    assert f.t == pytest.approx(30 / 30.0) and f.seq == 30
    robot.sleep(0.02)
    assert robot.get_frame().t == f.t  # same camera tick: same capture time
    robot.sleep(0.02)
    assert robot.get_frame().t > f.t


def test_sensor_goes_stale_when_the_camera_fails() -> None:
    robot = MockStretch(seed=0)
    robot.sleep(0.5)
    first = robot.wrench_sensor.read()
    assert first is not None and not first.stale and first.age < 0.2
    robot.wrench_sensor.fail()
    robot.sleep(0.5)
    late = robot.wrench_sensor.read()
    assert late.stale and late.seq <= first.seq + 3 and late.age > 0.2


def test_sensor_default_noise_matches_the_paper() -> None:
    robot = MockStretch(seed=1, lift=1.0, wrist_pitch=0.0)  # in the air: the truth is zero
    errs, last = [], -1
    for _ in range(1500):
        robot.sleep(1 / 30)
        est = robot.wrench_sensor.read()
        if est is not None and est.seq != last:
            errs.append(est.wrench)
            last = est.seq
    errs = np.array(errs)
    rmse_f = math.sqrt(np.mean(errs[:, :3] ** 2))  # RMS over samples and axes, as the paper's Table I
    assert 1.688 * 0.85 < rmse_f < 1.688 * 1.25  # bias drift adds a little over 50 s


def test_every_joint_in_status_and_base_odometry() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS, lift=1.0)
    s = robot.get_status()
    assert tuple(s.joints) == JOINTS
    robot.move_to("base_theta", math.pi / 2, speed=0.5)
    robot.wait_until_stopped()
    robot.move_by("base_x", 0.2, speed=0.1)
    robot.wait_until_stopped()
    s = robot.get_status()
    x0 = MockStretch(seed=0, lift=1.0).get_status().position("base_x")
    assert s.extra["odom_x"] == pytest.approx(x0, abs=1e-9)
    assert s.extra["odom_y"] == pytest.approx(0.2, abs=1e-6)  # drove along its new heading (+y)


def test_effort_play_lags_the_load_by_the_friction_band() -> None:
    from robot_io.sim.efforts import REALISTIC_EFFORT_PLAY, _play
    from robot_io.specs import effort_to_joint_force

    # the operator itself: inside the band nothing changes; beyond it the output trails by half the band
    assert _play(0.0, 3.0, 8.0) == 0.0
    assert _play(0.0, 10.0, 8.0) == pytest.approx(6.0)
    assert _play(6.0, 7.0, 8.0) == 6.0 and _play(6.0, -3.0, 8.0) == pytest.approx(1.0)

    def lift_load(play: dict) -> float:
        robot = _pressed_robot(0.006)
        robot.config = MockConfig(effort_noise_pct=0.0, effort_play=play)
        return effort_to_joint_force("lift", robot.get_status().efforts["lift_effort"])

    exact = lift_load({})
    # a fresh robot starts with its band centred on the load it first reads: press from free air
    robot = MockStretch(seed=0, sensor=NOISELESS, base_x=1.2, lift=0.9, arm=0.3, wrist_pitch=-1.57, gripper=0.0,
                        config=MockConfig(effort_noise_pct=0.0, effort_play={"lift": 8.0}))
    free = effort_to_joint_force("lift", robot.get_status().efforts["lift_effort"])
    z_touch = robot.scene.bed_height + FINGERTIP_RADIUS_M
    robot.move_to("lift", 0.9 - (_lowest_tip_z(robot, 0.9) - z_touch) - 0.006, speed=0.05)
    while robot.get_status().is_moving():  # read the efforts as the load builds, as a driver does
        robot.sleep(0.02)
    robot.sleep(0.2)
    pressed = effort_to_joint_force("lift", robot.get_status().efforts["lift_effort"])
    assert abs(exact - free) > 8.0  # the press is larger than the band
    assert pressed == pytest.approx(exact + math.copysign(4.0, free - exact), abs=0.3)  # trails by half the band
    assert set(REALISTIC_EFFORT_PLAY) <= {"lift", "arm", "wrist_roll", "wrist_pitch", "wrist_yaw"}


@pytest.mark.parametrize("play, match", [({"base_x": 1.0}, "unknown joint"), ({"lift": -1.0}, "band >= 0"),
                                         ({"lift": float("nan")}, r"effort_play\['lift'\]: expected a finite float"), ([1.0], "mapping")])
def test_bad_effort_play_raises(play: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        MockConfig(effort_play=play)  # type: ignore[arg-type]


def test_effort_drift_is_a_slow_seeded_offset_of_the_reported_load() -> None:
    from robot_io.specs import effort_to_joint_force

    def lift_trace(seed: int, drift: dict) -> np.ndarray:
        robot = MockStretch(seed=seed, sensor=NOISELESS, lift=1.0,
                            config=MockConfig(effort_noise_pct=0.0, effort_drift=drift))
        out = []
        for _ in range(60):
            out.append(effort_to_joint_force("lift", robot.get_status().efforts["lift_effort"]))
            robot.sleep(1.0)
        return np.array(out)

    still = lift_trace(0, {})
    drifting = lift_trace(0, {"lift": 4.0})
    assert np.ptp(still) < 1e-9  # no drift, no noise: a robot at rest reads a constant load
    offset = drifting - still
    assert 0.5 < np.std(offset) + abs(np.mean(offset)) < 20.0  # of the size asked for (sd 4 N)
    assert np.max(np.abs(np.diff(offset))) < 0.5 * np.ptp(offset)  # slow: no jumps from one second to the next
    np.testing.assert_array_equal(drifting, lift_trace(0, {"lift": 4.0}))  # the seed fixes it
    assert not np.allclose(drifting, lift_trace(1, {"lift": 4.0}))
    with pytest.raises(ValueError, match="effort_drift"):
        MockConfig(effort_drift={"gripper": 1.0})


def test_efforts_have_stretch_bodys_signs() -> None:
    """The simulated efforts read as stretch_body's would (docs/conventions.md), from the motor
    state alone: the lift's current drops below its gravity feed-forward (1.2 A of 4.4 A) while
    the gripper presses down on the bed; the arm's goes positive while the bed's friction pushes
    the gripper in (the arm extending) and negative while it pulls it out (retracting); the pitch
    servo reads negative while it holds the gripper's weight up straight out (the motor turns the
    joint toward positive pitch, the servo's direction is flipped, as stretch_body's
    ``current_float_A`` of -0.13 A for that pose says)."""
    quiet = MockConfig(effort_noise_pct=0.0)
    feed_forward = 100.0 * LIFT_I_FEEDFORWARD_A / STEPPER_I_MAX_A  # 27.3 %
    free = MockStretch(seed=0, sensor=NOISELESS, base_x=1.2, lift=0.9, arm=0.3, wrist_pitch=-1.57, gripper=0.0,
                       config=quiet)
    assert free.get_status().efforts["lift_effort"] == pytest.approx(feed_forward, abs=1e-6)
    robot = _pressed_robot(0.005)
    robot.config = quiet
    up = robot.kinematics.sensor_to_base(robot.get_status()) @ robot.true_contact_wrench()[:3]
    assert up[2] > 2.0  # the bed pushes the gripper up
    lift = robot.get_status().efforts["lift_effort"]
    assert lift < feed_forward - 0.5  # the motor pushes down: less current than the feed-forward
    assert (lift - feed_forward) / 100.0 * STEPPER_I_MAX_A * 75.0 == pytest.approx(-up[2], rel=0.02)
    arm0 = robot.get_status().position("arm")
    robot.move_to("arm", arm0 + 0.05, speed=0.02)
    robot.sleep(0.5)
    assert robot.get_status().efforts["arm_effort"] > 0.5  # pushed in while extending: the motor pushes out
    robot.sleep(3.0)
    robot.move_to("arm", arm0 - 0.05, speed=0.02)
    robot.sleep(1.0)
    assert robot.get_status().efforts["arm_effort"] < -0.5  # pulled out while retracting
    level = MockStretch(seed=0, sensor=NOISELESS, lift=0.9, wrist_pitch=0.0, config=quiet)
    assert level.get_status().efforts["pitch_effort"] < -1.0
    assert robot.effort_constants == level.effort_constants == EFFORT_CONSTANTS["SE3"]
    assert MockStretch(seed=0, config=MockConfig(model="RE1")).effort_constants == EFFORT_CONSTANTS["RE1"]
