"""Confirm a contact at rest: :func:`hold_still` stands still, skips the estimates right after a
stop, averages the later ones and says whether the mean reaches a force.

Why: a guarded move decides on a few frames, and neighbouring estimates err alike (the
estimate's error is correlated over about 0.2 s), so a run of noise can stop it in the air.
Standing still and looking again averages the frame-to-frame error down: a real contact keeps
its force, a run of noise averages toward zero. The estimates right after the stop still carry
the error that tripped it, so the first ``settle`` s are skipped.

Each caller keeps its own figures (what it averages, how long, the force to reach): the grasp
(:func:`skills.grasp_blanket`, :class:`skills.blanket.GraspConfig`) averages the base-frame
wrench and judges its vertical force; the wipe's approach (``WipingConfig.approach_confirm``)
averages its stop condition's pressing measure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from robot_io import StretchDriver, WrenchEstimate
from robot_io.util.validation import check_number

from .runtime import collect_at_rest


@dataclass(frozen=True)
class HeldStill:
    """What :func:`hold_still` measured.

    Attributes:
        count: how many new estimates were averaged.
        mean: the mean of their values (float array: 0-d for a number per estimate, else the
            values' shape), None when there were none.
        measure: what the mean was judged on (N), None when there were none.
        confirmed: whether ``measure`` reached the minimum (False without estimates).
    """

    count: int
    mean: np.ndarray | None
    measure: float | None
    confirmed: bool


def hold_still(
    robot: StretchDriver,
    cycle: Callable[[], tuple[WrenchEstimate | None, bool]],
    value: Callable[[WrenchEstimate], float | np.ndarray],
    *,
    settle: float,
    duration: float,
    minimum: float,
    measure: Callable[[np.ndarray], float] | None = None,
) -> HeldStill:
    """Stand still ``settle + duration`` s (driver time), average ``value`` of the new estimates
    captured after the first ``settle`` s, and confirm the contact when ``measure(mean)`` is at
    least ``minimum`` (N).

    Args:
        robot: the driver (its clock; nothing is commanded here: the caller has stopped it).
        cycle: one control cycle at rest: wait a period, read and check (a safety check may
            raise), return the newest estimate and whether it is new
            (:func:`controllers.runtime.collect_at_rest`).
        value: what to average of an estimate (a number or an array, e.g. its wrench).
        settle: time skipped after the stop (s, >= 0).
        duration: time averaged (s, >= 0).
        minimum: the least ``measure`` of the mean that confirms a contact (N).
        measure: the mean's force to judge (N); default the mean itself (a number per estimate).

    Returns:
        A :class:`HeldStill`. The mean is ``numpy.mean`` over the estimates in arrival order
        (axis 0: an array per estimate is summed estimate by estimate).

    Raises:
        ValueError: a negative or non-finite ``settle`` or ``duration``, a non-finite ``minimum``.
    """
    settle = check_number("settle", settle, nonneg=True)
    duration = check_number("duration", duration, nonneg=True)
    minimum = check_number("minimum", minimum)
    values = collect_at_rest(robot, settle, duration, cycle, value)
    if not values:
        return HeldStill(0, None, None, False)
    mean = np.mean(np.asarray(values, dtype=float), axis=0)
    judged = float(mean) if measure is None else float(measure(mean))
    return HeldStill(len(values), mean, judged, judged >= minimum)


__all__ = ["HeldStill", "hold_still"]
