"""The wrench estimate and what every stage of the estimate pipeline shares.

- :mod:`.estimate`: :class:`WrenchEstimate`, the ``read()`` contract (:class:`WrenchSource`),
  :class:`Tare` and the delay it measures (:class:`DelayStats`).
- :mod:`.tracker`: :class:`NewEstimates`, telling a new estimate from one read before.
- :mod:`.stage`: :class:`WrenchStage`, the interface of every filter stage, and
  :class:`StageChain`, a source through its stages.
- :mod:`.low_pass`: the first-order low-pass law the force filter and the smoothing stage share.
- :mod:`.error_figures`: the paper's per-axis error figures, the default noise of the
  simulated sensor and of the Kalman filter's measurement.
"""

from .estimate import (WRENCH_AXES, DelayStats, InvalidWrenchError, Tare, WrenchEstimate, WrenchSource, as_wrench,
                       estimate_unchecked, replace_unchecked)
from .low_pass import low_pass_step, low_pass_weight
from .stage import StageChain, WrenchStage, check_stage, run_stages
from .tracker import NewEstimates

__all__ = ["WRENCH_AXES", "DelayStats", "InvalidWrenchError", "NewEstimates", "StageChain", "Tare", "WrenchEstimate",
           "WrenchSource", "WrenchStage", "as_wrench", "check_stage", "estimate_unchecked", "low_pass_step",
           "low_pass_weight", "replace_unchecked", "run_stages"]
