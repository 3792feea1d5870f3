"""A simulated wrench sensor whose errors look like those of the visual force/torque estimator.

In simulation, :class:`SimulatedWrenchSensor` stands in for VFTS-Net (a ResNet-18 reading the
eye-in-hand camera at 30 Hz). The simulator feeds it the *true* wrench in the sensor frame every
physics step (:meth:`SimulatedWrenchSensor.update`); the sensor samples it at the camera rate,
adds an error with the statistics of the network's test-set error, delays it by the inference
latency, sometimes loses a frame, and hands it out through the same ``read()`` contract as the
real estimator (see :mod:`robot_io.wrench`). A skill therefore cannot tell whether it runs on the
simulated sensor or on the network.

Error model, per axis ``i`` of ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (all terms multiplied by
``noise_scale``)::

    error_i(t_k) = white_i(t_k) + ar_i(t_k) + bias_i(t_k)
    white_i ~ N(0, std_i² (1 - correlated_fraction))            independent per frame
    ar_i(t_k) = a ar_i(t_{k-1}) + sqrt(1 - a²) sigma_c,i n_k      a = exp(-(t_k - t_{k-1}) / correlation_time)
    sigma_c,i = std_i sqrt(correlated_fraction)                   (stationary std; the state starts stationary)
    bias_i(t_k) = bias_i(t_{k-1}) + drift sqrt(t_k - t_{k-1}) n'_k   bias starts at 0

so that, without drift, the per-axis error RMS is ``std_i`` and its lag-1 autocorrelation at a
capture interval ``dt`` is ``correlated_fraction * exp(-dt / correlation_time)``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from robot_io.wrench.error_figures import DEFAULT_ERROR_FRACTION, PAPER_AXIS_RMSE, default_error_std, paper_error_std
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_seed
from ..specs import CAMERA_RATE_HZ
from ..wrench import WrenchEstimate, as_wrench, estimate_unchecked

__all__ = [
    "DEFAULT_ERROR_FRACTION",
    "PAPER_AXIS_RMSE",
    "SimSensorConfig",
    "SimulatedWrenchSensor",
    "default_error_std",
    "paper_error_std",
]

#: Tolerance (s) when comparing a time with a capture or delivery time, so that times computed
#: as ``k / rate_hz`` by a caller match the sensor's own schedule despite float rounding.
_TIME_EPS = 1e-9

#: Added to the covariance diagonal so that it is never singular, also when noiseless (N², N²m²).
_COV_FLOOR = 1e-9


def _nonneg_floats(field_name: str, values: tuple[float, ...], unit: str) -> tuple[float, ...]:
    """``values`` (already type-checked) as floats, or raise ValueError naming the negative one."""
    for i, x in enumerate(values):
        if x < 0.0:
            raise ValueError(f"SimSensorConfig.{field_name}[{i}] must be >= 0 {unit}, got {x}")
    return tuple(float(x) for x in values)


@dataclass(frozen=True)
class SimSensorConfig(ConfigBase):
    """Rate, error statistics, latency and failure modes of :class:`SimulatedWrenchSensor`.

    Why these defaults: ``force_std`` and ``torque_std`` are the paper's per-axis test-set RMSE
    of VFTS-Net on the tendon-actuated gripper (Fx 1.221, Fy 0.940, Fz 2.484 N; Tx 0.134,
    Ty 0.289, Tz 0.040 N·m: :data:`PAPER_AXIS_RMSE`, times :data:`DEFAULT_ERROR_FRACTION` = 1),
    whose RMS over the axes is the paper's Table I RMSE_F = 1.688 N and RMSE_T = 0.185 N·m
    (the Euclidean RMSE is sqrt(3) larger); :meth:`for_gripper` gives the pneumatic
    gripper's. ``noise_scale`` 0.577 (1/sqrt(3)) gives a Euclidean RMSE of 1.688 N, for a
    reader who takes Table I's RMSE_F as the norm of the force error. Consecutive frames of a video
    look alike, so the network's errors are correlated in time: half of the error variance is an
    AR(1) process with a 0.2 s time constant. The network ran at 25 fps on the robot's CPU, so
    an estimate arrives about one inference after its frame: two frames at 30 Hz ≈ 67 ms.

    Attributes:
        rate_hz: camera frame rate (Hz), > 0.
        noise_scale: multiplies every error term (white, correlated, drift); 0 = noiseless, >= 0.
        force_std: per-axis total error std of Fx, Fy, Fz (N), >= 0.
        torque_std: per-axis total error std of Tx, Ty, Tz (N·m), >= 0.
        correlated_fraction: share of the error *variance* that is the AR(1) part, in [0, 1].
        correlation_time: time constant of the AR(1) part (s), > 0.
        latency_frames: an estimate becomes readable ``latency_frames / rate_hz`` s after its
            capture; an int >= 0.
        bias_drift: random-walk std per sqrt(s) of the bias: (force N/√s, torque N·m/√s), >= 0.
        drop_probability: probability that a captured frame never arrives, in [0, 1].
        stale_after: the newest estimate is reported ``stale`` once nothing new has arrived for
            this long (s since its arrival; a steady latency is not staleness), > 0.
    """

    rate_hz: float = CAMERA_RATE_HZ
    noise_scale: float = 1.0
    force_std: tuple[float, float, float] = default_error_std("tendon")[:3]  # type: ignore[assignment]
    torque_std: tuple[float, float, float] = default_error_std("tendon")[3:]  # type: ignore[assignment]
    correlated_fraction: float = 0.5
    correlation_time: float = 0.2
    latency_frames: int = 2
    bias_drift: tuple[float, float] = (0.02, 0.002)
    drop_probability: float = 0.02
    stale_after: float = 0.2

    def __post_init__(self) -> None:
        """Validate every field; raise ValueError naming the bad one."""
        check_fields(self)
        rate = float(self.rate_hz)
        if rate <= 0.0:
            raise ValueError(f"SimSensorConfig.rate_hz must be > 0 Hz, got {rate}")
        scale = float(self.noise_scale)
        if scale < 0.0:
            raise ValueError(f"SimSensorConfig.noise_scale must be >= 0, got {scale}")
        force_std = _nonneg_floats("force_std", self.force_std, "N")
        torque_std = _nonneg_floats("torque_std", self.torque_std, "N·m")
        frac = float(self.correlated_fraction)
        if not 0.0 <= frac <= 1.0:
            raise ValueError(f"SimSensorConfig.correlated_fraction must be in [0, 1], got {frac}")
        tau = float(self.correlation_time)
        if tau <= 0.0:
            raise ValueError(f"SimSensorConfig.correlation_time must be > 0 s, got {tau}")
        lat = self.latency_frames
        if lat < 0:
            raise ValueError(f"SimSensorConfig.latency_frames must be >= 0, got {lat}")
        drift = _nonneg_floats("bias_drift", self.bias_drift, "per sqrt(s)")
        drop = float(self.drop_probability)
        if not 0.0 <= drop <= 1.0:
            raise ValueError(f"SimSensorConfig.drop_probability must be in [0, 1], got {drop}")
        stale = float(self.stale_after)
        if stale <= 0.0:
            raise ValueError(f"SimSensorConfig.stale_after must be > 0 s, got {stale}")
        for name, value in (
            ("rate_hz", rate),
            ("noise_scale", scale),
            ("force_std", force_std),
            ("torque_std", torque_std),
            ("correlated_fraction", frac),
            ("correlation_time", tau),
            ("latency_frames", int(lat)),
            ("bias_drift", drift),
            ("drop_probability", drop),
            ("stale_after", stale),
        ):
            object.__setattr__(self, name, value)

    @classmethod
    def for_gripper(cls, gripper: str, **changes: object) -> SimSensorConfig:
        """The default config with ``gripper``'s error (``"tendon"`` or ``"pneumatic"``:
        :func:`default_error_std`, the same fraction of the paper's per-axis error), other
        fields changed by ``changes``."""
        std = default_error_std(gripper)
        return cls(**{"force_std": tuple(std[:3]), "torque_std": tuple(std[3:]), **changes})  # type: ignore[arg-type]

    @classmethod
    def noiseless(cls, rate_hz: float = CAMERA_RATE_HZ, stale_after: float = 0.2) -> SimSensorConfig:
        """A config that reports the exact truth at each capture time.

        Every error term is zero (stds, drift, ``noise_scale``), latency is 0 frames and no
        frame is dropped. ``rate_hz`` (Hz) and ``stale_after`` (s) are kept configurable.
        """
        return cls(
            rate_hz=rate_hz,
            noise_scale=0.0,
            force_std=(0.0, 0.0, 0.0),
            torque_std=(0.0, 0.0, 0.0),
            correlated_fraction=0.0,
            latency_frames=0,
            bias_drift=(0.0, 0.0),
            drop_probability=0.0,
            stale_after=stale_after,
        )

    def scaled(self, noise_scale: float) -> SimSensorConfig:
        """A copy with ``noise_scale`` *set* to the given value (dimensionless, >= 0).

        It replaces the current ``noise_scale``; it does not multiply it.
        """
        return replace(self, noise_scale=noise_scale)

    @property
    def std(self) -> np.ndarray:
        """Per-axis total error std, ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m), ``noise_scale`` applied."""
        return np.array(self.force_std + self.torque_std, dtype=np.float64) * self.noise_scale

    @property
    def latency(self) -> float:
        """Delay between a capture and the moment its estimate becomes readable (s)."""
        return self.latency_frames / self.rate_hz


class SimulatedWrenchSensor:
    """A wrench source with VFTS-like error, sampled at the camera rate from the simulator's truth.

    The simulator calls :meth:`update` every physics step with the true wrench in the sensor
    frame; skills call :meth:`read` (the :class:`robot_io.wrench.WrenchSource` contract).

    - Captures: the first :meth:`update` captures; then one frame per ``1 / rate_hz`` on a fixed
      grid from that first time. A frame is taken at the first update at or after each grid time
      and is stamped with that update's time ``t`` (the time its truth was sampled), so with a
      physics step that does not divide the frame period, capture intervals jitter by up to one
      step around ``1 / rate_hz``. If one update jumps over several grid times it makes one
      capture only.
    - The error (see the module docstring) is drawn from ``np.random.default_rng`` streams
      spawned from ``seed``; the same seed and the same update() calls give the same readings.
      The error process runs on for dropped frames, as the network would err on them too.
    - ``seq`` numbers the delivered (not dropped) measurements 1, 2, 3, ...; dropped frames are
      counted in :attr:`stats`.
    - ``wrench`` and ``raw`` are both the noisy value: there is no filter in this source.
    - ``covariance`` is ``diag((noise_scale * std)²) + 1e-9 I``, the stationary per-axis variance
      of the white and AR(1) parts; the drifting bias is not in it (it is unbounded and meant to
      be removed by taring).
    - ``clock()`` must return the same time base that :meth:`update` is called with (s); it
      decides what is readable (capture time + latency) and the ``age`` of an estimate.

    Validation of the true wrench (:func:`robot_io.wrench.as_wrench`) happens when a frame is
    captured, so that an update with no capture due costs one float comparison.
    """

    def __init__(
        self,
        clock: Callable[[], float],
        config: SimSensorConfig = SimSensorConfig(),
        seed: int = 0,
    ) -> None:
        """Create the sensor.

        Args:
            clock: returns the current time (s) in the simulator's time base.
            config: rate, error statistics, latency and failures.
            seed: seed of the error and drop processes (a non-negative int).
        """
        if not callable(clock):
            raise TypeError(f"clock must be a callable returning the time in s, got {clock!r}")
        if not isinstance(config, SimSensorConfig):
            raise TypeError(f"config must be a SimSensorConfig, got {type(config).__name__}")
        self._clock = clock
        self._cfg = config
        self._period = 1.0 / config.rate_hz
        self._latency = config.latency
        std = np.array(config.force_std + config.torque_std, dtype=np.float64)
        scale = config.noise_scale
        self._white_std = scale * std * math.sqrt(1.0 - config.correlated_fraction)
        self._corr_std = scale * std * math.sqrt(config.correlated_fraction)
        self._drift_std = scale * np.repeat(np.array(config.bias_drift, dtype=np.float64), 3)
        cov = np.diag((scale * std) ** 2 + _COV_FLOOR)
        cov.setflags(write=False)
        self._cov = cov
        self.reset(seed)

    # ------------------------------------------------------------------ properties
    @property
    def config(self) -> SimSensorConfig:
        """The sensor's configuration (immutable)."""
        return self._cfg

    @property
    def seed(self) -> int:
        """The seed of the current error process."""
        return self._seed

    @property
    def failed(self) -> bool:
        """True between :meth:`fail` and :meth:`recover`."""
        return self._failed

    @property
    def stats(self) -> dict[str, int]:
        """Counts since the last reset: ``captured`` frames, ``delivered`` (not dropped; they may
        still be in flight for the latency) and ``dropped``; captured = delivered + dropped."""
        return {"captured": self._captured, "delivered": self._delivered, "dropped": self._dropped}

    # ------------------------------------------------------------------ control
    def reset(self, seed: int | None = None) -> None:
        """Forget every measurement and restart the error process.

        Args:
            seed: new seed; None re-uses the current one, so a reset run repeats the last one.
        """
        if seed is None:
            seed = getattr(self, "_seed", 0)
        self._seed = check_seed("seed", seed)
        noise_ss, drop_ss = np.random.SeedSequence(self._seed).spawn(2)
        self._noise_rng = np.random.default_rng(noise_ss)
        self._drop_rng = np.random.default_rng(drop_ss)
        # AR(1) state in units of its stationary std, started from the stationary distribution.
        self._ar = self._noise_rng.standard_normal(6)
        self._bias = np.zeros(6)
        self._due = -math.inf  # next capture time minus the tolerance
        self._t0 = math.nan  # time of the first capture: origin of the capture grid
        self._last_capture = math.nan
        # (readable_at, capture time, noisy wrench, seq), oldest first.
        self._pending: deque[tuple[float, float, np.ndarray, int]] = deque()
        self._latest: tuple[float, float, np.ndarray, int] | None = None
        self._captured = 0
        self._delivered = 0
        self._dropped = 0
        self._failed = False

    def fail(self) -> None:
        """Simulate a camera failure: no new captures until :meth:`recover`.

        Frames captured before the failure still arrive after their latency; :meth:`read` then
        keeps returning the last estimate with a growing ``age``, and ``stale`` once it arrived
        more than ``stale_after`` s ago.
        """
        self._failed = True

    def recover(self) -> None:
        """End a simulated camera failure; the next :meth:`update` that is due captures again."""
        self._failed = False

    # ------------------------------------------------------------------ simulator side
    def update(self, t: float, true_wrench: np.ndarray) -> None:
        """Feed the true wrench; capture a frame when one is due.

        Called by the simulator every physics step, with ``t`` increasing.

        Args:
            t: simulation time (s), the same time base as ``clock()``.
            true_wrench: ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m), the force the world applies to
                the gripper, in the sensor frame. Checked only when a frame is captured.

        Raises:
            InvalidWrenchError: ``true_wrench`` has the wrong shape or holds NaN/inf (at a capture).
            ValueError: ``t`` is not finite (at a capture). A ``t`` earlier than the next due
                capture, also one that goes back in time, captures nothing.
        """
        if t < self._due:  # the per-step cost when no capture is due (NaN falls through)
            return
        if self._failed:
            return
        self._capture(t, true_wrench)

    def _capture(self, t: float, true_wrench: np.ndarray) -> None:
        """Sample the truth at ``t`` (s), add the error, queue it or drop it."""
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"update(): t must be a finite time in s, got {t}")
        truth = as_wrench(true_wrench, "true_wrench")

        z = self._noise_rng.standard_normal((3, 6))  # white, AR innovation, drift innovation
        if self._captured == 0:
            self._t0 = t
        else:
            dt = t - self._last_capture
            a = math.exp(-dt / self._cfg.correlation_time)
            self._ar = a * self._ar + math.sqrt(max(0.0, 1.0 - a * a)) * z[1]
            self._bias = self._bias + self._drift_std * math.sqrt(dt) * z[2]
        noisy = truth + (self._white_std * z[0] + self._corr_std * self._ar + self._bias)
        noisy.setflags(write=False)

        self._last_capture = t
        self._captured += 1
        n_next = math.floor((t - self._t0) / self._period + _TIME_EPS * self._cfg.rate_hz) + 1
        self._due = self._t0 + n_next * self._period - _TIME_EPS

        if self._drop_rng.random() < self._cfg.drop_probability:
            self._dropped += 1
            return
        self._delivered += 1
        pend = self._pending
        pend.append((t + self._latency, t, noisy, self._delivered))
        # Keep the queue short when nobody reads: an entry is superseded once the next is readable.
        while len(pend) >= 2 and pend[1][0] <= t + _TIME_EPS:
            pend.popleft()

    # ------------------------------------------------------------------ consumer side
    def read(self) -> WrenchEstimate | None:
        """The newest readable estimate, or None before the first one has arrived.

        An estimate is readable from ``capture time + latency_frames / rate_hz`` on (``clock()``).

        Returns:
            A :class:`WrenchEstimate` in frame ``"sensor"``: ``t`` is the capture time (s),
            ``age = clock() - t`` (s), ``arrived`` the time it became readable (``t`` plus the
            latency), ``stale`` when nothing new has arrived for ``stale_after`` s
            (``clock() - arrived > stale_after``), ``seq`` the delivered
            measurement's number, ``wrench`` and ``raw`` the noisy value (N, N·m),
            ``covariance`` 6x6 (N², N·m²). Reading twice without a new arrival gives the same
            ``t`` and ``seq`` with a larger ``age``.
        """
        now = float(self._clock())
        pend = self._pending
        while pend and pend[0][0] <= now + _TIME_EPS:
            self._latest = pend.popleft()
        latest = self._latest
        if latest is None:
            return None
        arrived, t, noisy, seq = latest
        # noisy was checked at its capture, the covariance at construction
        return estimate_unchecked(
            t=t,
            wrench=noisy.copy(),
            covariance=self._cov.copy(),
            frame="sensor",
            seq=seq,
            age=now - t,
            stale=now - arrived > self._cfg.stale_after,
            raw=noisy.copy(),
            arrived=arrived,
        )

    def __repr__(self) -> str:
        return (
            f"SimulatedWrenchSensor(rate_hz={self._cfg.rate_hz}, noise_scale={self._cfg.noise_scale}, "
            f"seed={self._seed}, captured={self._captured}, failed={self._failed})"
        )
