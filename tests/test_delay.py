"""A steady delay is not staleness: the monitor judges the gap between arrivals and the delay
against the one measured at the tare; guarded moves bound their speed by the delay; a skill
measures the delay at its tare, logs it and refuses one it cannot control."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from controllers import SafetyConfig, SafetyMonitor, StopCondition
from controllers.delay import delay_limited_speed, stopping_travel
from controllers.guarded import DEFAULT_SENSOR_LATENCY, bounded_speed
from controllers.safety import StopReason
from controllers.status_history import StatusHistory
from robot_io import DelayStats, WrenchEstimate
from robot_io.sim import MockStretch, SimSensorConfig
from robot_io.sim.scene import STIFFNESS_MAX
from skills import grasp_blanket

RATE = 30.0


def _sensor(latency_frames: int, **changes: object) -> SimSensorConfig:
    """The paper-level simulated sensor at ``latency_frames``, without dropped frames (so the
    tests see the delay alone) unless asked."""
    return replace(SimSensorConfig(), latency_frames=latency_frames, drop_probability=0.0, **changes)


def _moving(robot: MockStretch) -> None:
    robot.set_velocity("arm", 0.02)


def _watch(robot: MockStretch, monitor: SafetyMonitor, source, seconds: float):
    """Check every control period for ``seconds`` (s); the first trip, or None."""
    end = robot.now() + seconds
    while robot.now() < end:
        robot.sleep(1 / RATE)
        trip = monitor.check(source.read())
        if trip is not None:
            return trip
    return None


# ----------------------------------------------------------------------- delay vs staleness
def test_a_steady_six_frame_delay_is_not_stale() -> None:
    robot = MockStretch(seed=1, sensor=_sensor(6))
    robot.sleep(0.5)
    monitor = SafetyMonitor(robot)
    est = robot.wrench_sensor.read()
    assert est.delay == pytest.approx(6 / RATE) and not est.stale
    _moving(robot)
    assert _watch(robot, monitor, robot.wrench_sensor, 3.0) is None  # 0.2 s old every time, fresh
    assert robot.get_status().is_moving()


def test_a_stream_that_stops_is_stale_as_fast_as_at_the_default_delay() -> None:
    """Today's bound at the default delay: stale ``stale_timeout`` after the last arrival; at 6
    frames the same, counted from the arrival, not from the older capture."""
    for frames in (2, 6):
        robot = MockStretch(seed=2, sensor=_sensor(frames))
        robot.sleep(0.5)
        monitor = SafetyMonitor(robot)
        _moving(robot)
        assert _watch(robot, monitor, robot.wrench_sensor, 0.5) is None
        robot.wrench_sensor.fail()
        # the frames already captured still arrive for one delay, then nothing new
        last_capture = robot.now()
        trip = _watch(robot, monitor, robot.wrench_sensor, 2.0)
        assert trip is not None and trip.reason == StopReason.STALE_ESTIMATE, trip
        last_arrival = last_capture + frames / RATE
        limit = monitor.config.stale_timeout
        assert last_arrival + limit - 1 / RATE < trip.t <= last_arrival + limit + 2 / RATE, (frames, trip)


class _Slowing:
    """The simulated sensor whose delay grows by ``extra`` s for captures from ``at`` on, over
    ``ramp`` s of capture time (0: at once); a new estimate still arrives every frame."""

    def __init__(self, robot: MockStretch, at: float, extra: float, ramp: float = 0.0) -> None:
        self.robot, self.at, self.extra, self.ramp = robot, at, extra, ramp
        self.history: list[WrenchEstimate] = []

    def added(self, t: float) -> float:
        if t < self.at:
            return 0.0
        return self.extra if self.ramp == 0 else self.extra * min(1.0, (t - self.at) / self.ramp)

    def read(self) -> WrenchEstimate | None:
        est = self.robot.wrench_sensor.read()
        if est is not None and (not self.history or est.seq != self.history[-1].seq):
            self.history.append(est)
        now = self.robot.now()
        ready = [e for e in self.history if e.arrived + self.added(e.t) <= now + 1e-9]
        e = ready[-1]
        return replace(e, arrived=e.arrived + self.added(e.t), age=now - e.t)


def _measured(robot: MockStretch, monitor: SafetyMonitor, source) -> None:
    """The delay measured over 1 s at rest, as a tare does."""
    delays = []
    end = robot.now() + 1.0
    while robot.now() < end:
        robot.sleep(1 / RATE)
        delays.append(source.read().delay)
    monitor.set_delay(DelayStats.from_delays(delays))


@pytest.mark.parametrize("frames, ramp", [(4, 0.0), (5, 1.0)])
def test_a_delay_that_doubles_mid_run_is_caught(frames: int, ramp: float) -> None:
    """At once (133 -> 267 ms: each frame still arrives, one gap of 167 ms) or over 1 s
    (167 -> 333 ms): caught as late, before the gap alone would say stale."""
    robot = MockStretch(seed=3, sensor=_sensor(frames))
    robot.sleep(0.5)
    monitor = SafetyMonitor(robot)
    source = _Slowing(robot, at=2.0, extra=frames / RATE, ramp=ramp)
    _measured(robot, monitor, source)
    assert monitor.delay.median == pytest.approx(frames / RATE)
    _moving(robot)
    trip = _watch(robot, monitor, source, 3.0)
    assert trip is not None and trip.reason == StopReason.LATE_ESTIMATE, trip
    assert f"measured {1000 * frames / RATE:.0f} ms" in trip.detail
    margin, extra = monitor.config.delay_margin, frames / RATE
    # the first capture whose delay passes the limit, seen at its arrival (within a period)
    t_cross = 2.0 + (ramp * margin / extra if ramp else 0.0)
    arrival = t_cross + frames / RATE + (margin if ramp else extra)
    assert arrival - 1 / RATE <= trip.t <= arrival + 2 / RATE, trip


def test_before_a_tare_an_estimate_later_than_max_delay_stops() -> None:
    robot = MockStretch(seed=4, sensor=_sensor(12))  # 400 ms, beyond the 300 ms allowed
    robot.sleep(1.0)
    monitor = SafetyMonitor(robot)
    trip = monitor.check(robot.wrench_sensor.read())
    assert trip is not None and trip.reason == StopReason.LATE_ESTIMATE and "no tare measured it" in trip.detail


def test_a_delay_beyond_max_delay_is_refused_at_set_delay() -> None:
    robot = MockStretch(seed=0)
    monitor = SafetyMonitor(robot)
    with pytest.raises(ValueError, match="beyond the 300 ms the controllers are built for"):
        monitor.set_delay(DelayStats.from_delays([0.35] * 10))
    monitor.set_delay(DelayStats.from_delays([0.2] * 10))
    assert monitor.delay_limit() == pytest.approx(0.2 + monitor.config.delay_margin)


def test_a_source_that_does_not_say_when_it_arrived_is_judged_by_its_age() -> None:
    robot = MockStretch(seed=0)
    monitor = SafetyMonitor(robot)
    old = WrenchEstimate(t=robot.now() - 0.25, wrench=np.zeros(6), covariance=np.eye(6), frame="base")
    trip = monitor.check(old)
    assert trip is not None and trip.reason == StopReason.STALE_ESTIMATE


# ----------------------------------------------------------------------- the skills' tare
def test_a_skill_measures_the_delay_at_its_tare_and_logs_it() -> None:
    robot = MockStretch(seed=5, sensor=SimSensorConfig.for_gripper("tendon", latency_frames=6))
    res = grasp_blanket(robot, threshold=3.0)
    delay = res.metrics["estimate_delay"]
    assert delay["median_s"] == pytest.approx(6 / RATE) and delay["n"] >= 60
    assert res.success, res.reason


def test_a_skill_refuses_a_delay_it_cannot_control_before_moving() -> None:
    robot = MockStretch(seed=5, sensor=SimSensorConfig.for_gripper("tendon", latency_frames=12))
    start = robot.get_status().positions()
    res = grasp_blanket(robot, threshold=3.0)
    assert not res.success and res.reason == "estimate_too_late", res.reason
    assert "400 ms median" in res.metrics["error"] and "the robot did not move" in res.metrics["error"]
    after = robot.get_status().positions()
    assert all(after[j] == pytest.approx(start[j], abs=1e-6) for j in ("lift", "arm", "base_x"))


# ----------------------------------------------------------------------- speed bounded by delay
def test_the_speed_bound_keeps_the_travel_at_the_tuned_delay() -> None:
    stop = StopCondition(force_axis="z", force_threshold=3.0, debounce=3)
    cfg = SafetyConfig()
    period = 1 / RATE
    reaction = lambda d: d + (stop.debounce + 1) * period  # noqa: E731
    assert bounded_speed(0.02, DEFAULT_SENSOR_LATENCY, stop, period, cfg, 0.3, 3.0) == 0.02
    for frames in (4, 6, 8):
        v = bounded_speed(0.02, frames / RATE, stop, period, cfg, 0.3, 3.0)
        assert v * reaction(frames / RATE) == pytest.approx(0.02 * reaction(DEFAULT_SENSOR_LATENCY))
    stiff = SafetyConfig(contact_stiffness=40_000.0)
    v = bounded_speed(0.02, 8 / RATE, stop, period, stiff, 0.3, 3.0)
    room = 0.8 * (25.0 - 3.0) / 40_000.0
    assert stopping_travel(v, reaction(8 / RATE), 0.3, 3.0) <= room + 1e-9
    assert stopping_travel(v * 1.01, reaction(8 / RATE), 0.3, 3.0) > room


def test_delay_limited_speed_checks_its_arguments() -> None:
    assert delay_limited_speed(0.01, 0.0, 1000.0, 10.0, 0.3, 3.0) == 0.01  # no delay, only braking
    for bad in (dict(speed=0.0), dict(reaction=-1.0), dict(stiffness=0.0), dict(force_budget=float("nan"))):
        args = dict(speed=0.01, reaction=0.1, stiffness=1000.0, force_budget=10.0, max_accel=0.3, max_jerk=3.0)
        args.update(bad)
        with pytest.raises(ValueError, match=next(iter(bad))):
            delay_limited_speed(**args)


def _stiff_descent(contact_stiffness: float | None):
    """``benchmarks/bench_guarded_move.py``'s descent onto the stiffest mattress at 8 frames."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        from bench_guarded_move import stiffest_descent
    finally:
        sys.path.pop(0)
    return stiffest_descent(8, contact_stiffness)


