"""One guarded move as it runs: :class:`GuardedRun` waits for the first estimate, tares,
approaches on a jerk-limited profile judging the stop condition on each new estimate, brakes,
retracts and waits until the robot is at rest, recording what happened as it goes.

The arguments are checked, and the result assembled, by :func:`controllers.guarded.guarded_move`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from robot_io import RobotStatus, StretchDriver, WrenchEstimate, WrenchSource
from robot_io.wrench import NewEstimates

from .frames import GravityCompensation
from .guarded_config import GuardedMoveConfig
from .guarded_result import GuardedMoveResult, MoveEnd, TracePoint
from .guarded_speed import bounded_speed
from .motion_axis import MotionAxis
from .motion_profile import VelocityProfile
from .retreat import BackOffResult
from .runtime import base_frame_source, wait_for_estimate, wait_until_still
from .safety import SafetyMonitor, SafetyTrip, StopReason
from .stop_condition import SlowDown
from .tick import ControlTick, Overrun

#: Readings of the effort, one per control cycle at rest, whose mean is an effort condition's
#: reference.
EFFORT_REFERENCE_SAMPLES = 5
#: Driver time (s) allowed for the robot to come to rest after a stop.
REST_TIMEOUT = 3.0


class _Tripped(Exception):
    """The safety monitor tripped during a wait (caught by the move itself)."""


class GuardedRun:
    """The state of one guarded move, filled in as it goes, so that an exception still reports
    what happened; :func:`controllers.guarded.guarded_move` checks the arguments, builds it,
    runs :meth:`execute` and turns it into a :class:`GuardedMoveResult` (:meth:`result`).

    ``speed`` (> 0) is ``|config.speed|``; ``accel_up``, ``accel_max`` (the ramp-up and the
    braking acceleration) and ``jerk`` are the axis's (units/s², units/s³).
    """

    def __init__(self, robot: StretchDriver, sensor: WrenchSource, axis: MotionAxis, config: GuardedMoveConfig,
                 monitor: SafetyMonitor, gravity: GravityCompensation | None, speed: float, accel_up: float,
                 accel_max: float, jerk: float, max_travel: float, timeout: float,
                 force_filter: Callable[[WrenchEstimate], np.ndarray] | None = None,
                 on_cycle: Callable[[RobotStatus, WrenchEstimate | None], None] | None = None,
                 reset_monitor: bool = True) -> None:
        self.reset_monitor = reset_monitor
        self.slow_down: SlowDown | None = config.slow_down
        self.force_filter = force_filter
        self.on_cycle = on_cycle
        self.slowed_at: float | None = None
        self.robot = robot
        self.sensor = sensor
        self.axis = axis
        self.stop = config.stop
        self.monitor = monitor
        self.gravity = gravity
        self.do_tare = config.tare
        self.retract = config.retract
        self.period = config.period
        self.speed = speed
        self.accel_up = accel_up
        self.accel_max = accel_max
        self.jerk = jerk
        self.max_travel = max_travel
        self.timeout = timeout
        # results
        self.contact = False
        self.stop_reason: str | None = None
        self.condition: str | None = None
        self.start_time: float | None = None
        self.trip_time: float | None = None
        self.end_time: float | None = None
        self.travel_at_trip: float | None = None
        self.trip_wrench: list[float] | None = None
        self.trip_force: list[float] | None = None
        self.rest_positions: dict[str, float] | None = None
        self.retracted = 0.0
        self.error: str | None = None
        self.trace: list[TracePoint] = []
        self.source: WrenchSource = sensor
        self.last: WrenchEstimate | None = None
        self.delay = config.sensor_latency  # s: the estimate's delay the move allows for

    # ---------------------------------------------------------------- phases
    def execute(self) -> None:
        """Wait for the first estimate, tare, take the effort reference, bound the speed by the
        delay, approach until a stop, and retract after a contact when asked."""
        robot, monitor = self.robot, self.monitor
        if monitor.trip is not None:  # a tripped monitor must be reset by its owner
            self._safety(monitor.trip)
            return
        if self.reset_monitor:
            monitor.reset()  # restart the freshness clock for this motion
        first = self._first_estimate()
        if first is None:
            return
        self.source = base_frame_source(self.sensor, robot, first.frame, self.gravity)
        if self.do_tare:
            tare = getattr(self.source, "tare", None)
            if not callable(tare):
                raise ValueError("GuardedMoveConfig.tare needs a sensor-frame source or a base-frame source with tare()")
            tare()
        effort_ref = self._effort_reference()
        if self.stop_reason is not None:
            return
        self._bound_speed(first)
        self._approach(effort_ref)
        if self.contact and self.retract is not None and self.stop_reason == MoveEnd.CONTACT:
            self._retract()

    def _bound_speed(self, first: WrenchEstimate) -> None:
        """Bound the speed by the delay (:func:`~controllers.guarded_speed.bounded_speed`): the
        monitor's measured one (95th percentile), else the first estimate's, when longer than
        the config's ``sensor_latency``."""
        measured = self.monitor.delay
        if measured is not None:
            self.delay = max(self.delay, measured.p95)
        elif first.delay is not None:
            self.delay = max(self.delay, first.delay)
        self.speed = bounded_speed(self.speed, self.delay, self.stop, self.period, self.monitor.config,
                                   self.accel_max, self.jerk)
        if self.slow_down is not None:
            # the stop usually trips at the slow speed: it is bounded the same way
            slow = bounded_speed(self.slow_down.speed, self.delay, self.stop, self.period, self.monitor.config,
                                 self.accel_max, self.jerk)
            if slow >= self.speed:
                self.slow_down = None  # already as slow as the slow-down would make it
            elif slow < self.slow_down.speed:
                self.slow_down = replace(self.slow_down, speed=slow)

    def _first_estimate(self) -> WrenchEstimate | None:
        """Wait (monitored, at rest) for the source's first estimate; None after a safety trip."""

        def tripped() -> bool:
            trip = self.monitor.check(None, self.robot.get_status())
            if trip is not None:
                self._safety(trip)
            return trip is not None

        return wait_for_estimate(self.robot, self.sensor.read, poll=self.period, between=tripped).estimate

    def _effort_reference(self) -> float | None:
        """Mean of a few efforts at rest (one per control cycle), when an effort condition is set."""
        if self.stop.effort is None:
            return None
        name = self.stop.effort[0]
        values = []
        for _ in range(EFFORT_REFERENCE_SAMPLES):
            status = self.robot.get_status()
            trip = self.monitor.check(self._read(), status)
            if trip is not None:
                self._safety(trip)
                return None
            values.append(float(status.efforts[name]))
            self.robot.sleep(self.period)
        return float(np.mean(values))

    def _read(self) -> WrenchEstimate | None:
        est = self.source.read()
        if est is not None:
            self.last = est
        return est

    def _approach(self, effort_ref: float | None) -> None:
        robot, axis, stop = self.robot, self.axis, self.stop
        profile = VelocityProfile(self.period, self.speed, self.accel_up, self.accel_max, self.jerk)
        t0 = self.start_time = robot.now()
        tick = ControlTick(robot, self.period, overrun=Overrun.CATCH_UP, min_sleep=1e-9, start=t0)
        estimates = NewEstimates()
        judged: np.ndarray | None = None  # what the force conditions judge: the newest estimate, filtered
        force_count = effort_count = slow_count = 0
        braking = False
        slow_cond = self.slow_down.condition_for(stop) if self.slow_down is not None else None
        while True:
            status = robot.get_status()
            now = robot.now()
            est = self._read()
            trip = self.monitor.check(est, status)
            travel = axis.travel(status)
            if trip is not None:
                self._record(now, travel, 0.0, est, False)
                self._safety(trip)
                return
            if self.on_cycle is not None:
                self.on_cycle(status, est)
            # ---- stop condition, debounced on new estimates (force) or cycles (effort)
            is_new = estimates.take(est)
            if is_new:
                judged = est.wrench if self.force_filter is None else self.force_filter(est)  # type: ignore[union-attr]
            met_name = stop.force_condition(judged) if (est is not None and stop.uses_force) else None
            if is_new:
                force_count = force_count + 1 if met_name else 0
                if slow_cond is not None and self.slowed_at is None:
                    slow_count = slow_count + 1 if slow_cond.force_condition(judged) else 0
                    if slow_count >= self.slow_down.debounce and not braking:  # type: ignore[union-attr]
                        self.slowed_at = travel
                        profile.slow_to(self.slow_down.speed)  # type: ignore[union-attr]
            effort_met = stop.effort_condition(status.efforts, effort_ref)
            effort_count = effort_count + 1 if effort_met else 0
            if not braking:
                reason = None
                if met_name and force_count >= stop.debounce:
                    reason, self.condition = MoveEnd.CONTACT, met_name
                    self.trip_force = [float(x) for x in judged[:3]]  # type: ignore[index]
                elif effort_met and effort_count >= stop.debounce:
                    reason, self.condition = MoveEnd.CONTACT, "effort"
                elif now - t0 >= self.timeout - 1e-9:
                    reason = MoveEnd.TIMEOUT
                else:
                    ahead = profile.braking_distance() + profile.velocity * self.period
                    if travel + ahead >= self.max_travel:
                        reason = MoveEnd.MAX_TRAVEL
                    elif axis.room(robot, status) <= ahead + 1e-3:
                        reason = MoveEnd.TRAVEL_END
                if reason is not None:
                    braking = True
                    self.contact = reason == MoveEnd.CONTACT
                    self.stop_reason = reason
                    self.trip_time, self.travel_at_trip = now, travel
                    self.trip_wrench = est.wrench.tolist() if est is not None else None
                    profile.brake()
            # ---- profile: the velocity for the next cycle
            rate = profile.step()
            axis.command(robot, rate, float(profile.inp.max_acceleration[0]))
            self._record(now, travel, rate, est, bool(met_name) or effort_met)
            if braking and profile.finished and rate == 0.0:
                break
            tick.wait()
        self.settle(monitored=True)

    def _retract(self) -> None:
        robot, axis = self.robot, self.axis
        status = robot.get_status()
        before = axis.travel(status)
        duration = self.retract / self.speed
        for j, r in axis.rates.items():
            delta = -r * self.retract
            s = robot.spec(j)
            robot.move_by(j, delta, speed=min(s.max_speed, max(abs(delta) / duration, 1e-4)))
        tripped: list[SafetyTrip] = []

        def check() -> None:
            trip = self.monitor.check(self._read(), robot.get_status())
            if trip is not None:
                tripped.append(trip)
                raise _Tripped

        robot.sleep(self.period)  # the move was just commanded: a status may not show it moving yet
        try:
            check()
            wait_until_still(robot, duration + REST_TIMEOUT - self.period, self.period, joints=axis.joints, each=check)
        except _Tripped:
            self._safety(tripped[0])
        self.retracted = before - axis.travel(robot.get_status())

    # ---------------------------------------------------------------- endings
    def _safety(self, trip: SafetyTrip) -> None:
        """The monitor stopped the robot: record why and wait until it is at rest."""
        self.stop_reason = trip.reason
        if self.trip_time is None:
            self.trip_time = trip.t
            self.travel_at_trip = self.axis.travel(self.robot.get_status()) if self.start_time is not None else None
            self.trip_wrench = self.last.wrench.tolist() if self.last is not None else None
        self.settle(monitored=False)

    def settle(self, monitored: bool) -> None:
        """Wait until the moved joints are at rest; record the rest pose (once)."""
        robot = self.robot

        def check() -> None:
            nonlocal monitored
            if monitored:
                trip = self.monitor.check(self._read(), robot.get_status())
                if trip is not None:
                    self.stop_reason = trip.reason
                    monitored = False

        try:
            if not wait_until_still(robot, REST_TIMEOUT, self.period, joints=self.axis.joints, each=check):
                robot.stop()
            if self.end_time is None:
                self.end_time = robot.now()
            if self.rest_positions is None:
                self.rest_positions = robot.get_status().positions()
        except Exception:  # noqa: BLE001 - the driver itself failed; report what we have
            pass

    def _record(self, t: float, travel: float, rate: float, est: WrenchEstimate | None, met: bool) -> None:
        w = est.wrench.tolist() if est is not None else None
        self.trace.append(TracePoint(t, travel, rate, w, met))

    def result(self, expected: float, joint: str | None, direction: np.ndarray | None, speed: float,
               backed: BackOffResult | None = None) -> GuardedMoveResult:
        """The move's :class:`GuardedMoveResult`: ``expected`` its expected stopping distance,
        ``joint``, ``direction`` and ``speed`` what was asked, ``backed`` its back-off, if any."""
        try:
            status = self.robot.get_status()
            final = status.positions()
            travel_now = self.axis.travel(status)
        except Exception:  # noqa: BLE001
            final, travel_now = dict(self.axis.start), 0.0
        rest = self.rest_positions if self.rest_positions is not None else final
        travel = self.axis.travel_of(rest) if self.rest_positions is not None else travel_now
        overshoot = travel - self.travel_at_trip if self.travel_at_trip is not None else None
        duration = (self.end_time - self.start_time) if (self.end_time is not None and self.start_time is not None) else None
        return GuardedMoveResult(
            contact=self.contact,
            stop_reason=self.stop_reason or StopReason.EXCEPTION,
            condition=self.condition,
            start_time=self.start_time,
            trip_time=self.trip_time,
            end_time=self.end_time,
            duration=duration,
            travel_at_trip=self.travel_at_trip,
            travel=travel,
            overshoot=overshoot,
            expected_stopping_distance=expected,
            trip_wrench=self.trip_wrench,
            rest_positions=dict(rest),
            final_positions=dict(final),
            retracted=self.retracted,
            error=self.error,
            trace=list(self.trace),
            joint=joint,
            slowed_at=self.slowed_at,
            trip_force=self.trip_force,
            direction=direction.tolist() if direction is not None else None,
            speed=speed,
            backed_off=backed.distance if backed is not None else 0.0,
            backoff_detail=backed.detail if backed is not None else "",
            delay=self.delay if self.start_time is not None else None,
            moved_speed=self.speed,
        )


__all__ = ["EFFORT_REFERENCE_SAMPLES", "GuardedRun", "REST_TIMEOUT"]
