"""The wrench estimate and what every stage of the estimate pipeline shares.

- :mod:`.estimate`: :class:`WrenchEstimate`, the ``read()`` contract (:class:`WrenchSource`),
  :class:`Tare` and the delay it measures (:class:`DelayStats`).
- :mod:`.tracker`: :class:`NewEstimates`, telling a new estimate from one read before.
- :mod:`.error_figures`: the paper's per-axis error figures, the default noise of the
  simulated sensor and of the Kalman filter's measurement.
"""

from .estimate import (WRENCH_AXES, DelayStats, InvalidWrenchError, Tare, WrenchEstimate, WrenchSource, as_wrench,
                       estimate_unchecked, replace_unchecked)
from .tracker import NewEstimates

__all__ = ["WRENCH_AXES", "DelayStats", "InvalidWrenchError", "NewEstimates", "Tare", "WrenchEstimate", "WrenchSource", "as_wrench",
           "estimate_unchecked", "replace_unchecked"]
