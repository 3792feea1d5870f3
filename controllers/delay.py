"""The estimate's delay: measured, not assumed, and what it allows.

A camera's estimate reaches the controller one delay after its capture (exposure, transfer,
inference: 3-5 camera frames on a Stretch). That delay is not staleness: a stream that
delivers a new estimate every frame, each a steady 150 ms after its capture, is healthy. What
is a fault is a stream that stops (no new arrival for too long) or whose delay grows beyond
what was measured (:class:`~controllers.safety.SafetyMonitor` judges both).

- :class:`~robot_io.DelayStats` (re-exported here): the delay of a run of estimates (median,
  95th percentile, spread), measured at every tare from each estimate's ``arrived - t``.
- :func:`delay_limited_speed`: the fastest approach whose travel during the delay, at a
  contact stiffness, stays within a force budget; the guarded moves slow down to it.
- :func:`delay_gain_scale`: how much a force loop's gain must shrink at a longer delay to stay
  as far from oscillating as where it was tuned; the wiping law scales its gains by it.
"""

from __future__ import annotations

import math

from robot_io.util.validation import check_number
from robot_io.wrench import DelayStats

from .motion_profile import braking_distance


def stopping_travel(speed: float, reaction: float, max_accel: float, max_jerk: float) -> float:
    """Travel (m) from the moment a contact condition becomes true in the world to rest, moving
    at ``speed`` (m/s) for ``reaction`` s (the delay, the debounce and a control period) and
    then braking jerk-limited at ``max_accel`` (m/s²) and ``max_jerk`` (m/s³)."""
    return speed * reaction + braking_distance(speed, max_accel, max_jerk)


def delay_limited_speed(speed: float, reaction: float, stiffness: float, force_budget: float,
                        max_accel: float, max_jerk: float) -> float:
    """The fastest approach (m/s, at most ``speed``) whose travel after a touch, pressing into a
    contact of ``stiffness`` N/m, adds at most ``force_budget`` N before the robot is at rest.

    Why: a stop decision acts on an estimate one delay old, so after the force crosses its
    threshold in the world the gripper moves on for the delay, the debounce and a control
    period (``reaction``, s) before it even starts to brake (:func:`stopping_travel`); the
    force then rises by ``stiffness`` times that travel. Bounding it keeps the force after a
    touch under the limit at any latency, for any contact up to ``stiffness``.

    Args:
        speed: the speed wanted (m/s, > 0).
        reaction: time (s, >= 0) from the world changing until the robot starts to brake.
        stiffness: the stiffest contact to allow for (N/m, > 0): the surface in series with the
            soft gripper.
        force_budget: the force rise (N, > 0) the stop may add to the threshold's.
        max_accel: braking acceleration (m/s², > 0).
        max_jerk: braking jerk limit (m/s³, > 0).
    """
    speed = check_number("speed", speed, positive=True)
    reaction = check_number("reaction", reaction, nonneg=True)
    stiffness = check_number("stiffness", stiffness, positive=True)
    force_budget = check_number("force_budget", force_budget, positive=True)
    max_accel = check_number("max_accel", max_accel, positive=True)
    max_jerk = check_number("max_jerk", max_jerk, positive=True)
    room = force_budget / stiffness
    if stopping_travel(speed, reaction, max_accel, max_jerk) <= room:
        return speed
    lo, hi = 0.0, speed  # the travel grows with the speed: bisect to 0.1 % of the speed
    while hi - lo > 1e-3 * speed:
        mid = 0.5 * (lo + hi)
        if stopping_travel(mid, reaction, max_accel, max_jerk) <= room:
            lo = mid
        else:
            hi = mid
    return lo


def delay_gain_scale(delay: float, lag: float, period: float, tuned_delay: float) -> float:
    """How much to scale a force loop's gain (<= 1) so that it keeps the stability margin it has
    at ``tuned_delay`` when the estimate arrives ``delay`` s late.

    Why: a law that steps each control period by ``gain * (F - F_target)`` on a force measured
    ``D`` periods ago (the delay plus a filter's ``lag``, s) against a contact of stiffness
    ``k`` is stable while ``gain * k < 2 sin(pi / (2 (2 D + 1)))``; the bound falls about as
    ``1 / (2 D + 1)``. Scaling the gain by the ratio of the bounds at ``tuned_delay`` and at
    ``delay`` keeps a law tuned at the one as far from oscillating at the other. 1 at or below
    ``tuned_delay``.

    Args:
        delay: the estimate's delay (s, >= 0).
        lag: the filter's lag (s, >= 0: a first-order low-pass lags by its time constant).
        period: the control period (s, > 0).
        tuned_delay: the delay the gain was tuned at (s, >= 0).
    """
    delay = check_number("delay", delay, nonneg=True)
    lag = check_number("lag", lag, nonneg=True)
    period = check_number("period", period, positive=True)
    tuned_delay = check_number("tuned_delay", tuned_delay, nonneg=True)
    if delay <= tuned_delay:
        return 1.0

    def bound(d: float) -> float:
        cycles = (d + lag) / period
        return math.sin(math.pi / (2.0 * (2.0 * cycles + 1.0)))

    return bound(delay) / bound(tuned_delay)


__all__ = ["DelayStats", "delay_gain_scale", "delay_limited_speed", "stopping_travel"]
