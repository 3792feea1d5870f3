"""The wrench Kalman filter (:class:`WrenchKalmanFilter`) and its settings (:class:`KalmanConfig`).

A :class:`robot_io.wrench.WrenchStage`: ``update(estimate)`` takes a new measurement and returns
the filtered estimate with the input's ``t``, ``seq`` and ``frame``, ``raw`` = the input's
wrench, and the wrench block of the state covariance; ``reset()`` forgets everything.

:class:`WrenchKalmanFilter`
    One Kalman filter (filterpy's ``predict`` / ``update``) over all six axes (not six small ones, so that a
    full, correlated 6x6 measurement covariance R, e.g. a checkpoint's validation residual
    covariance, is used as it is and the outlier gate is one 6-dof test). The per-axis models
    are block-diagonal in F and Q. Three models (``KalmanConfig.model``):

    - ``"switching"`` (default): an interacting multiple model (IMM) filter of two Kalman
      filters over the same state ``[w (6), dw/dt (6)]``: a *hold* mode (random walk at
      ``hold_bandwidth_hz``, 0.3 Hz, rate held at zero) and a *move* mode (constant velocity at
      ``bandwidth_hz``, 10 Hz). A contact force mostly holds still and now and then changes
      quickly (touch, press, release); one fixed bandwidth must either smooth the holds little
      or lag the changes, while the IMM weights the two models by how well each has predicted
      the recent measurements. Each step mixes the two states by the probability of a mode
      switch within ``dt`` (``switch_rate_hz``, 1 per s), predicts both, updates both with the
      measurement, and re-weights the modes by their Gaussian innovation likelihoods; the
      output is the mixture's mean and covariance. Mode probabilities are shared by the six
      axes (the gripper as a whole is at rest or moving). The price: a change of about the
      noise level (a step of 1-2 N on Fz) looks like noise to the hold mode and is followed at
      its pace (time constant ``1 / (2 pi hold_bandwidth_hz)``, 0.53 s) until the evidence
      moves the filter to the move mode; a touch or a press switches within a few frames.
      ``benchmarks/bench_filter.py`` compares it with the single models and the baselines on
      simulated presses, including the delay a 3 N guarded move would see at each touch.
    - ``"constant_velocity"``: state ``[w (6), dw/dt (6)]``, white-noise acceleration; 12 states.
    - ``"random_walk"``: state ``w (6)``, white-noise rate; 6 states.

    The wrench block of the state always comes first, so ``P[:6, :6]`` is the wrench covariance.

Bandwidth -> process noise (``KalmanConfig.bandwidth_hz`` = f_c, ``omega_c = 2 pi f_c``):
    The process noise is a continuous-time white-noise spectral density ``q_c`` per axis,
    discretized for each actual time step ``dt`` (taken from the frame timestamps). A sample
    of variance ``r_i`` (axis i of R's diagonal) every nominal interval ``dt_n = 1 / rate_hz``
    is equivalent to continuous measurement noise of spectral density ``r_i dt_n``; the
    steady-state continuous (Kalman-Bucy) filter then has a closed-form frequency response:

    - random walk: ``q_c = omega_c^2 r_i dt_n`` and ``Q(dt) = q_c dt``. The steady-state filter
      is the first-order low-pass ``omega_c / (s + omega_c)``: -3 dB at f_c, DC group delay
      ``1 / omega_c`` (33 ms at 4.8 Hz).
    - constant velocity: ``q_c = omega_0^4 r_i dt_n`` with ``omega_0 = omega_c / sqrt(2 + sqrt 5)``
      and ``Q(dt) = q_c [[dt^3/3, dt^2/2], [dt^2/2, dt]]``. The steady-state filter is
      ``(sqrt2 omega_0 s + omega_0^2) / (s^2 + sqrt2 omega_0 s + omega_0^2)``, whose -3 dB
      frequency is ``sqrt(2 + sqrt 5) omega_0 = omega_c``; it peaks at about +2 dB below f_c and
      has zero group delay at DC (it follows a ramp without lag).

    Because ``q_c`` scales with ``r_i``, the bandwidth does not depend on R. At 30 Hz the
    discrete steady-state filters' measured -3 dB points stay within about 10 % of f_c up to
    5 Hz (CV slightly below, RW slightly above); ``tests/test_filtering.py`` checks this.

Outlier gate:
    Before each measurement update the innovation ``y = z - H x-`` and its covariance
    ``S = H P- H^T + R`` (of the move mode for ``"switching"``: the gate rejects only what even
    the fast model cannot explain) give the squared Mahalanobis distance ``d2 = y^T S^-1 y``. If ``d2``
    exceeds ``chi2.ppf(gate_probability, 6)`` (22.46 at the default 0.999) the measurement is
    not used: the filter only predicts to its time, :attr:`WrenchKalmanFilter.gated_count` and
    :attr:`WrenchKalmanFilter.consecutive_gated` grow, and the returned estimate is the
    prediction (``raw`` still the input). After ``max_gated`` consecutive gated measurements
    (default 1), the next one that also fails the gate re-initializes the filter on it (a real
    step is not an outlier forever); :attr:`WrenchKalmanFilter.reinit_count` counts those. The
    default drops a single wild frame and follows a step from its second frame: a touch can
    change the force by many times the measurement noise within one frame, and the more accurate
    the source (a trained VFTS-Net's residual is a fraction of a newton), the more real touches
    fail the gate. A wait of five frames (0.17 s) hides a 2 N contact from the controller and
    from the effort cross-check, which then stops the skill. An accepted measurement resets the
    consecutive count. ``gate_probability=None`` disables the gate.

Gaps:
    :meth:`WrenchKalmanFilter.predict` advances to a time without a measurement; an
    :meth:`~WrenchKalmanFilter.update` after dropped frames predicts across the whole gap in one
    step of that ``dt``, so the covariance grows with the gap. A gap longer than ``max_gap``
    (default 0.5 s) re-initializes on the measurement instead of extrapolating a stale rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.stats
from filterpy.kalman import predict as kf_predict
from filterpy.kalman import update as kf_update

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.config import ConfigBase, check_fields
from robot_io.wrench import WrenchEstimate
from robot_io.wrench.error_figures import default_error_std

from ._checks import check_estimate, positive

__all__ = ["DEFAULT_MEASUREMENT_STD", "KalmanConfig", "WrenchKalmanFilter"]

#: Per-axis measurement error std, ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m): the simulated sensor's
#: default (:func:`robot_io.default_error_std`: the paper's per-axis test-set RMSE, tendon
#: gripper, whose RMS over the axes is the paper's RMSE_F 1.688 N, RMSE_T 0.185 N·m).
DEFAULT_MEASUREMENT_STD: tuple[float, ...] = default_error_std("tendon")

_MODELS = ("switching", "constant_velocity", "random_walk")
#: sqrt(2 + sqrt 5): -3 dB frequency of the steady-state CV filter over its natural frequency.
_CV_CUTOFF_RATIO = math.sqrt(2.0 + math.sqrt(5.0))


@dataclass(frozen=True)
class KalmanConfig(ConfigBase):
    """Settings of :class:`WrenchKalmanFilter`.

    Attributes:
        model: ``"switching"`` (default: an interacting multiple model filter that switches
            between a hold mode and a move mode), ``"constant_velocity"`` (wrench and rate,
            white-noise acceleration) or ``"random_walk"``.
        bandwidth_hz: -3 dB frequency of the steady-state filter at ``rate_hz`` (Hz), > 0; sets
            the process noise (see the module docstring for the mapping). For ``"switching"``
            this is the move mode's (a constant-velocity model).
        hold_bandwidth_hz: the switching model's hold mode, a random walk with this -3 dB
            frequency (Hz), below ``bandwidth_hz``.
        switch_rate_hz: the switching model's expected number of mode switches per second
            (1/s); over a step ``dt`` a switch has probability ``1 - exp(-switch_rate_hz dt)``.
        rate_hz: nominal measurement rate (Hz) that the measurement noise refers to; the actual
            time steps come from the timestamps.
        measurement_cov: 6x6 measurement covariance R (N², N·m², mixed), symmetric positive
            definite, e.g. a checkpoint's validation residual covariance; None = the diagonal
            of :data:`DEFAULT_MEASUREMENT_STD` squared.
        gate_probability: probability of the chi-square (6 dof) gate on the innovation's squared
            Mahalanobis distance, in (0, 1); None disables gating.
        max_gated: consecutive gated measurements after which the next out-of-gate one
            re-initializes the filter, an int >= 0 (1: one wild frame is dropped, a step is
            followed from its second frame).
        max_gap: a time step longer than this (s) re-initializes on the measurement.
        initial_rate_std: std of the wrench rate at (re-)initialization, per axis, as a multiple
            of ``omega_c sqrt(r_i)`` (CV model only; N/s, N·m/s after scaling).

    Why the defaults (figures: ``benchmarks/bench_filter.py --seeds 2``, RMSE F Euclidean):

    - ``model`` ``"switching"``: 1.981 N against 2.933 N raw, where the constant-velocity model
      alone at 6 Hz reaches 2.545 N and both baselines at the same lag more than 2.4 N.
    - ``bandwidth_hz`` 10 Hz: the move mode follows a touch (ramp lag 19.5 ms, within a frame).
      The benchmark's sweep reads slightly better at 6 Hz (1.944 N, ramp lag 9.5 ms, touch delay
      96 against 106 ms); 10 Hz is the setting docs/benchmarks.md's filtered figures are measured at.
    - ``hold_bandwidth_hz`` 0.3 Hz: lower smooths a hold a little more (1.968 N at 0.1 Hz) but
      follows a noise-sized change more slowly (time constant 1.6 s at 0.1 Hz, 0.53 s here).
    - ``switch_rate_hz`` 1 per s: the sweep's best (1.994 N at 0.3 per s, 1.997 N at 3 per s).
    - ``rate_hz``: the camera's rate (:data:`robot_io.specs.CAMERA_RATE_HZ`), at which the
      estimates and their measurement noise come.
    - ``gate_probability`` 0.999: a good measurement is gated once in a thousand frames (about
      33 s at 30 Hz) if the noise model holds; ``max_gated`` 1: see the module docstring.
    - ``max_gap`` 0.5 s: more than twice the monitor's ``SafetyConfig.stale_timeout`` (0.19 s),
      so a stream the controllers still act on is never restarted; past it the rate in the
      state is too old to extrapolate.
    - ``initial_rate_std`` 1: the rate's spread at a start is the one the bandwidth lets
      through; the benchmark's figures are the same from 0.5 to 2.
    """

    model: str = "switching"
    bandwidth_hz: float = 10.0
    hold_bandwidth_hz: float = 0.3
    switch_rate_hz: float = 1.0
    rate_hz: float = CAMERA_RATE_HZ
    measurement_cov: np.ndarray | None = None
    gate_probability: float | None = 0.999
    max_gated: int = 1
    max_gap: float = 0.5
    initial_rate_std: float = 1.0

    def __post_init__(self) -> None:
        check_fields(self)
        if self.model not in _MODELS:
            raise ValueError(f"KalmanConfig.model must be one of {_MODELS}, got {self.model!r}")
        object.__setattr__(self, "bandwidth_hz", positive("KalmanConfig.bandwidth_hz", self.bandwidth_hz))
        object.__setattr__(self, "rate_hz", positive("KalmanConfig.rate_hz", self.rate_hz))
        object.__setattr__(self, "max_gap", positive("KalmanConfig.max_gap", self.max_gap))
        object.__setattr__(self, "initial_rate_std", positive("KalmanConfig.initial_rate_std", self.initial_rate_std))
        object.__setattr__(self, "hold_bandwidth_hz", positive("KalmanConfig.hold_bandwidth_hz", self.hold_bandwidth_hz))
        object.__setattr__(self, "switch_rate_hz", positive("KalmanConfig.switch_rate_hz", self.switch_rate_hz))
        if self.model == "switching" and self.hold_bandwidth_hz >= self.bandwidth_hz:
            raise ValueError(
                f"KalmanConfig.hold_bandwidth_hz ({self.hold_bandwidth_hz} Hz) must be below bandwidth_hz "
                f"({self.bandwidth_hz} Hz): the hold mode is the slow one"
            )
        if self.measurement_cov is None:
            cov = np.diag(np.square(DEFAULT_MEASUREMENT_STD))
        else:
            cov = np.array(self.measurement_cov, dtype=np.float64)
            if cov.shape != (6, 6) or not np.all(np.isfinite(cov)):
                raise ValueError(f"KalmanConfig.measurement_cov must be a finite 6x6 matrix, got shape {cov.shape}")
            if not np.allclose(cov, cov.T, rtol=1e-9, atol=1e-12):
                raise ValueError("KalmanConfig.measurement_cov must be symmetric")
            cov = 0.5 * (cov + cov.T)
            if np.linalg.eigvalsh(cov).min() <= 0.0:
                raise ValueError("KalmanConfig.measurement_cov must be positive definite")
        cov.setflags(write=False)
        object.__setattr__(self, "measurement_cov", cov)
        if self.gate_probability is not None:
            p = float(self.gate_probability)
            if not 0.0 < p < 1.0:
                raise ValueError(f"KalmanConfig.gate_probability must be in (0, 1) or None, got {self.gate_probability!r}")
            object.__setattr__(self, "gate_probability", p)
        if self.max_gated < 0:
            raise ValueError(f"KalmanConfig.max_gated must be an int >= 0, got {self.max_gated!r}")

    @property
    def gate_threshold(self) -> float:
        """Squared Mahalanobis distance above which a measurement is gated (inf without a gate)."""
        if self.gate_probability is None:
            return math.inf
        return float(scipy.stats.chi2.ppf(self.gate_probability, 6))

    @property
    def process_noise_density(self) -> np.ndarray:
        """Per-axis continuous white-noise spectral density q_c of the main model at
        ``bandwidth_hz`` (units²/s for the random walk's rate, units²/s³ for the acceleration of
        the CV model, which is also the switching model's move mode); see the module docstring."""
        r = np.diag(self.measurement_cov)
        wc = 2.0 * math.pi * self.bandwidth_hz
        dt_n = 1.0 / self.rate_hz
        if self.model == "random_walk":
            return wc**2 * r * dt_n
        w0 = wc / _CV_CUTOFF_RATIO
        return w0**4 * r * dt_n

    @property
    def hold_process_noise_density(self) -> np.ndarray:
        """q_c (units²/s) of the switching model's hold mode: a random walk at ``hold_bandwidth_hz``."""
        wc = 2.0 * math.pi * self.hold_bandwidth_hz
        return wc**2 * np.diag(self.measurement_cov) / self.rate_hz


class _Mode:
    """One model of the filter bank: its state ``x``, covariance ``P``, kind and noise density."""

    __slots__ = ("kind", "x", "P", "qc", "_dt", "_FQ")

    def __init__(self, kind: str, n: int, qc: np.ndarray) -> None:
        self.kind, self.qc = kind, qc
        self.x, self.P = np.zeros(n), np.eye(n)
        self._dt: float | None = None
        self._FQ: tuple[np.ndarray, np.ndarray] | None = None

    def transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """F and Q for a step of ``dt`` s, reused while ``dt`` repeats to the nanosecond (the
        frame period; timestamps like ``k / 30`` differ from it by float rounding only)."""
        if self._dt is None or abs(dt - self._dt) > 1e-9:
            self._FQ, self._dt = _transition(self.kind, self.qc, dt), dt
        return self._FQ  # type: ignore[return-value]


def _transition(kind: str, qc: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """F and Q of one model for a step of ``dt`` s (block-diagonal per axis; states [w, dw])."""
    i6, z6 = np.eye(6), np.zeros((6, 6))
    if kind == "random_walk":
        return i6, np.diag(qc * dt)
    if kind == "hold":  # the random walk inside the 12-state bank: the rate is zero
        return np.block([[i6, z6], [z6, z6]]), np.block([[np.diag(qc * dt), z6], [z6, z6]])
    F = np.block([[i6, dt * i6], [z6, i6]])
    Q = np.block([
        [np.diag(qc * dt**3 / 3.0), np.diag(qc * dt**2 / 2.0)],
        [np.diag(qc * dt**2 / 2.0), np.diag(qc * dt)],
    ])
    return F, Q


_LOG_2PI_6 = 6.0 * math.log(2.0 * math.pi)


class WrenchKalmanFilter:
    """Kalman filter of a 6-axis wrench stream (see the module docstring for the models).

    The attributes below are read-only and count since construction or :meth:`reset`.

    Args:
        config: model, bandwidth, measurement covariance, gate.

    Attributes:
        gated_count: measurements rejected by the gate.
        consecutive_gated: current run of gated measurements.
        reinit_count: re-initializations after a sustained out-of-gate run or a long gap.
        last_mahalanobis2: squared Mahalanobis distance of the last measurement's innovation
            (NaN at an initialization).
    """

    def __init__(self, config: KalmanConfig = KalmanConfig()) -> None:
        if not isinstance(config, KalmanConfig):
            raise TypeError(f"config must be a KalmanConfig, got {type(config).__name__}")
        self.config = config
        self._n = 6 if config.model == "random_walk" else 12
        self._R = np.array(config.measurement_cov)
        self._qc = config.process_noise_density
        self._threshold = config.gate_threshold
        self._H = np.hstack([np.eye(6), np.zeros((6, 6))]) if self._n == 12 else np.eye(6)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the state and the counters; the next update initializes on its measurement."""
        cfg = self.config
        if cfg.model == "switching":
            # the widest model last: the gate tests the innovation against it
            self._modes = [_Mode("hold", 12, cfg.hold_process_noise_density), _Mode("constant_velocity", 12, self._qc)]
        else:
            self._modes = [_Mode(cfg.model, self._n, self._qc)]
        self._mu = np.full(len(self._modes), 1.0 / len(self._modes))
        self._t: float | None = None
        self._frame = "sensor"
        self._seq = 0
        self.gated_count = 0
        self.consecutive_gated = 0
        self.reinit_count = 0
        self.last_mahalanobis2 = math.nan

    @property
    def initialized(self) -> bool:
        """True once a measurement has been taken in."""
        return self._t is not None

    @property
    def t(self) -> float | None:
        """Time (s) the state refers to, None before the first measurement."""
        return self._t

    def _moments(self) -> tuple[np.ndarray, np.ndarray]:
        """State and covariance of the whole bank (the mode-probability-weighted mixture)."""
        if len(self._modes) == 1:
            return self._modes[0].x, self._modes[0].P
        (m0, m1), (w0, w1) = self._modes, self._mu
        x = w0 * m0.x + w1 * m1.x
        d0, d1 = m0.x - x, m1.x - x
        P = w0 * (m0.P + d0[:, None] * d0) + w1 * (m1.P + d1[:, None] * d1)
        return x, P

    @property
    def state(self) -> np.ndarray:
        """A copy of the state vector (``[w, dw/dt]`` for CV and switching, ``w`` for the random walk)."""
        return self._moments()[0].copy()

    @property
    def P(self) -> np.ndarray:
        """A copy of the full state covariance (of the mixture, for the switching model)."""
        return np.array(self._moments()[1], dtype=np.float64)

    @property
    def mode_probabilities(self) -> np.ndarray:
        """Probabilities of the models: ``[hold, move]`` for ``"switching"``, ``[1.0]`` otherwise."""
        return self._mu.copy()

    def transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """F and Q of the main model (CV, random walk, or the switching model's move mode) for ``dt`` s."""
        m = self._modes[-1]
        return _transition(m.kind, m.qc, float(dt))

    def _initialize(self, t: float, z: np.ndarray) -> None:
        for m in self._modes:
            x = np.zeros(self._n)
            x[:6] = z
            P = np.zeros((self._n, self._n))
            P[:6, :6] = self._R
            if m.kind == "constant_velocity":
                wc = 2.0 * math.pi * self.config.bandwidth_hz
                P[6:, 6:] = np.diag((self.config.initial_rate_std * wc) ** 2 * np.diag(self._R))
            m.x, m.P = x, P
        self._mu = np.full(len(self._modes), 1.0 / len(self._modes))
        self._t = t
        self.consecutive_gated = 0
        self.last_mahalanobis2 = math.nan

    def _mix(self, dt: float) -> None:
        """IMM interaction step: mode switching over ``dt`` s, each model restarts from its mixture."""
        p = -math.expm1(-self.config.switch_rate_hz * dt)  # probability of a switch within dt
        T = np.array([[1.0 - p, p], [p, 1.0 - p]])
        cbar = self._mu @ T
        omega = self._mu[:, None] * T / cbar[None, :]  # omega[i, j] = P(was i | is j)
        xs = [m.x for m in self._modes]
        Ps = [m.P for m in self._modes]
        for j, m in enumerate(self._modes):
            x = omega[0, j] * xs[0] + omega[1, j] * xs[1]
            d0, d1 = xs[0] - x, xs[1] - x
            m.x = x
            m.P = omega[0, j] * (Ps[0] + d0[:, None] * d0) + omega[1, j] * (Ps[1] + d1[:, None] * d1)
        self._mu = cbar

    def _advance(self, t: float) -> None:
        dt = t - self._t  # type: ignore[operator]
        if dt < 0.0:
            raise ValueError(f"time went backwards: {t} s after {self._t} s")
        if dt > 0.0:
            if len(self._modes) > 1:
                self._mix(dt)
            for m in self._modes:
                F, Q = m.transition(dt)
                m.x, m.P = kf_predict(m.x, m.P, F, Q)
        self._t = t

    def _output(self, t: float, frame: str, seq: int, raw: np.ndarray | None) -> WrenchEstimate:
        x, P = self._moments()
        P = P[:6, :6]
        return WrenchEstimate(
            t=t, wrench=x[:6].copy(), covariance=0.5 * (P + P.T), frame=frame, seq=seq, raw=raw,
        )

    # ------------------------------------------------------------------ API
    def predict(self, t: float) -> WrenchEstimate:
        """Advance the state to time ``t`` (s) without a measurement (e.g. a dropped frame).

        Returns the prediction with the last measurement's frame and ``seq`` and ``raw=None``;
        its covariance has grown by the process noise. Raises RuntimeError before the first
        measurement and ValueError when ``t`` is earlier than the state's time or not finite.
        """
        if self._t is None:
            raise RuntimeError("predict() before the first update(): the filter has no state")
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t}")
        self._advance(t)
        return self._output(t, self._frame, self._seq, None)

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """Take in one measurement; return the filtered estimate at its time.

        The step ``dt = estimate.t - t_prev`` comes from the timestamps (F and Q are recomputed
        for it); the measurement then passes the outlier gate or is skipped (see the module
        docstring). Raises ValueError for a NaN/inf wrench or time, a time earlier than the
        state's, or a frame different from the previous measurements'.
        """
        est = check_estimate(estimate)
        t = float(est.t)
        z = np.array(est.wrench, dtype=np.float64)
        if self._t is not None and est.frame != self._frame:
            raise ValueError(f"estimate in frame {est.frame!r}, the filter runs in {self._frame!r}; reset() first")
        self._frame, self._seq = est.frame, est.seq
        if self._t is None:
            self._initialize(t, z)
            return self._output(t, est.frame, est.seq, z)
        if t - self._t > self.config.max_gap:
            self.reinit_count += 1
            self._initialize(t, z)
            return self._output(t, est.frame, est.seq, z)
        self._advance(t)
        # the gate: the innovation against the widest model (the only one, or the move mode);
        # H = [I 0], so H x = x[:6] and H P H^T = P[:6, :6]
        R = self._R
        innovations = [(z - m.x[:6], m.P[:6, :6] + R) for m in self._modes]
        y, S = innovations[-1]
        L = np.linalg.cholesky(S)
        u = np.linalg.solve(L, y)
        d2 = float(u @ u)
        self.last_mahalanobis2 = d2
        if d2 > self._threshold:
            if self.consecutive_gated >= self.config.max_gated:
                self.reinit_count += 1
                self._initialize(t, z)
                self.last_mahalanobis2 = d2
            else:
                self.gated_count += 1
                self.consecutive_gated += 1
            return self._output(t, est.frame, est.seq, z)
        self.consecutive_gated = 0
        if len(self._modes) > 1:
            # re-weight the modes by the Gaussian likelihood of the innovation under each
            loglik = np.empty(len(self._modes))
            for i, (yi, Si) in enumerate(innovations):
                if i == len(self._modes) - 1:
                    Li, ui = L, u
                else:
                    Li = np.linalg.cholesky(Si)
                    ui = np.linalg.solve(Li, yi)
                loglik[i] = -0.5 * float(ui @ ui) - float(np.sum(np.log(np.diag(Li)))) - 0.5 * _LOG_2PI_6
            w = self._mu * np.exp(loglik - loglik.max())
            total = float(w.sum())
            if total > 0.0:  # 0 only if the likelier mode had probability 0 (two frames at one time)
                self._mu = w / total
        for m in self._modes:
            m.x, m.P = kf_update(m.x, m.P, z, R, self._H)
        return self._output(t, est.frame, est.seq, z)

    def __repr__(self) -> str:
        c = self.config
        return f"WrenchKalmanFilter(model={c.model!r}, bandwidth_hz={c.bandwidth_hz}, gated={self.gated_count})"
