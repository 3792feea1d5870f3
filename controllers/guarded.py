"""Force-guarded moves: drive the gripper along a joint or a Cartesian direction until it feels contact.

:func:`guarded_move` is the building block of every contact-rich skill (lower onto the bed,
reach until touching a limb). It moves the gripper with a jerk-limited velocity profile
(ruckig, velocity interface, run online at the controller period), judges a
:class:`StopCondition` on each new wrench estimate in the robot's base frame (and, if asked, on
a motor effort), brakes to rest when the condition has held on ``debounce`` consecutive new
estimates, optionally retracts, and returns a :class:`GuardedMoveResult` that says what
happened, with one :class:`TracePoint` per control cycle. Every motion runs under a
:class:`~controllers.safety.SafetyMonitor` and is bounded in travel and time.

Typical use (lower the lift until the bed pushes up with more than 3 N)::

    from controllers.guarded import StopCondition, guarded_move

    result = guarded_move(robot, robot.wrench_sensor, joint="lift", speed=-0.03,
                          stop=StopCondition(force_axis="z", force_threshold=3.0),
                          max_travel=0.2, timeout=10.0, tare=True, retract=0.01)
    if result.contact:
        ...

The pieces it runs on have their own modules, re-exported here: the stop and slow-down
conditions (:mod:`controllers.stop_condition`), the ruckig profile and braking distance
(:mod:`controllers.motion_profile`), the axis (:mod:`controllers.motion_axis`), the result
(:mod:`controllers.guarded_result`) and the runtime (:mod:`controllers.runtime`).

Only driver time is used (:meth:`StretchDriver.now` / :meth:`StretchDriver.sleep`), so the same
code runs faster than real time on :class:`robot_io.sim.MockStretch` and is reproducible.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Callable, Sequence

import numpy as np

from robot_io import VELOCITY_JOINTS, RobotStatus, StretchDriver, WrenchEstimate, WrenchSource
from robot_io.util.validation import check_number

from .frames import GravityCompensation
from .guarded_result import CONTACT, MAX_TRAVEL, TIMEOUT, TRAVEL_END, GuardedMoveResult, MoveEnd, TracePoint
from .motion_axis import MotionAxis
from .motion_profile import VelocityProfile, braking_distance
from .retreat import DEFAULT_BACKOFF_M, BackOffResult, back_off
from .runtime import base_frame_source, wait_for_estimate, wait_until_still
from .delay import delay_limited_speed
from .safety import BACKOFF_REASONS, SafetyConfig, SafetyMonitor, SafetyTrip, StopReason, exception_reason
from .stop_condition import DEFAULT_DEBOUNCE, SlowDown, StopCondition

#: The delay (s) between a capture and the moment its estimate is readable that the skills'
#: speeds were chosen and measured at: two frames at 30 Hz (the paper's network ran at 25 fps
#: on the robot's CPU, one frame of inference after one of capture). A longer delay slows a
#: guarded move so that it travels no farther before it can react (:func:`guarded_move`).
DEFAULT_SENSOR_LATENCY = 0.067

#: Share of the room between a stop's threshold and the force limit that the travel after a
#: touch may fill on the stiffest contact allowed for (``SafetyConfig.contact_stiffness``);
#: the rest is for the estimate's noise.
STIFFNESS_BUDGET = 0.8

_EFFORT_REFERENCE_SAMPLES = 5
_REST_TIMEOUT = 3.0  # s of driver time allowed for the robot to come to rest after a stop


def guarded_move(
    robot: StretchDriver,
    sensor: WrenchSource,
    *,
    joint: str | None = None,
    direction: Sequence[float] | None = None,
    speed: float,
    stop: StopCondition,
    max_travel: float,
    timeout: float,
    tare: bool = False,
    retract: float | None = None,
    monitor: SafetyMonitor | None = None,
    gravity: GravityCompensation | None = None,
    period: float = 1 / 30,
    max_jerk: float | None = None,
    sensor_latency: float = DEFAULT_SENSOR_LATENCY,
    backoff: float | None = DEFAULT_BACKOFF_M,
    slow_down: SlowDown | None = None,
    force_filter: Callable[[WrenchEstimate], np.ndarray] | None = None,
    on_cycle: Callable[[RobotStatus, WrenchEstimate | None], None] | None = None,
    reset_monitor: bool = True,
) -> GuardedMoveResult:
    """Move the gripper along one joint or a base-frame direction until ``stop`` holds, then stop.

    Motion: give ``joint`` (any velocity-controlled joint; the sign of ``speed`` is the
    direction, e.g. ``joint="lift", speed=-0.03`` lowers the lift at 3 cm/s) or ``direction``
    (a base-frame 3-vector, normalized here; ``speed`` > 0 in m/s): ``(0, 0, -1)`` is straight
    down, ``(1, 0, 0)`` base forward, ``(0, -1, 0)`` extends the arm. A Cartesian move uses only
    ``base_x`` (base x), ``lift`` (z) and ``arm`` (toward base -y at ``base_theta`` 0): the joint
    velocities are the pseudo-inverse of the 3x3 linear block of the grasp centre's Jacobian
    (rotated into the base frame) times the Cartesian velocity; the wrist and base rotation are
    held. ``travel`` is measured along the joint or the direction, in m (rad for a rotary joint).

    Profile: ruckig's velocity interface, stepped online once per ``period`` (s): the rate of
    travel ramps to ``|speed|`` with the joints' ``default_accel`` and a jerk limit
    ``max_jerk`` (default ``max_accel / 0.1 s``), and every cycle ``robot.set_velocity`` gets the
    velocity for the next cycle, then the loop sleeps (driver time) until the next tick. On a
    trip it brakes to rest with ruckig at the joints' ``max_accel``; a safety trip stops the
    robot at once (``robot.stop()``).

    Wrench: ``sensor`` is any source with ``read() -> WrenchEstimate | None``. A sensor-frame
    source (``estimate.frame == "sensor"``) is wrapped in
    :class:`~controllers.frames.CompensatedWrench` (with ``gravity``, if given) so the stop
    condition is judged in the base frame; a ``"base"``-frame source is used as it is.
    ``tare=True`` zeroes the reading at the start pose (``.tare()`` on that wrapper, or on a
    base-frame source that has one) with the gripper at rest and out of contact. Without a tare
    or gravity compensation the change of the gripper's weight away from the pose where the
    sensor was biased is read as a force. The simulated sensor, like the authors' ATI, is biased
    with the wrist level; at a wrist pitch of -45° on an SE3 the change reads about 3.4 N
    horizontally (base -y) and 1.4 N down (3.7 N in all): the downward part delays a vertical
    trip, the horizontal part can trip an ``x``/``y`` or magnitude condition by itself.

    Stopping distance: ``expected_stopping_distance`` is the distance the robot moves between
    the moment the condition becomes true in the world and rest, for a noiseless sensor::

        |speed| * (sensor_latency + debounce * period + period) + d_brake(|speed|)

    The condition becomes true between two captures: up to one period until the next capture,
    ``sensor_latency`` until that estimate is readable, ``debounce - 1`` more periods until the
    last of the ``debounce`` estimates has been captured, and up to one control period until
    the loop reads it; meanwhile the robot moves at ``|speed|``. ``d_brake`` is the braking
    distance of the jerk-limited profile from ``|speed|`` to rest (ruckig offline with
    ``max_accel`` and ``max_jerk``). A noisy estimate can cross the threshold later (or
    earlier), each dropped frame in the debounce window adds a period (``MockStretch`` drops 2 %
    of frames), and a driver that cannot brake at ``max_accel`` through ``set_velocity`` brakes
    longer: the figure is a nominal bound, not a guarantee.

    Delay: every stop decision acts on an estimate one delay old. The move takes the delay the
    monitor measured at its tare (95th percentile, :meth:`SafetyMonitor.set_delay`), else the
    first estimate's own (``arrived - t``), where it is longer than ``sensor_latency``, and
    bounds its speed by it
    before it starts (``moved_speed`` in the result): (1) the travel during the reaction time
    (delay, debounce and a control period) is held to what it is at
    :data:`DEFAULT_SENSOR_LATENCY`, where the skills' speeds were measured (the speed is scaled
    by the ratio of the reaction times), and (2) with ``SafetyConfig.contact_stiffness`` set,
    the travel from the touch to rest on a contact that stiff adds at most
    :data:`STIFFNESS_BUDGET` of the room between the threshold and the force limit
    (:func:`controllers.delay.delay_limited_speed`). A slow-down at or above the bounded speed
    is dropped, and a slower one is bounded the same way (the stop usually trips at the slow
    speed). So the force after a touch stays bounded at any latency.

    Bounds: the motion brakes so as to come to rest within ``max_travel`` (> 0; the look-ahead
    assumes braking at the slower ramp-up acceleration, so it holds also for a driver whose
    ``set_velocity`` cannot brake at ``max_accel``), and stops when
    ``timeout`` (s of driver time from the start of the motion) has passed, or before a joint's
    soft limit; these return ``contact=False`` with ``stop_reason`` ``"max_travel"``,
    ``"timeout"`` or ``"travel_end"``, not an exception.

    Safety: ``monitor`` (default ``SafetyMonitor(robot)``) checks the base-frame estimate and the
    status every cycle (force limit, stale or invalid estimate, joint limits, run-stop); a trip
    stops the robot and is returned as ``stop_reason=trip.reason``. A monitor that has already
    tripped is not reset: the move returns its reason without moving. Any ``Exception`` inside
    (a sensor's ``read()`` raising, a refused command) stops the robot and returns
    ``stop_reason="exception"`` with ``error``; a ``KeyboardInterrupt`` stops the robot and
    propagates.

    Retract: ``retract`` (m, > 0) moves back by that distance opposite the motion after a
    contact (position moves at ``|speed|``, waiting until stopped, still monitored).

    Back-off: a move that ends on a sensor fault (no, lost, stale, invalid, frozen or
    effort-contradicted estimate), the force limit, an exception or a driver error may be
    pressing on something without knowing it; it backs off by ``backoff`` (m, default 3 cm)
    opposite the motion with :func:`~controllers.retreat.back_off` (no estimate trusted, soft
    limits kept, refused while run-stopped) and reports it in ``backed_off``. ``None``: stop
    only. ``final_positions`` say where it left the joints.

    Args:
        robot: the driver.
        sensor: the wrench source.
        joint: the joint to move (exclusive with ``direction``).
        direction: base-frame direction (exclusive with ``joint``).
        speed: joint velocity (signed, joint units/s) or Cartesian speed (m/s, > 0).
        stop: the stop condition.
        max_travel: largest travel (m or rad, > 0).
        timeout: longest motion time (s, > 0).
        tare: zero the wrench at the start pose first.
        retract: distance to move back after a contact (m), None for none.
        monitor: the safety monitor.
        gravity: gravity compensation for a sensor-frame source.
        period: control period (s, > 0); 1/30 matches a 30 Hz camera.
        max_jerk: jerk limit (units/s³); default ``max_accel / 0.1``.
        sensor_latency: the least capture-to-readable delay (s, >= 0) to allow for; a longer
            one measured at the tare or given by the first estimate replaces it (see Delay). It
            gives ``expected_stopping_distance``.
        backoff: distance to back off after a failure (m, > 0), None for none.
        slow_down: slow to a lower speed once the force starts to rise (:class:`SlowDown`;
            decelerating at ``max_accel``). ``expected_stopping_distance`` stays the full
            speed's: a touch can come before the slow-down.
        force_filter: a filter stage between the estimate and the stop (and slow-down)
            condition: called once with each new base-frame estimate, it returns the force
            (N, base frame, 3-vector) the conditions judge, e.g. a low-pass
            (:class:`~controllers.low_pass.LowPass`). A stateful filter keeps its state after
            the move, so a caller can carry it on (the wiper does). Its lag adds to the
            stopping distance. None: the raw estimate is judged.
        on_cycle: called once per control cycle of the motion with the status and the newest
            estimate (base frame, None before the first), after the safety check: a caller's
            own trace or observer. It must not command the robot.
        reset_monitor: reset ``monitor`` at the start (its freshness clock and the plausibility
            checks' references, taken at rest). False for a move inside a longer run whose
            monitor was referenced already (the wiper's approach, after its tare): re-referencing
            there gave the wrist's effort check false alarms later in the wipe
            (``docs/controllers.md``).

    Returns:
        A :class:`GuardedMoveResult`.

    Raises:
        ValueError, TypeError: bad arguments (before anything moves).
    """
    # ---------------------------------------------------------------- arguments
    if not isinstance(stop, StopCondition):
        raise TypeError(f"stop must be a StopCondition, got {type(stop).__name__}")
    if (joint is None) == (direction is None):
        raise ValueError("give exactly one of joint= or direction=")
    v = check_number("speed", speed)
    if v == 0.0:
        raise ValueError("speed must not be 0")
    d_unit: np.ndarray | None = None
    if joint is not None:
        if joint not in VELOCITY_JOINTS:
            raise ValueError(f"joint must be one of {', '.join(VELOCITY_JOINTS)}, got {joint!r}")
    else:
        d = np.asarray(direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-9:
            raise ValueError(f"direction must be a finite, non-zero 3-vector, got {direction!r}")
        if v < 0:
            raise ValueError("with direction=, speed must be > 0 (flip the direction to reverse)")
        d_unit = d / np.linalg.norm(d)
    max_travel = check_number("max_travel", max_travel, positive=True)
    timeout = check_number("timeout", timeout, positive=True)
    period = check_number("period", period, positive=True)
    sensor_latency = check_number("sensor_latency", sensor_latency)
    if sensor_latency < 0:
        raise ValueError(f"sensor_latency must be >= 0 s, got {sensor_latency}")
    if retract is not None:
        retract = check_number("retract", retract, positive=True)
    if max_jerk is not None:
        max_jerk = check_number("max_jerk", max_jerk, positive=True)
    if backoff is not None:
        backoff = check_number("backoff", backoff, positive=True)
    if not callable(getattr(sensor, "read", None)):
        raise TypeError(f"sensor must have a read() method, got {type(sensor).__name__}")
    for name, fn in (("force_filter", force_filter), ("on_cycle", on_cycle)):
        if fn is not None and not callable(fn):
            raise TypeError(f"{name} must be callable, got {type(fn).__name__}")
    if force_filter is not None and not stop.uses_force:
        raise ValueError("force_filter needs a stop condition with a force condition (axis, direction or magnitude)")

    status = robot.get_status()
    axis = MotionAxis(robot, status, joint, d_unit, math.copysign(1.0, v))
    speed_abs = abs(v)
    vmax, accel_up, accel_max = axis.limits(robot)
    if speed_abs > vmax * (1 + 1e-9):
        raise ValueError(f"speed {speed_abs} exceeds the largest speed the joints allow along this motion ({vmax:.4g})")
    monitor = monitor or SafetyMonitor(robot)
    limit = monitor.config.force_limit
    for name, value in (("force_threshold", stop.force_threshold), ("magnitude_threshold", stop.magnitude_threshold)):
        if value is not None and value >= limit:
            raise ValueError(f"StopCondition.{name} = {value:g} N is at or above the safety monitor's force limit "
                             f"({limit:g} N): the monitor would stop the robot before the condition could hold")
    if slow_down is not None:
        if not isinstance(slow_down, SlowDown):
            raise TypeError(f"slow_down must be a SlowDown, got {type(slow_down).__name__}")
        slow_down.condition_for(stop)  # ValueError without a force condition
        top = stop.force_threshold if stop.force_threshold is not None else stop.magnitude_threshold
        if slow_down.threshold >= float(top):  # type: ignore[arg-type]
            raise ValueError(f"SlowDown.threshold ({slow_down.threshold:g} N) must be below the stop's ({top:g} N)")
        if slow_down.speed >= speed_abs:
            raise ValueError(f"SlowDown.speed ({slow_down.speed:g}) must be below the move's speed ({speed_abs:g})")
    jerk = max_jerk if max_jerk is not None else accel_max / 0.1

    run = _Run(robot, sensor, axis, stop, monitor, gravity, tare, retract,
               period, speed_abs, accel_up, accel_max, jerk, max_travel, timeout, slow_down, force_filter, on_cycle,
               reset_monitor)
    run.delay = sensor_latency
    try:
        with run.monitor.guard():
            run.execute()
    except Exception as exc:  # noqa: BLE001 - reported in the result; BaseException propagates
        run.stop_reason = exception_reason(exc)
        run.error = f"{type(exc).__name__}: {exc}"
        run.settle(monitored=False)
    backed: BackOffResult | None = None
    if backoff is not None and run.start_time is not None and run.stop_reason in BACKOFF_REASONS:
        backed = back_off(robot, axis.rates, backoff, period=period)
    reaction = run.delay + stop.debounce * period + period
    expected = run.speed * reaction + braking_distance(run.speed, accel_max, jerk)
    return run.result(expected, joint, d_unit, v, backed)


def bounded_speed(speed: float, delay: float, stop: StopCondition, period: float, config: SafetyConfig,
                  accel: float, jerk: float) -> float:
    """The speed (units/s, at most ``speed``) a guarded move runs at with estimates ``delay`` s
    late: scaled so the travel during the reaction time (delay, ``stop.debounce`` periods and
    one more) is what it is at :data:`DEFAULT_SENSOR_LATENCY`, and with
    ``config.contact_stiffness`` no faster than :func:`~controllers.delay.delay_limited_speed`
    allows for :data:`STIFFNESS_BUDGET` of the room between the stop's force threshold and
    ``config.force_limit`` (N). ``accel`` and ``jerk`` (units/s², units/s³) are the braking's."""
    detect = (stop.debounce + 1) * period
    reaction = delay + detect
    v = speed
    if delay > DEFAULT_SENSOR_LATENCY:
        v = speed * (DEFAULT_SENSOR_LATENCY + detect) / reaction
    threshold = stop.force_threshold if stop.force_threshold is not None else stop.magnitude_threshold
    if config.contact_stiffness is not None and threshold is not None:
        budget = STIFFNESS_BUDGET * (config.force_limit - float(threshold))
        v = delay_limited_speed(v, reaction, config.contact_stiffness, budget, accel, jerk)
    return v



class _Tripped(Exception):
    """The safety monitor tripped during a wait (caught by the move itself)."""


class _Run:
    """State of one guarded move, filled in as it goes, so an exception still reports what happened."""

    def __init__(self, robot, sensor, axis, stop, monitor, gravity, tare, retract, period, speed, accel_up,
                 accel_max, jerk, max_travel, timeout, slow_down=None, force_filter=None,
                 on_cycle=None, reset_monitor=True) -> None:  # type: ignore[no-untyped-def]
        self.reset_monitor = reset_monitor
        self.slow_down: SlowDown | None = slow_down
        self.force_filter = force_filter
        self.on_cycle = on_cycle
        self.slowed_at: float | None = None
        self.robot: StretchDriver = robot
        self.sensor = sensor
        self.axis: MotionAxis = axis
        self.stop = stop
        self.monitor: SafetyMonitor = monitor
        self.gravity = gravity
        self.do_tare = tare
        self.retract = retract
        self.period = period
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
        self.delay = 0.0  # s: the estimate's delay the move allows for (set before it runs)

    # ---------------------------------------------------------------- phases
    def execute(self) -> None:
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
                raise ValueError("tare=True needs a sensor-frame source or a base-frame source with tare()")
            tare()
        effort_ref = self._effort_reference()
        if self.stop_reason is not None:
            return
        self._bound_speed(first)
        self._approach(effort_ref)
        if self.contact and self.retract is not None and self.stop_reason == CONTACT:
            self._retract()

    def _bound_speed(self, first: WrenchEstimate) -> None:
        """Bound the speed by the delay (:func:`bounded_speed`): the monitor's measured one (95th
        percentile), else the first estimate's, when longer than the given ``sensor_latency``."""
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
        for _ in range(_EFFORT_REFERENCE_SAMPLES):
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
        tick = t0
        last_seq: int | None = None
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
            is_new = est is not None and est.seq != last_seq
            if is_new:
                judged = est.wrench if self.force_filter is None else self.force_filter(est)  # type: ignore[union-attr]
            met_name = stop.force_condition(judged) if (est is not None and stop.uses_force) else None
            if is_new:
                last_seq = est.seq  # type: ignore[union-attr]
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
                    reason, self.condition = CONTACT, met_name
                    self.trip_force = [float(x) for x in judged[:3]]  # type: ignore[index]
                elif effort_met and effort_count >= stop.debounce:
                    reason, self.condition = CONTACT, "effort"
                elif now - t0 >= self.timeout - 1e-9:
                    reason = TIMEOUT
                else:
                    ahead = profile.braking_distance() + profile.velocity * self.period
                    if travel + ahead >= self.max_travel:
                        reason = MAX_TRAVEL
                    elif axis.room(robot, status) <= ahead + 1e-3:
                        reason = TRAVEL_END
                if reason is not None:
                    braking = True
                    self.contact = reason == CONTACT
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
            tick += self.period
            wait = tick - robot.now()
            if wait > 1e-9:
                robot.sleep(wait)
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
            wait_until_still(robot, duration + _REST_TIMEOUT - self.period, self.period, joints=axis.joints, each=check)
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
            if not wait_until_still(robot, _REST_TIMEOUT, self.period, joints=self.axis.joints, each=check):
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


__all__ = [
    "CONTACT",
    "DEFAULT_DEBOUNCE",
    "DEFAULT_SENSOR_LATENCY",
    "STIFFNESS_BUDGET",
    "bounded_speed",
    "GuardedMoveResult",
    "MAX_TRAVEL",
    "MoveEnd",
    "SlowDown",
    "StopCondition",
    "TIMEOUT",
    "TRAVEL_END",
    "TracePoint",
    "braking_distance",
    "guarded_move",
]
