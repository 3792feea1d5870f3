"""The first-order low-pass every wrench stage shares: ``y_k = y_{k-1} + a_k (x_k - y_{k-1})``.

Its weight over a time step ``dt`` is ``a = 1 - exp(-dt / tau)`` (:func:`low_pass_weight`): the
exact discretization of ``tau dy/dt = x - y`` for an input held over the step, so an irregular
frame interval (a dropped frame, a late one) is stepped by its true length. The controllers'
force filter (:class:`controllers.low_pass.LowPass`) and the estimator's smoothing baseline
(:class:`estimator.deployment.filtering.ExponentialSmoother`) are both this law; they differ
only in what they filter (the force, the whole wrench with its covariance) and in how they
treat a time step that goes backwards.
"""

from __future__ import annotations

import math

import numpy as np


def low_pass_weight(dt: float, tau: float) -> float:
    """The weight ``a = 1 - exp(-dt / tau)`` of a new sample after ``dt`` s, for time constant
    ``tau`` (s, > 0): 0 for ``dt`` 0 (the same instant, no step), about ``dt / tau`` for a short
    step, toward 1 for a long one."""
    return 1.0 - math.exp(-dt / tau)


def low_pass_step(state: np.ndarray | None, x: np.ndarray, weight: float) -> np.ndarray:
    """One step, ``state + weight (x - state)`` (a new array); the first sample (``state``
    None) passes through as a copy of ``x``, so the filter starts on its first value without a
    transient from zero."""
    if state is None:
        return x.copy()
    return state + weight * (x - state)


__all__ = ["low_pass_step", "low_pass_weight"]
