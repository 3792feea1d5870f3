"""How fast a guarded move may go for the estimate's delay, and how far it goes after a touch.

- :data:`DEFAULT_SENSOR_LATENCY`: the delay the skills' speeds were chosen and measured at.
- :func:`bounded_speed`: the speed a move runs at with estimates a given delay late.
- :func:`expected_stopping_distance`: the nominal travel from the touch to rest.

Pure functions of their arguments; :func:`controllers.guarded.guarded_move` applies them.
"""

from __future__ import annotations

from .delay import delay_limited_speed
from .motion_profile import braking_distance
from .safety import SafetyConfig
from .stop_condition import StopCondition

#: The delay (s) between a capture and the moment its estimate is readable that the skills'
#: speeds were chosen and measured at: two frames of the 30 Hz gripper camera
#: (:data:`robot_io.specs.CAMERA_RATE_HZ`; 2/30 s to the millisecond), one of capture and one
#: of inference, as the paper's network ran at 25 frames/s on the robot's CPU. The delay on a
#: given robot is measured by ``vfts-camera-check --checkpoint`` (docs/hardware.md) and
#: at every tare; a longer one slows a guarded move so that it travels no farther before it
#: can react (:func:`bounded_speed`).
DEFAULT_SENSOR_LATENCY = 0.067

#: Share of the room between a stop's threshold and the force limit that the travel after a
#: touch may fill on the stiffest contact allowed for (``SafetyConfig.contact_stiffness``);
#: the rest is for the estimate's noise.
STIFFNESS_BUDGET = 0.8


def bounded_speed(speed: float, delay: float, stop: StopCondition, period: float, config: SafetyConfig,
                  accel: float, jerk: float) -> float:
    """The speed (units/s, at most ``speed``) a guarded move runs at with estimates ``delay`` s
    late: scaled so the travel during the reaction time (delay, ``stop.debounce`` periods and
    one more) is what it is at :data:`DEFAULT_SENSOR_LATENCY`, and with
    ``config.contact_stiffness`` no faster than :func:`~controllers.delay.delay_limited_speed`
    allows for :data:`STIFFNESS_BUDGET` of the room between the stop's force threshold and
    ``config.force_limit`` (N). ``period`` is the control period (s); ``accel`` and ``jerk``
    (units/s², units/s³) are the braking's."""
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


def expected_stopping_distance(speed: float, delay: float, debounce: int, period: float, accel: float,
                               jerk: float) -> float:
    """The distance (m or rad) a guarded move at ``speed`` (units/s, > 0) covers between the
    moment its condition becomes true in the world and rest, for a noiseless sensor::

        speed * (delay + debounce * period + period) + d_brake(speed)

    Up to one ``period`` (s) until the next capture, ``delay`` (s) until that estimate is
    readable, ``debounce - 1`` more periods until the last of the ``debounce`` estimates has
    been captured and up to one period until the loop reads it; ``d_brake`` is the jerk-limited
    braking distance at ``accel`` and ``jerk`` (units/s², units/s³;
    :func:`~controllers.motion_profile.braking_distance`)."""
    reaction = delay + debounce * period + period
    return speed * reaction + braking_distance(speed, accel, jerk)


__all__ = ["DEFAULT_SENSOR_LATENCY", "STIFFNESS_BUDGET", "bounded_speed", "expected_stopping_distance"]
