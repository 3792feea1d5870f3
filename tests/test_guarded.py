"""Force-guarded moves on the simulated Stretch: contact, stopping distance, noise, bounds, safety."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from controllers.frames import GravityCompensation
from dataclasses import fields

from controllers.guarded import (
    DEFAULT_DEBOUNCE,
    GuardedMoveConfig,
    GuardedMoveResult,
    SlowDown,
    StopCondition,
    braking_distance,
    guarded_move,
)
from controllers.safety import SafetyConfig, SafetyMonitor
from robot_io import WrenchEstimate
from robot_io.sim import MockStretch, SimSensorConfig

NOISELESS = SimSensorConfig.noiseless()
VERTICAL_3N = StopCondition(force_axis="z", force_threshold=3.0)
SPEED = 0.03
#: lift at which the fingertips first touch the blanket at the default start (wrist pitch -45°,
#: arm 0.3 m, base over the blanket's edge): the default start (lift 0.80) touches after 11.9 cm
CLOSE_LIFT = 0.715  # about 3.4 cm above the first touch


# ------------------------------------------------------------------------------- helpers
def contact_force_base(robot: MockStretch) -> np.ndarray:
    """True contact force (no weight change) in the base frame (N)."""
    r = robot.kinematics.sensor_to_base(robot.get_status())
    return r @ robot.contact_wrench()[:3]


class Recorder:
    """Passes a source through and logs, at each read, the time, lift and true contact force."""

    def __init__(self, inner, robot: MockStretch) -> None:
        self.inner, self.robot, self.log = inner, robot, []

    def read(self):
        self.log.append((self.robot.now(), self.robot.get_status().position("lift"), contact_force_base(self.robot)))
        return self.inner.read()

    def at(self, t: float) -> tuple[float, float, np.ndarray]:
        """The last log entry at or before ``t``."""
        return [e for e in self.log if e[0] <= t + 1e-9][-1]


class Scripted:
    """A base-frame source: a new estimate every ``every`` reads, Fz = ``fz(seq)``; exact values
    (it reports no noise, so the frozen-output check leaves it alone)."""

    def __init__(self, robot: MockStretch, fz, every: int = 1) -> None:
        self.robot, self.fz, self.every, self.reads = robot, fz, every, 0
        self.seq, self.t = 0, 0.0

    def read(self) -> WrenchEstimate:
        if self.reads % self.every == 0:
            self.seq += 1
            self.t = self.robot.now()
        self.reads += 1
        now = self.robot.now()
        return WrenchEstimate(t=self.t, wrench=[0, 0, self.fz(self.seq), 0, 0, 0], covariance=np.eye(6) * 1e-9,
                              frame="base", seq=self.seq, age=now - self.t)


def assert_at_rest(robot: MockStretch) -> None:
    status = robot.get_status()
    assert not status.is_moving(), {j: s for j, s in status.joints.items() if s.moving}
    before = status.positions()
    robot.sleep(0.2)
    after = robot.get_status().positions()
    for j in before:
        assert after[j] == pytest.approx(before[j], abs=1e-9), j


def world_crossing_travel(lift0: float, threshold: float = 3.0, **start: float) -> float:
    """Lift travel at which the TRUE vertical contact force first exceeds ``threshold`` at 3 cm/s.

    Found with a plain velocity command stepped every physics step (0.3 mm resolution).
    """
    robot = MockStretch(seed=0, sensor=NOISELESS, lift=lift0, **start)
    robot.set_velocity("lift", -SPEED)
    while contact_force_base(robot)[2] <= threshold:
        robot.sleep(0.01)
        assert robot.now() < 20
    return lift0 - robot.get_status().position("lift")


CONFIG_FIELDS = {f.name for f in fields(GuardedMoveConfig)}


def move(robot: MockStretch, source, **kw):  # type: ignore[no-untyped-def]
    """:func:`guarded_move` with ``kw`` split into the config's fields and the call's arguments."""
    config = GuardedMoveConfig(**{k: v for k, v in kw.items() if k in CONFIG_FIELDS})
    return guarded_move(robot, source, config, **{k: v for k, v in kw.items() if k not in CONFIG_FIELDS})


def descend(seed: int = 0, sensor: SimSensorConfig | None = NOISELESS, stop: StopCondition = VERTICAL_3N,
            lift: float | None = None, record: bool = False, **kw):
    start = {} if lift is None else {"lift": lift}
    robot = MockStretch(seed=seed, sensor=sensor, **start)
    src = Recorder(robot.wrench_sensor, robot) if record else robot.wrench_sensor
    args = dict(joint="lift", speed=-SPEED, stop=stop, max_travel=0.2, timeout=20.0, tare=True)
    args.update(kw)
    res = move(robot, src, **args)
    return robot, res, src


# ------------------------------------------------------------------------------- 1. contact
def test_lift_descent_stops_on_contact_within_the_stated_distance() -> None:
    robot, res, rec = descend(record=True, sensor_latency=0.0)  # the noiseless sensor has no latency
    assert res.contact and res.stop_reason == "contact" and res.condition == "force_z"
    assert res.error is None
    assert_at_rest(robot)
    # the estimate that tripped was above the threshold, and so was the true contact force then
    assert res.trip_wrench[2] > 3.0
    assert rec.at(res.trip_time)[2][2] > 3.0
    # the robot stopped after the trip, within the stated distance
    assert 0.0 < res.overshoot <= res.expected_stopping_distance * 1.1 + 1e-3
    assert res.travel == pytest.approx(res.travel_at_trip + res.overshoot)
    # measured from the moment the condition became true in the world (not the trip): the
    # distance to rest is within expected_stopping_distance (0.3 mm: the crossing's resolution)
    after_world = res.travel - world_crossing_travel(0.80)
    assert 0.0 < after_world <= res.expected_stopping_distance + 3e-4
    # it pressed the bed: true vertical contact force at rest is up, above the threshold
    f = contact_force_base(robot)
    assert f[2] > 3.0 and abs(f[0]) < 0.1 and abs(f[1]) < 0.1
    # the trace covers the approach and the braking, one point per cycle
    assert len(res.trace) > 100
    assert res.trace[0].velocity_command > 0 and res.trace[-1].velocity_command == 0.0
    assert max(p.velocity_command for p in res.trace) == pytest.approx(SPEED)
    ts = [p.t for p in res.trace]
    assert all(b > a for a, b in zip(ts, ts[1:]))
    assert np.mean(np.diff(ts)) == pytest.approx(1 / 30, rel=0.02)
    assert not any(p.condition_met for p in res.trace[:50])
    json.dumps(res.to_dict())


def test_expected_stopping_distance_formula() -> None:
    _, res, _ = descend(stop=StopCondition(force_axis="z", force_threshold=3.0, debounce=3), sensor_latency=0.05)
    brake = braking_distance(SPEED, 0.3, 3.0)  # lift max_accel 0.3 m/s², jerk 0.3 / 0.1 s
    assert brake == pytest.approx(SPEED**2 / 0.3, rel=1e-6)  # triangular accel profile: v²/a_peak
    assert res.expected_stopping_distance == pytest.approx(SPEED * (0.05 + 3 / 30 + 1 / 30) + brake)


def test_cartesian_down_matches_the_lift_descent() -> None:
    _, joint_res, _ = descend()
    robot, res, _ = descend(joint=None, direction=(0, 0, -2.0), speed=SPEED)
    assert res.contact and res.condition == "force_z" and res.direction == [0.0, 0.0, -1.0]
    assert res.travel == pytest.approx(joint_res.travel, abs=1e-3)
    assert 0.0 < res.overshoot <= res.expected_stopping_distance * 1.1 + 1e-3
    start = MockStretch(seed=0).get_status().positions()
    end = res.rest_positions
    assert end["lift"] == pytest.approx(start["lift"] - res.travel, abs=1e-4)
    for j in ("base_x", "arm", "wrist_pitch"):
        assert end[j] == pytest.approx(start[j], abs=1e-4), j
    assert_at_rest(robot)


@pytest.mark.parametrize("direction, joint", [((0, -1, 0), "arm"), ((1, 0, 0), "base_x"), ((1, -1, 0), None)])
def test_horizontal_cartesian_moves_run_to_max_travel_in_free_air(direction, joint) -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS, lift=0.95)
    kin = robot.kinematics
    p0 = kin.fk(robot.get_status(), "grasp_center", "odom").translation
    q0 = robot.get_status().positions()
    res = guarded_move(robot, robot.wrench_sensor, GuardedMoveConfig(speed=0.03, stop=VERTICAL_3N, tare=True),
                       direction=direction, max_travel=0.04, timeout=10.0)
    assert not res.contact and res.stop_reason == "max_travel" and res.condition is None
    assert 0.035 < res.travel <= 0.04 + 1e-4
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    moved = kin.fk(robot.get_status(), "grasp_center", "odom").translation - p0  # base_theta = 0: odom = base axes
    np.testing.assert_allclose(moved, res.travel * d, atol=2e-4)
    if joint is not None:  # the one joint that maps onto this direction moved, the others held
        for j in ("base_x", "lift", "arm"):
            assert res.final_positions[j] - q0[j] == pytest.approx(res.travel if j == joint else 0.0, abs=1e-4), j
    assert_at_rest(robot)


def test_without_tare_the_weight_change_reads_as_force() -> None:
    # biased in the level pose, the -45° pitched gripper reads ≈ 3.7 N in free air
    stop = StopCondition(magnitude_threshold=3.0)
    _, untared, _ = descend(stop=stop, tare=False, max_travel=0.03)
    assert untared.contact and untared.condition == "magnitude" and untared.travel_at_trip < 0.005
    assert 3.0 < np.linalg.norm(untared.trip_wrench[:3]) < 4.5
    _, tared, _ = descend(stop=stop, tare=True, max_travel=0.03)
    assert not tared.contact and tared.stop_reason == "max_travel"
    # gravity compensation from the level bias instead of a tare also removes it
    robot = MockStretch(seed=0, sensor=NOISELESS)
    res = guarded_move(robot, robot.wrench_sensor, GuardedMoveConfig(speed=-SPEED, stop=stop), joint="lift",
                       max_travel=0.03, timeout=5.0, gravity=GravityCompensation(robot.kinematics))
    assert res.stop_reason == "max_travel"
    assert max(np.linalg.norm(p.wrench[:3]) for p in res.trace) < 0.05


# ------------------------------------------------------------------------------- 2. noise
def test_no_false_trip_at_0_58_of_the_papers_error_over_50_seeds() -> None:
    """50 seeded descents (seeds 0..49) with the sensor at 0.58 (1/sqrt(3)) of the paper's error
    (the noise of the free-air study behind DEFAULT_DEBOUNCE; 2 frames of latency, 2 % dropped frames)
    and the default debounce, each from about 3.4 cm above the bed: none may trip while the
    true contact force is zero (bound: 0 false trips of 50). At the paper's full error a bare
    guarded move does stop on noise now and then; grasp_blanket confirms each stop at rest
    (tests/test_skills_blanket.py)."""
    false_trips, contacts = [], 0
    for seed in range(50):
        robot, res, rec = descend(seed=seed, sensor=SimSensorConfig().scaled(1 / math.sqrt(3)), lift=CLOSE_LIFT,
                                  record=True, max_travel=0.08)
        assert res.stop_reason == "contact", (seed, res.stop_reason)
        contacts += res.contact
        if np.linalg.norm(rec.at(res.trip_time)[2]) == 0.0:
            false_trips.append(seed)
    assert contacts == 50
    assert false_trips == []


# ------------------------------------------------------------------------------- 3. bounds
def test_max_travel_stops_in_free_air_at_rest() -> None:
    robot, res, _ = descend(max_travel=0.05)
    assert not res.contact and res.stop_reason == "max_travel" and res.condition is None
    assert 0.045 < res.travel <= 0.05 + 1e-4
    assert res.trip_time is not None and res.travel_at_trip < res.travel
    assert_at_rest(robot)


def test_timeout_stops_in_free_air_at_rest() -> None:
    robot, res, _ = descend(timeout=0.5)
    assert not res.contact and res.stop_reason == "timeout"
    assert res.trip_time - res.start_time == pytest.approx(0.5, abs=1 / 30 + 1e-9)
    assert 0.01 < res.travel < SPEED * (0.5 + 1 / 30) + braking_distance(SPEED, 0.2, 3.0)
    assert_at_rest(robot)


def test_a_joint_limit_ahead_stops_before_it() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS, lift=1.08)
    res = guarded_move(robot, robot.wrench_sensor, GuardedMoveConfig(speed=SPEED, stop=VERTICAL_3N), joint="lift",
                       max_travel=0.5, timeout=5.0)
    assert not res.contact and res.stop_reason == "travel_end"
    assert robot.get_status().position("lift") <= robot.spec("lift").upper
    assert_at_rest(robot)


# ------------------------------------------------------------------------------- 4. safety
def test_stale_sensor_mid_move_stops_the_robot() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS)

    class FailsMidMove:
        def read(self):
            if robot.now() > 1.0:
                robot.wrench_sensor.fail()
            return robot.wrench_sensor.read()

    res = guarded_move(robot, FailsMidMove(), GuardedMoveConfig(speed=-SPEED, stop=VERTICAL_3N, tare=True),
                       joint="lift", max_travel=0.1, timeout=10.0)
    assert res.stop_reason == "stale_estimate" and not res.contact
    assert 1.2 < res.trip_time < 1.35  # 0.2 s after the last capture
    assert 0 < res.travel < 0.03
    assert_at_rest(robot)


def test_force_above_the_monitor_limit_stops_the_robot_and_backs_off() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS, lift=CLOSE_LIFT)
    monitor = SafetyMonitor(robot, SafetyConfig(force_limit=5.0))
    # the condition watches base x; pressing down on the bed exceeds the 5 N limit first
    res = guarded_move(robot, robot.wrench_sensor,
                       GuardedMoveConfig(speed=-SPEED, stop=StopCondition(force_axis="x", force_threshold=4.0),
                                         tare=True), joint="lift", max_travel=0.1, timeout=10.0, monitor=monitor)
    assert res.stop_reason == "force_limit" and not res.contact
    assert monitor.trip is not None and monitor.trip.reason == "force_limit"
    assert np.linalg.norm(res.trip_wrench[:3]) > 5.0
    # it may be pressing: it backed off 3 cm up, and the bed no longer pushes on the gripper
    assert res.backed_off == pytest.approx(0.03, abs=1e-3) and res.backoff_detail == ""
    assert res.final_positions["lift"] == pytest.approx(res.rest_positions["lift"] + 0.03, abs=1e-3)
    assert np.linalg.norm(robot.contact_wrench()[:3]) < 0.5
    assert_at_rest(robot)


def test_a_threshold_at_or_above_the_force_limit_is_refused_before_moving() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS, lift=CLOSE_LIFT)
    monitor = SafetyMonitor(robot, SafetyConfig(force_limit=5.0))
    for stop in (StopCondition(force_axis="z", force_threshold=5.0), StopCondition(magnitude_threshold=10.0)):
        with pytest.raises(ValueError, match="force limit"):
            guarded_move(robot, robot.wrench_sensor, GuardedMoveConfig(speed=-SPEED, stop=stop), joint="lift",
                         max_travel=0.1, timeout=10.0, monitor=monitor)
    assert robot.get_status().position("lift") == CLOSE_LIFT and not robot.get_status().is_moving()


def test_exception_in_read_stops_the_robot() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS)
    inner = Scripted(robot, lambda seq: 0.0)

    class Breaks:
        def read(self):
            if robot.now() > 0.5:
                raise RuntimeError("camera unplugged")
            return inner.read()

    res = guarded_move(robot, Breaks(), GuardedMoveConfig(speed=-SPEED, stop=VERTICAL_3N), joint="lift",
                       max_travel=0.1, timeout=10.0)
    assert res.stop_reason == "exception" and not res.contact
    assert res.error == "RuntimeError: camera unplugged"
    assert res.travel > 0.005  # it was moving when it broke
    assert_at_rest(robot)
    json.dumps(res.to_dict())


def test_keyboard_interrupt_stops_the_robot_and_propagates() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS)
    inner = Scripted(robot, lambda seq: 0.0)

    class Interrupted:
        def read(self):
            if robot.now() > 0.5:
                raise KeyboardInterrupt
            return inner.read()

    with pytest.raises(KeyboardInterrupt):
        guarded_move(robot, Interrupted(), GuardedMoveConfig(speed=-SPEED, stop=VERTICAL_3N), joint="lift",
                     max_travel=0.1, timeout=10.0)
    robot.wait_until_stopped()
    assert_at_rest(robot)


def test_a_tripped_monitor_is_not_reset() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS)
    monitor = SafetyMonitor(robot)
    monitor.fail("force_limit", "from an earlier move")
    lift0 = robot.get_status().position("lift")
    res = guarded_move(robot, robot.wrench_sensor, GuardedMoveConfig(speed=-SPEED, stop=VERTICAL_3N), joint="lift",
                       max_travel=0.1, timeout=10.0, monitor=monitor)
    assert res.stop_reason == "force_limit" and res.start_time is None and res.trace == []
    assert robot.get_status().position("lift") == lift0


# ------------------------------------------------------------------------------- 5. effort
def test_effort_condition_trips_on_contact() -> None:
    stop = StopCondition(effort=("lift_effort", 2.0))
    robot, res, rec = descend(sensor=None, stop=stop, lift=CLOSE_LIFT, record=True)
    assert res.contact and res.condition == "effort"
    # the bed pushing up unloads the lift motor: its effort falls below the ~27 % hold level
    assert robot.get_status().efforts["lift_effort"] < 27.3 - 2.0
    assert rec.at(res.trip_time)[2][2] > 2.0  # about 0.3 % per N: 2 % is ~6.6 N
    assert_at_rest(robot)


# ------------------------------------------------------------------------------- 6. determinism, retract, debounce
def test_same_seed_gives_identical_results() -> None:
    a = descend(seed=3, sensor=None, lift=CLOSE_LIFT)[1].to_dict()
    b = descend(seed=3, sensor=None, lift=CLOSE_LIFT)[1].to_dict()
    c = descend(seed=4, sensor=None, lift=CLOSE_LIFT)[1].to_dict()
    assert a == b
    assert a != c
    assert json.loads(json.dumps(a)) == a


def test_retract_moves_back_by_the_distance() -> None:
    robot, res, _ = descend(retract=0.02)
    assert res.contact and res.stop_reason == "contact"
    assert res.retracted == pytest.approx(0.02, abs=2e-4)
    assert res.final_positions["lift"] == pytest.approx(res.rest_positions["lift"] + 0.02, abs=2e-4)
    assert res.final_positions == robot.get_status().positions()
    # the rest pose is the one before the retract
    assert res.rest_positions["lift"] == pytest.approx(0.80 - res.travel, abs=1e-9)
    assert np.all(contact_force_base(robot) == 0.0)  # lifted off the bed
    assert_at_rest(robot)


def test_cartesian_retract_moves_back_along_the_direction() -> None:
    robot, res, _ = descend(joint=None, direction=(0, 0, -1), speed=SPEED, retract=0.01)
    assert res.contact and res.retracted == pytest.approx(0.01, abs=2e-4)
    assert res.final_positions["lift"] == pytest.approx(res.rest_positions["lift"] + 0.01, abs=2e-4)
    assert_at_rest(robot)


def test_a_single_spike_does_not_trip_with_debounce_3() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS)
    stop = StopCondition(force_axis="z", force_threshold=3.0, debounce=3)
    spike = Scripted(robot, lambda seq: 10.0 if seq == 10 else 0.0)
    res = guarded_move(robot, spike, GuardedMoveConfig(speed=-SPEED, stop=stop), joint="lift", max_travel=0.03,
                       timeout=10.0)
    assert not res.contact and res.stop_reason == "max_travel"
    assert sum(p.condition_met for p in res.trace) == 1  # it was seen, once
    # two new estimates in a row are not enough either; three are
    two = Scripted(robot, lambda seq: 10.0 if seq in (10, 11) else 0.0)
    assert guarded_move(robot, two, GuardedMoveConfig(speed=SPEED, stop=stop), joint="lift", max_travel=0.03,
                        timeout=10.0).stop_reason == "max_travel"
    three = Scripted(robot, lambda seq: 10.0 if 10 <= seq <= 12 else 0.0)
    res3 = guarded_move(robot, three, GuardedMoveConfig(speed=-SPEED, stop=stop), joint="lift", max_travel=0.03,
                        timeout=10.0)
    assert res3.contact and res3.condition == "force_z" and res3.trip_wrench[2] == 10.0
    # with debounce 1 the single spike trips
    spike1 = Scripted(robot, lambda seq: 10.0 if seq == 10 else 0.0)
    one = StopCondition(force_axis="z", force_threshold=3.0, debounce=1)
    assert guarded_move(robot, spike1, GuardedMoveConfig(speed=SPEED, stop=one), joint="lift", max_travel=0.03,
                        timeout=10.0).contact


def test_debounce_counts_new_estimates_not_reads() -> None:
    # each estimate is read on 3 cycles: two high estimates give 6 high reads but only 2 new ones
    robot = MockStretch(seed=0, sensor=NOISELESS)
    stop = StopCondition(force_axis="z", force_threshold=3.0, debounce=3)
    slow = Scripted(robot, lambda seq: 10.0 if seq in (5, 6) else 0.0, every=3)
    res = guarded_move(robot, slow, GuardedMoveConfig(speed=-SPEED, stop=stop), joint="lift", max_travel=0.03,
                       timeout=10.0)
    assert not res.contact and res.stop_reason == "max_travel"
    assert sum(p.condition_met for p in res.trace) == 6


def test_force_sign_and_axis() -> None:
    # a downward force (the world pulling the gripper down) trips force_sign=-1, not +1
    robot = MockStretch(seed=0, sensor=NOISELESS)
    down = lambda seq: -5.0 if seq >= 10 else 0.0  # noqa: E731
    up_only = StopCondition(force_axis="z", force_threshold=3.0, force_sign=1)
    assert not guarded_move(robot, Scripted(robot, down), GuardedMoveConfig(speed=-SPEED, stop=up_only), joint="lift",
                            max_travel=0.02, timeout=10.0).contact
    down_only = StopCondition(force_axis="z", force_threshold=3.0, force_sign=-1)
    res = guarded_move(robot, Scripted(robot, down), GuardedMoveConfig(speed=SPEED, stop=down_only), joint="lift",
                       max_travel=0.02, timeout=10.0)
    assert res.contact and res.condition == "force_z"
    assert StopCondition(force_axis="x", force_threshold=1.0).force_condition(np.array([2.0, 0, 0, 0, 0, 0])) == "force_x"
    assert StopCondition(magnitude_threshold=2.0).force_condition(np.array([1.5, 1.5, 0, 0, 0, 0])) == "magnitude"


# ------------------------------------------------------------------------------- 7. validation
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({}, "at least one condition"),
        ({"force_axis": "z"}, "together"),
        ({"force_threshold": 3.0}, "together"),
        ({"force_axis": "up", "force_threshold": 3.0}, "force_axis"),
        ({"force_axis": "z", "force_threshold": -1.0}, "force_threshold"),
        ({"force_axis": "z", "force_threshold": float("nan")}, "force_threshold"),
        ({"force_axis": "z", "force_threshold": 3.0, "force_sign": 0}, "force_sign"),
        ({"magnitude_threshold": 0.0}, "magnitude_threshold"),
        ({"effort": ("elbow_effort", 5.0)}, "unknown effort"),
        ({"effort": ("lift_effort", -5.0)}, "effort threshold"),
        ({"effort": "lift_effort"}, "effort"),
        ({"magnitude_threshold": 5.0, "debounce": 0}, "debounce"),
        ({"magnitude_threshold": 5.0, "debounce": 2.5}, "debounce"),
    ],
)
def test_stop_condition_validation(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        StopCondition(**kwargs)


def test_stop_condition_defaults_and_immutability() -> None:
    s = StopCondition(force_axis="z", force_threshold=3)
    assert s.debounce == DEFAULT_DEBOUNCE and s.force_sign == 1 and isinstance(s.force_threshold, float)
    with pytest.raises(AttributeError):
        s.debounce = 1  # type: ignore[misc]
    assert json.dumps(s.to_dict())


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"joint": "lift", "direction": (0, 0, -1)}, "exactly one"),
        ({"joint": None}, "exactly one"),
        ({"joint": "gripper"}, "joint must be"),
        ({"speed": 0.0}, "speed"),
        ({"speed": 0.5}, "exceeds"),
        ({"joint": None, "direction": (0, 0, 0)}, "direction"),
        ({"joint": None, "direction": (0, 0, -1), "speed": -0.03}, "speed must be > 0"),
        ({"max_travel": 0.0}, "max_travel"),
        ({"timeout": -1.0}, "timeout"),
        ({"period": 0.0}, "period"),
        ({"retract": -0.01}, "retract"),
    ],
)
def test_guarded_move_argument_errors_before_moving(kwargs, match) -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS)
    args = dict(joint="lift", speed=-SPEED, stop=VERTICAL_3N, max_travel=0.1, timeout=5.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        move(robot, robot.wrench_sensor, **args)
    assert robot.now() == 0.0  # nothing ran
    assert not robot.get_status().is_moving()


def test_result_is_a_frozen_record() -> None:
    _, res, _ = descend(max_travel=0.01)
    assert isinstance(res, GuardedMoveResult)
    d = res.to_dict()
    assert set(d) >= {"contact", "stop_reason", "condition", "start_time", "trip_time", "end_time", "duration",
                      "travel_at_trip", "travel", "overshoot", "expected_stopping_distance", "trip_wrench",
                      "final_positions", "error", "trace"}
    assert d["duration"] == pytest.approx(d["end_time"] - d["start_time"])
    assert set(d["trace"][0]) == {"t", "travel", "velocity_command", "wrench", "condition_met"}


# ------------------------------------------------------------------------------ slow-down
def _peak_descent(stiffness: float, slow_down=None, seed: int = 0):
    from robot_io.sim import SceneConfig

    robot = MockStretch(seed=seed, sensor=SimSensorConfig.noiseless(), lift=CLOSE_LIFT,
                        scene=SceneConfig(mattress_stiffness=stiffness))
    peak = [0.0]
    robot.add_observer(lambda r: peak.__setitem__(0, max(peak[0], float(np.linalg.norm(r.contact_wrench()[:3])))))
    res = guarded_move(robot, robot.wrench_sensor,
                       GuardedMoveConfig(speed=-SPEED, stop=VERTICAL_3N, slow_down=slow_down, tare=True),
                       joint="lift", max_travel=0.08, timeout=20.0)
    return res, peak[0]


def test_a_slow_down_bounds_the_force_on_a_stiff_surface() -> None:
    """At 3 cm/s onto a firm surface (4000 N/m) the force built between the touch and rest grows
    with the stiffness (37 N measured); slowing to 0.5 cm/s once the force passes 1 N halves it
    (17 N), and the soft mattress is met with under 6 N (3.8 measured, 12.5 without)."""
    from controllers import SlowDown

    fast, fast_peak = _peak_descent(4000.0)
    slow, slow_peak = _peak_descent(4000.0, SlowDown(threshold=1.0, speed=0.005))
    assert fast.contact and slow.contact and fast.slowed_at is None
    assert slow.slowed_at is not None and 0.0 < slow.slowed_at < slow.travel_at_trip
    assert fast_peak > 20.0 and slow_peak < 0.5 * fast_peak
    assert slow.expected_stopping_distance == fast.expected_stopping_distance  # the touch may come first
    # the soft mattress is met well under the limit either way
    _, soft_peak = _peak_descent(800.0, SlowDown(threshold=1.0, speed=0.005))
    assert soft_peak < 6.0


def test_a_slow_down_is_checked_against_the_move() -> None:
    from controllers import SlowDown

    robot = MockStretch(seed=0, sensor=NOISELESS)
    args = dict(joint="lift", speed=-SPEED, stop=VERTICAL_3N, max_travel=0.05, timeout=5.0)
    with pytest.raises(ValueError, match=r"SlowDown.threshold \(3 N\) must be below the stop's \(3 N\)"):
        move(robot, robot.wrench_sensor, slow_down=SlowDown(threshold=3.0, speed=0.01), **args)
    with pytest.raises(ValueError, match="must be below the move's speed"):
        move(robot, robot.wrench_sensor, slow_down=SlowDown(threshold=1.0, speed=0.05), **args)
    with pytest.raises(ValueError, match="force condition"):
        move(robot, robot.wrench_sensor, slow_down=SlowDown(threshold=1.0, speed=0.01),
             **{**args, "stop": StopCondition(effort=("lift_effort", 5.0))})
    with pytest.raises(TypeError, match="GuardedMoveConfig.slow_down: expected a SlowDown"):
        move(robot, robot.wrench_sensor, slow_down=(1.0, 0.01), **args)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="SlowDown.speed"):
        SlowDown(threshold=1.0, speed=0.0)
    with pytest.raises(ValueError, match="SlowDown.debounce"):
        SlowDown(threshold=1.0, speed=0.01, debounce=0)
    assert not robot.get_status().is_moving()  # nothing moved


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"force_direction": (0.0, 0.0, 1.0)}, "together"),
        ({"force_axis": "z", "force_direction": (0.0, 0.0, 1.0), "force_threshold": 3.0}, "not both"),
        ({"force_direction": (0.0, 0.0, 0.0), "force_threshold": 3.0}, "non-zero"),
        ({"force_direction": (0.0, float("nan"), 1.0), "force_threshold": 3.0}, "finite"),
        ({"force_direction": (0.0, 1.0), "force_threshold": 3.0}, "tuple of 3"),
    ],
)
def test_a_force_direction_is_checked(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        StopCondition(**kwargs)


def test_a_force_direction_trips_on_the_force_along_it() -> None:
    """The direction is normalized; only the force along it counts, with the sign."""
    s = StopCondition(force_direction=(0.0, 3.0, 4.0), force_threshold=2.0)
    assert s.force_direction == pytest.approx((0.0, 0.6, 0.8))
    assert s.force_measure(np.array([0.0, 3.0, 4.0])) == pytest.approx(5.0)
    assert s.force_condition(np.array([0.0, 3.0, 4.0, 0.0, 0.0, 0.0])) == "force_along"
    assert s.force_condition(np.array([10.0, 0.0, 0.0])) is None  # across the direction: not a push
    assert s.force_condition(np.array([0.0, -3.0, -4.0])) is None
    pull = StopCondition(force_direction=(0.0, 0.0, 1.0), force_threshold=2.0, force_sign=-1)
    assert pull.force_condition(np.array([0.0, 0.0, -2.5])) == "force_along"
    assert SlowDown(threshold=1.0, speed=0.01).condition_for(s).force_direction == s.force_direction
    with pytest.raises(ValueError, match="no force condition"):
        StopCondition(effort=("lift_effort", 5.0)).force_measure(np.zeros(3))


def test_the_force_filter_stage_is_what_the_stop_judges() -> None:
    """A move lowered onto the bed with a slow low-pass trips later than on raw estimates, and
    reports the filtered force it tripped on; the filter keeps its state after the move."""
    from controllers.low_pass import LowPass

    def lower(force_filter):
        robot = MockStretch(seed=4, sensor=NOISELESS)
        seen: list[float] = []
        res = guarded_move(robot, robot.wrench_sensor,
                           GuardedMoveConfig(speed=-0.03, stop=StopCondition(force_axis="z", force_threshold=3.0),
                                             tare=True), joint="lift", max_travel=0.4, timeout=30.0,
                           force_filter=force_filter, on_cycle=lambda status, est: seen.append(status.time))
        return res, seen

    raw, seen = lower(None)
    lp = LowPass(0.3)
    slow, _ = lower(lp)
    assert raw.contact and slow.contact
    assert len(seen) == len(raw.trace)  # one on_cycle call per control cycle of the motion
    assert slow.travel_at_trip > raw.travel_at_trip + 0.003  # the lag: 0.3 s at 3 cm/s is 9 mm
    assert slow.trip_force[2] > 3.0 and raw.trip_force[2] > 3.0
    assert raw.trip_force == pytest.approx(raw.trip_wrench[:3])  # no filter: the estimate's force
    assert lp.state is not None and lp.state[2] >= slow.trip_force[2] - 1e-9  # braking stepped it on
    with pytest.raises(ValueError, match="force condition"):
        robot = MockStretch(seed=4)
        guarded_move(robot, robot.wrench_sensor,
                     GuardedMoveConfig(speed=-0.03, stop=StopCondition(effort=("lift_effort", 5.0))), joint="lift",
                     max_travel=0.1, timeout=5.0, force_filter=LowPass(0.1))
