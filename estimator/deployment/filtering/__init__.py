"""Streaming filters for 6-axis wrench estimates, each a :class:`robot_io.wrench.WrenchStage`
(``update(estimate) -> estimate``, ``reset()``), and a source through one of them:

- :mod:`.kalman`: the wrench Kalman filter (:class:`WrenchKalmanFilter`, :class:`KalmanConfig`);
- :mod:`.baselines`: exponential smoothing (:class:`ExponentialSmoother`) and a Butterworth
  low-pass (:class:`ButterworthFilter`), the baselines it is measured against;
- :mod:`.source`: :class:`FilteredSource`, a wrench source through one filter.
"""

from .baselines import ButterworthFilter, ExponentialSmoother
from .kalman import DEFAULT_MEASUREMENT_STD, KalmanConfig, WrenchKalmanFilter
from .source import FilteredSource

__all__ = [
    "DEFAULT_MEASUREMENT_STD",
    "ButterworthFilter",
    "ExponentialSmoother",
    "FilteredSource",
    "KalmanConfig",
    "WrenchKalmanFilter",
]
