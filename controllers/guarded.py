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

    from controllers.guarded import GuardedMoveConfig, StopCondition, guarded_move

    lower = GuardedMoveConfig(speed=-0.03, stop=StopCondition(force_axis="z", force_threshold=3.0),
                              tare=True, retract=0.01)
    result = guarded_move(robot, robot.wrench_sensor, lower, joint="lift", max_travel=0.2, timeout=10.0)
    if result.contact:
        ...

This module checks the arguments and assembles the result; the pieces have their own modules,
the names a caller needs re-exported here: the settings (:mod:`controllers.guarded_config`),
the stop and slow-down conditions (:mod:`controllers.stop_condition`), the speed bound for the
delay and the stopping distance (:mod:`controllers.guarded_speed`), the run itself
(:mod:`controllers.guarded_run`), the ruckig profile and braking distance
(:mod:`controllers.motion_profile`), the axis (:mod:`controllers.motion_axis`), the result
(:mod:`controllers.guarded_result`) and the runtime (:mod:`controllers.runtime`).

Only driver time is used (:meth:`StretchDriver.now` / :meth:`StretchDriver.sleep`), so the same
code runs faster than real time on :class:`robot_io.sim.MockStretch` and is reproducible.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from robot_io import VELOCITY_JOINTS, RobotStatus, StretchDriver, WrenchEstimate, WrenchSource
from robot_io.util.validation import check_number

from .frames import GravityCompensation
from .guarded_config import GuardedMoveConfig
from .guarded_result import GuardedMoveResult, MoveEnd, TracePoint
from .guarded_run import GuardedRun
from .guarded_speed import DEFAULT_SENSOR_LATENCY, STIFFNESS_BUDGET, bounded_speed, expected_stopping_distance
from .motion_axis import MotionAxis
from .motion_profile import braking_distance
from .retreat import BackOffResult, back_off
from .safety import BACKOFF_REASONS, SafetyMonitor, exception_reason
from .stop_condition import DEFAULT_DEBOUNCE, SlowDown, StopCondition


def guarded_move(
    robot: StretchDriver,
    sensor: WrenchSource,
    config: GuardedMoveConfig,
    *,
    joint: str | None = None,
    direction: Sequence[float] | None = None,
    max_travel: float,
    timeout: float,
    monitor: SafetyMonitor | None = None,
    gravity: GravityCompensation | None = None,
    force_filter: Callable[[WrenchEstimate], np.ndarray] | None = None,
    on_cycle: Callable[[RobotStatus, WrenchEstimate | None], None] | None = None,
    reset_monitor: bool = True,
) -> GuardedMoveResult:
    """Move the gripper along one joint or a base-frame direction until ``config.stop`` holds, then stop.

    ``config`` (:class:`~controllers.guarded_config.GuardedMoveConfig`) says how the move goes
    and when it stops (``speed``, ``stop``, ``slow_down``, ``tare``, ``retract``, ``period``,
    ``max_jerk``, ``sensor_latency``, ``backoff``: the names below are its fields); the call says
    where it goes, how far and how long at most, and what it runs with.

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
    the moment the condition becomes true in the world and rest, for a noiseless sensor
    (:func:`~controllers.guarded_speed.expected_stopping_distance`)::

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
    :data:`~controllers.guarded_speed.DEFAULT_SENSOR_LATENCY`, where the skills' speeds were
    measured (the speed is scaled by the ratio of the reaction times), and (2) with ``SafetyConfig.contact_stiffness`` set,
    the travel from the touch to rest on a contact that stiff adds at most
    :data:`~controllers.guarded_speed.STIFFNESS_BUDGET` of the room between the threshold and
    the force limit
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
        config: the move's settings (:class:`~controllers.guarded_config.GuardedMoveConfig`).
        joint: the joint to move (exclusive with ``direction``).
        direction: base-frame direction (exclusive with ``joint``); ``config.speed`` must then
            be > 0.
        max_travel: largest travel (m or rad, > 0).
        timeout: longest motion time (s, > 0).
        monitor: the safety monitor (default ``SafetyMonitor(robot)``).
        gravity: gravity compensation for a sensor-frame source.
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
            monitor was referenced already (the wiper's approach, after its tare): there a new
            reference, taken on the way down, gave the wrist's effort check false alarms later
            in the wipe (``docs/controllers.md``).

    Returns:
        A :class:`GuardedMoveResult`.

    Raises:
        ValueError, TypeError: bad arguments (before anything moves).
    """
    # ---------------------------------------------------------------- arguments
    if not isinstance(config, GuardedMoveConfig):
        raise TypeError(f"config must be a GuardedMoveConfig, got {type(config).__name__}")
    stop, v = config.stop, config.speed
    if (joint is None) == (direction is None):
        raise ValueError("give exactly one of joint= or direction=")
    d_unit: np.ndarray | None = None
    if joint is not None:
        if joint not in VELOCITY_JOINTS:
            raise ValueError(f"joint must be one of {', '.join(VELOCITY_JOINTS)}, got {joint!r}")
    else:
        d = np.asarray(direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-9:
            raise ValueError(f"direction must be a finite, non-zero 3-vector, got {direction!r}")
        if v < 0:
            raise ValueError("with direction=, GuardedMoveConfig.speed must be > 0 (flip the direction to reverse)")
        d_unit = d / np.linalg.norm(d)
    max_travel = check_number("max_travel", max_travel, positive=True)
    timeout = check_number("timeout", timeout, positive=True)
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
    jerk = config.max_jerk if config.max_jerk is not None else accel_max / 0.1

    run = GuardedRun(robot, sensor, axis, config, monitor, gravity, speed_abs, accel_up, accel_max, jerk, max_travel,
                     timeout, force_filter, on_cycle, reset_monitor)
    try:
        with run.monitor.guard():
            run.execute()
    except Exception as exc:  # noqa: BLE001 - reported in the result; BaseException propagates
        run.stop_reason = exception_reason(exc)
        run.error = f"{type(exc).__name__}: {exc}"
        run.settle(monitored=False)
    backed: BackOffResult | None = None
    if config.backoff is not None and run.start_time is not None and run.stop_reason in BACKOFF_REASONS:
        backed = back_off(robot, axis.rates, config.backoff, period=config.period)
    expected = expected_stopping_distance(run.speed, run.delay, stop.debounce, config.period, accel_max, jerk)
    return run.result(expected, joint, d_unit, v, backed)


__all__ = [
    "DEFAULT_DEBOUNCE",
    "DEFAULT_SENSOR_LATENCY",
    "GuardedMoveConfig",
    "GuardedMoveResult",
    "MoveEnd",
    "STIFFNESS_BUDGET",
    "SlowDown",
    "StopCondition",
    "TracePoint",
    "bounded_speed",
    "braking_distance",
    "guarded_move",
]