def test_a_guarded_move_at_eight_frames_into_the_stiffest_mattress_stays_under_the_force_limit() -> None:
    # two fingertips press on the mattress: the contact is twice as stiff as one sphere
    res, peak = _stiff_descent(2 * STIFFNESS_MAX)
    assert res.contact and res.stop_reason == "contact", (res.stop_reason, res.error)
    assert res.delay == pytest.approx(8 / RATE, abs=1e-6)
    assert res.moved_speed < 0.002  # bounded far below the 2 cm/s asked
    assert 3.0 < peak < 25.0, peak  # it touched, and stayed under the limit
    # the delay's scaling alone, for the surfaces the skills were tuned on, is not enough here
    res, peak = _stiff_descent(None)
    assert res.moved_speed > 0.005 and peak > 25.0, (res.moved_speed, peak)


# ----------------------------------------------------------------------- status history
def test_status_history_gives_the_state_at_a_capture_time() -> None:
    robot = MockStretch(seed=0)
    hist = StatusHistory(horizon=0.5)
    robot.set_velocity("arm", 0.05)
    statuses = []
    for _ in range(30):
        robot.sleep(1 / RATE)
        s = robot.get_status()
        hist.add(s)
        statuses.append(s)
    t = statuses[20].time
    assert hist.at(t) is statuses[20]
    assert hist.at(t + 0.5 / RATE) is statuses[20]  # between two: the one in force
    assert hist.at(0.0) is hist.at(statuses[-1].time - 0.49)  # older than kept: the oldest
    assert len(hist) <= 17
    with pytest.raises(ValueError, match="horizon"):
        StatusHistory(horizon=0.0)


def test_the_wiping_gains_shrink_with_the_delay_as_the_stability_bound() -> None:
    from controllers.delay import delay_gain_scale

    period, lag, tuned = 1 / RATE, 0.1, DEFAULT_SENSOR_LATENCY
    assert delay_gain_scale(2 / RATE, lag, period, tuned) == 1.0  # at or below the tuned delay
    scales = [delay_gain_scale(k / RATE, lag, period, tuned) for k in (4, 6, 8)]
    assert scales == sorted(scales, reverse=True) and all(0 < s < 1 for s in scales)
    # the discrete loop x[n+1] = x[n] - a x[n-D] is stable for a < 2 sin(pi / (2 (2D + 1))):
    # a loop at that margin at the tuned delay is at the same margin at 8 frames once scaled
    def margin(d: float) -> float:
        cycles = (d + lag) / period
        return 2 * np.sin(np.pi / (2 * (2 * cycles + 1)))

    assert scales[-1] == pytest.approx(margin(8 / RATE) / margin(tuned))
    with pytest.raises(ValueError, match="period"):
        delay_gain_scale(0.1, lag, 0.0, tuned)
