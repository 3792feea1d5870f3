"""A first-order low-pass of the estimated force: the filter stage between a wrench source and
what a controller judges (:func:`~controllers.guarded.guarded_move`'s ``force_filter``, the
wiper's force and normal)."""

from __future__ import annotations

import math

import numpy as np

from robot_io import WrenchEstimate
from robot_io.util.validation import check_number


def low_pass_step(state: np.ndarray | None, x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """One step of a first-order low-pass with time constant ``tau`` (s) over ``dt`` (s); the
    first value (``state`` None) or ``tau`` <= 0 passes ``x`` through."""
    if state is None or tau <= 0:
        return x.copy()
    return state + (1.0 - math.exp(-dt / tau)) * (x - state)


class LowPass:
    """First-order low-pass of the force of successive estimates, stepped over their capture
    times (``est.t``, s): call it with each new estimate, it returns the filtered force (N,
    the estimate's frame). The first estimate passes through; ``tau`` 0 passes every one.

    Args:
        tau: time constant (s, >= 0).
    """

    def __init__(self, tau: float) -> None:
        tau = check_number("LowPass.tau", tau)
        if tau < 0:
            raise ValueError(f"LowPass.tau must be >= 0 s, got {tau}")
        self.tau = tau
        self.state: np.ndarray | None = None
        self.t = 0.0

    def __call__(self, est: WrenchEstimate) -> np.ndarray:
        """Step the filter with ``est``'s force; the filtered force (a copy, N)."""
        self.state = low_pass_step(self.state, est.force, max(est.t - self.t, 0.0), self.tau)
        self.t = est.t
        return self.state.copy()


__all__ = ["LowPass", "low_pass_step"]
