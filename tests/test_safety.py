"""The safety monitor stops the robot on every trigger and says why."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import SafetyConfig, SafetyMonitor
from controllers.safety import StopReason
from robot_io import WrenchEstimate
from robot_io.sim import MockStretch


def _moving_robot() -> MockStretch:
    robot = MockStretch(seed=0, lift=0.95)
    robot.set_velocity("arm", 0.05)
    robot.sleep(0.3)
    assert robot.get_status().is_moving()
    return robot


def _est(robot: MockStretch, force=(0.0, 0.0, 0.0), age=0.0) -> WrenchEstimate:
    return WrenchEstimate(t=robot.now() - age, wrench=np.r_[force, 0, 0, 0], covariance=np.eye(6), frame="base")


def _assert_stopped(robot: MockStretch) -> None:
    robot.sleep(0.5)
    assert not robot.get_status().is_moving()


def test_fresh_small_estimate_passes() -> None:
    robot = _moving_robot()
    monitor = SafetyMonitor(robot)
    assert monitor.check(_est(robot, (3.0, 0.0, 4.0))) is None
    assert robot.get_status().is_moving()


@pytest.mark.parametrize(
    "make, reason",
    [
        (lambda r: _est(r, (20.0, 0.0, 20.0)), StopReason.FORCE_LIMIT),  # |F| = 28 N > 25 N
        (lambda r: _est(r, age=0.3), StopReason.STALE_ESTIMATE),
        (lambda r: None, StopReason.NO_ESTIMATE),  # nothing ever arrived (checked after the timeout)
    ],
)
def test_each_trigger_stops_the_robot(make, reason) -> None:
    robot = _moving_robot()
    monitor = SafetyMonitor(robot)
    robot.sleep(0.25)
    trip = monitor.check(make(robot))
    assert trip is not None and trip.reason == reason and trip.detail
    _assert_stopped(robot)
    assert monitor.check(_est(robot)) is trip  # the first trip sticks


def test_non_finite_estimate_trips() -> None:
    robot = _moving_robot()
    est = _est(robot)
    object.__setattr__(est, "wrench", np.array([np.nan, 0, 0, 0, 0, 0]))  # a source that bypassed validation
    trip = SafetyMonitor(robot).check(est)
    assert trip.reason == StopReason.INVALID_ESTIMATE
    _assert_stopped(robot)


def test_task_joint_limits_and_runstop() -> None:
    robot = _moving_robot()
    lift = robot.get_status().position("lift")
    monitor = SafetyMonitor(robot, SafetyConfig(joint_limits={"lift": (lift + 0.05, 1.1)}))
    trip = monitor.check(_est(robot))
    assert trip.reason == StopReason.JOINT_LIMIT and "lift" in trip.detail
    _assert_stopped(robot)
    robot2 = _moving_robot()
    robot2.runstop()
    assert SafetyMonitor(robot2).check(_est(robot2)).reason == StopReason.RUNSTOP


def test_exception_in_a_guarded_block_stops_and_is_recorded() -> None:
    robot = _moving_robot()
    monitor = SafetyMonitor(robot)
    with pytest.raises(ZeroDivisionError):
        with monitor.guard():
            1 / 0
    assert monitor.trip.reason == StopReason.EXCEPTION and "ZeroDivisionError" in monitor.trip.detail
    _assert_stopped(robot)


def test_config_validation() -> None:
    with pytest.raises(ValueError, match="force_limit"):
        SafetyConfig(force_limit=-1)
    with pytest.raises(ValueError, match="unknown joint 'elbow'"):
        SafetyConfig(joint_limits={"elbow": (0, 1)})
    with pytest.raises(ValueError, match="lower < upper"):
        SafetyConfig(joint_limits={"lift": (1.0, 0.5)})


def _at(robot: MockStretch, t: float, force) -> WrenchEstimate:
    """An estimate captured at driver time ``t`` (read now)."""
    return WrenchEstimate(t=t, wrench=np.r_[force, 0, 0, 0], covariance=np.eye(6), frame="base")


def test_the_force_limit_judges_the_mean_of_the_newest_three_estimates() -> None:
    """One estimate of 30 N among 5 N ones (noise: the mean of three is 13.3 N) does not stop the
    robot; a force that stays over the limit does, on the estimate that lifts the mean of three
    over it; one estimate over 1.5 times the limit (37.5 N) stops at once."""
    robot = _moving_robot()
    monitor = SafetyMonitor(robot)
    t = robot.now()
    for k, fz in enumerate([5.0, 5.0, 30.0, 5.0]):
        assert monitor.check(_at(robot, t - 0.1 + 0.02 * k, (0.0, 0.0, fz))) is None
    # reading the same 30 N estimate again and again is one estimate, not three
    monitor = SafetyMonitor(robot)
    for _ in range(5):
        assert monitor.check(_at(robot, t, (0.0, 0.0, 5.0))) is None
    spike = _at(robot, t + 1e-3, (0.0, 0.0, 30.0))
    for _ in range(3):
        assert monitor.check(spike) is None
    # a sustained 28 N: the mean of three passes 25 N on its third estimate (5, 28, 28 average
    # 20.3 N; 28, 28, 28 is 28 N)
    monitor = SafetyMonitor(robot)
    trips = [monitor.check(_at(robot, t + 0.01 * k, (0.0, 0.0, f))) for k, f in enumerate([5.0, 28.0, 28.0, 28.0])]
    assert trips[:3] == [None, None, None] and trips[3] is not None and trips[3].reason == StopReason.FORCE_LIMIT
    assert "mean of the newest 3" in trips[3].detail
    _assert_stopped(robot)
    robot = _moving_robot()
    monitor = SafetyMonitor(robot)
    assert monitor.check(_at(robot, robot.now(), (0.0, 0.0, 5.0))) is None
    trip = monitor.check(_at(robot, robot.now() + 1e-3, (0.0, 0.0, 38.0)))
    assert trip is not None and trip.reason == StopReason.FORCE_LIMIT and "one estimate" in trip.detail
    _assert_stopped(robot)
    # force_window 1 judges each estimate alone, as before
    robot = _moving_robot()
    monitor = SafetyMonitor(robot, SafetyConfig(force_window=1))
    assert monitor.check(_at(robot, robot.now(), (0.0, 0.0, 26.0))).reason == StopReason.FORCE_LIMIT


@pytest.mark.parametrize("kwargs", [{"force_window": 0}, {"force_window": 2.5}, {"spike_factor": 0.5},
                                    {"spike_factor": float("nan")}])
def test_bad_force_window_settings_raise(kwargs) -> None:
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        SafetyConfig(**kwargs)
