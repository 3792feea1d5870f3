"""The two baselines the Kalman filter is measured against (``benchmarks/bench_filter.py``):
exponential smoothing (:class:`ExponentialSmoother`, the first-order low-pass of
:mod:`robot_io.wrench.low_pass`) and a streaming Butterworth low-pass (:class:`ButterworthFilter`).

Both are :class:`robot_io.wrench.WrenchStage` s, as the Kalman filter is: ``update(estimate)``
returns the filtered estimate with the input's ``t``, ``seq`` and ``frame``, ``raw`` = the
input's wrench, the input's covariance times the filter's white-noise gain, ``age`` 0 and not
stale (a consumer such as :class:`~estimator.deployment.filtering.FilteredSource` sets those
from the estimate it read); ``reset()`` forgets the state.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import scipy.signal

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.wrench import WrenchEstimate, low_pass_step, low_pass_weight

from ._checks import check_estimate, positive

__all__ = ["ButterworthFilter", "ExponentialSmoother"]


class ExponentialSmoother:
    """Exponential smoothing ``y_k = y_{k-1} + a (z_k - y_{k-1})`` of the whole wrench: a baseline.

    The first-order low-pass of :mod:`robot_io.wrench.low_pass`. Give exactly one of ``alpha``
    (fixed per-sample weight in (0, 1]) or ``time_constant`` (s, > 0; ``a = 1 - exp(-dt /
    time_constant)`` from each actual time step, so irregular sampling is handled). The first
    measurement initializes ``y``. A time step that goes backwards raises: a filter fed out of
    order is a bug upstream, which a baseline under measurement should show. The reported covariance is the input's
    times ``a / (2 - a)``, the variance reduction for white noise (an approximation: it ignores
    correlated error). Its DC group delay is ``(1 - a) / a`` samples (about ``time_constant``).
    """

    def __init__(self, alpha: float | None = None, time_constant: float | None = None) -> None:
        if (alpha is None) == (time_constant is None):
            raise ValueError("give exactly one of alpha or time_constant")
        if alpha is not None:
            a = float(alpha)
            if not 0.0 < a <= 1.0:
                raise ValueError(f"alpha must be in (0, 1], got {alpha!r}")
        self.alpha = None if alpha is None else float(alpha)
        self.time_constant = None if time_constant is None else positive("time_constant", time_constant)
        self.reset()

    def reset(self) -> None:
        """Forget the state."""
        self._y: np.ndarray | None = None
        self._t = math.nan

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """Take in one measurement; return the smoothed estimate (ValueError on NaN/backwards time)."""
        est = check_estimate(estimate)
        z = np.array(est.wrench, dtype=np.float64)
        t = float(est.t)
        if self._y is None:
            a = 1.0  # the first measurement passes through
        else:
            dt = t - self._t
            if dt < 0.0:
                raise ValueError(f"time went backwards: {t} s after {self._t} s")
            a = self.alpha if self.alpha is not None else low_pass_weight(dt, self.time_constant)  # type: ignore[arg-type]
        self._y = low_pass_step(self._y, z, a)
        self._t = t
        gain = a / (2.0 - a)
        return replace(est, wrench=self._y.copy(), covariance=np.asarray(est.covariance) * gain, raw=z, age=0.0, stale=False)


class ButterworthFilter:
    """Streaming Butterworth low-pass: a baseline.

    ``scipy.signal.butter(order, cutoff_hz, fs=fs, output="sos")`` applied with ``sosfilt``
    one sample at a time, carrying the filter state ``zi`` between calls. The first measurement
    sets the state to the steady state for that value (no start-up transient). It assumes
    uniform sampling at ``fs``: timestamps are not used, a dropped frame simply shortens the
    sequence. The reported covariance is the input's times the white-noise gain ``sum h_k²``.

    Defaults: ``fs`` the camera's rate (:data:`robot_io.specs.CAMERA_RATE_HZ`, 30 Hz), the rate
    the estimates come at; ``order`` 2, the order the benchmark compares (a first order is
    close to the exponential smoother, the other baseline); ``cutoff_hz`` 5 Hz, a third of the
    15 Hz Nyquist limit: a moderate valid value, since ``benchmarks/bench_filter.py`` sets the
    cutoff of each comparison itself (to match the Kalman filter's lag).
    """

    def __init__(self, order: int = 2, cutoff_hz: float = 5.0, fs: float = CAMERA_RATE_HZ) -> None:
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
            raise ValueError(f"order must be an int >= 1, got {order!r}")
        self.fs = positive("fs", fs)
        self.cutoff_hz = positive("cutoff_hz", cutoff_hz)
        if self.cutoff_hz >= self.fs / 2.0:
            raise ValueError(f"cutoff_hz must be below the Nyquist frequency {self.fs / 2} Hz, got {cutoff_hz}")
        self.order = int(order)
        self.sos = scipy.signal.butter(self.order, self.cutoff_hz, btype="low", fs=self.fs, output="sos")
        self._zi0 = scipy.signal.sosfilt_zi(self.sos)  # (n_sections, 2), steady state for input 1
        impulse = np.zeros(2048)
        impulse[0] = 1.0
        self.noise_gain = float(np.sum(scipy.signal.sosfilt(self.sos, impulse) ** 2))
        self.reset()

    def reset(self) -> None:
        """Forget the state."""
        self._zi: np.ndarray | None = None

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """Take in one measurement; return the filtered estimate (ValueError on NaN)."""
        est = check_estimate(estimate)
        z = np.array(est.wrench, dtype=np.float64)
        if self._zi is None:
            self._zi = self._zi0[:, None, :] * z[None, :, None]  # (n_sections, 6, 2)
        y, self._zi = scipy.signal.sosfilt(self.sos, z[:, None], axis=-1, zi=self._zi)
        return replace(est, wrench=y[:, 0].copy(), covariance=np.asarray(est.covariance) * self.noise_gain, raw=z, age=0.0, stale=False)
