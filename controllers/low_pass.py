"""A first-order low-pass of the estimated force: the filter stage between a wrench source and
what a controller judges (:func:`~controllers.guarded.guarded_move`'s ``force_filter``, the
wiper's force and normal).

The law is :mod:`robot_io.wrench.low_pass`'s, the one the estimator's smoothing stage uses too;
this stage filters the force alone, since the controllers judge the force and its direction.
"""

from __future__ import annotations

import numpy as np

from robot_io import WrenchEstimate
from robot_io.util.validation import check_number
from robot_io.wrench import NewEstimates, low_pass_step, low_pass_weight, replace_unchecked


class LowPass:
    """First-order low-pass of the force of successive estimates, stepped over their capture
    times (``est.t``, s). The first estimate passes through; ``tau`` 0 passes every one. An
    estimate read again (the same ``seq``) does not step it, so a loop may hand it every read.

    Two ways to use it, on the same state: call it with an estimate for the filtered force (N,
    the estimate's frame; what ``guarded_move``'s ``force_filter`` takes), or use it as a
    :class:`robot_io.wrench.WrenchStage` (:meth:`update` / :meth:`reset`).

    A capture time earlier than the last one (a source that restarted its clock) steps by
    0 s rather than raising: a controller's filter must not stop the robot's loop, and the next
    step is measured from that time on.

    Args:
        tau: time constant (s, >= 0).
    """

    def __init__(self, tau: float) -> None:
        tau = check_number("LowPass.tau", tau)
        if tau < 0:
            raise ValueError(f"LowPass.tau must be >= 0 s, got {tau}")
        self.tau = tau
        #: the filtered force (N), None before the first estimate
        self.state: np.ndarray | None = None
        #: capture time (s) of the last estimate taken
        self.t = 0.0
        self._new = NewEstimates()

    def __call__(self, est: WrenchEstimate) -> np.ndarray:
        """Step the filter with ``est``'s force (if ``est`` is new); the filtered force (a copy, N)."""
        if self._new.take(est):
            if self.state is None or self.tau <= 0:
                self.state = est.force.copy()
            else:
                self.state = low_pass_step(self.state, est.force, low_pass_weight(max(est.t - self.t, 0.0), self.tau))
            self.t = est.t
        return self.state.copy()  # type: ignore[union-attr]

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """``estimate`` with its force low-passed (the torque, covariance and times as they are)."""
        force = self(estimate)
        return replace_unchecked(estimate, wrench=np.concatenate([force, estimate.wrench[3:]]))

    def reset(self) -> None:
        """Forget the filtered force: the next estimate passes through."""
        self.state = None
        self.t = 0.0
        self._new.reset()


__all__ = ["LowPass"]
