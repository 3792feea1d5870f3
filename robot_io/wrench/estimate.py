"""The wrench estimate that every wrench source returns, and the ``read()`` contract.

A wrench source is anything with ``read() -> WrenchEstimate | None``: the simulated sensor,
the visual estimator, a real ATI sensor, the effort baseline. ``None`` means no estimate has
arrived yet. An estimate says when its measurement was taken (``t``), when it became readable
(``arrived``: ``arrived - t`` is its delay, the camera's exposure, transfer and inference), how
old it is when read (``age``) and whether the stream has gone quiet (``stale``: no new
estimate has arrived for too long). A steady delay is not staleness. The same estimate read
twice keeps its ``seq``, ``t`` and ``arrived``, so an old value is never passed off as new.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Protocol, runtime_checkable

import numpy as np

from robot_io.util.validation import check_known_keys

#: Order of the six components.
WRENCH_AXES: tuple[str, ...] = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")


class InvalidWrenchError(ValueError):
    """A wrench that has the wrong shape or holds NaN or inf."""


def as_wrench(values: object, name: str = "wrench") -> np.ndarray:
    """Return ``values`` as a float64 array of shape (6,), or raise naming the problem.

    ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m.
    """
    w = np.asarray(values, dtype=np.float64)
    if w.shape != (6,):
        raise InvalidWrenchError(f"{name} must have shape (6,) [Fx, Fy, Fz, Tx, Ty, Tz], got shape {w.shape}")
    if not np.isfinite(w).all():
        bad = [WRENCH_AXES[i] for i in np.flatnonzero(~np.isfinite(w))]
        raise InvalidWrenchError(f"{name} holds non-finite values in {', '.join(bad)}: {w.tolist()}")
    return w


@dataclass(frozen=True)
class WrenchEstimate:
    """One 6-axis wrench estimate.

    Attributes:
        t: capture time of the measurement (s, driver clock); for a camera, the frame's time.
        wrench: ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m, the force the world applies to the gripper.
        covariance: 6x6 covariance of ``wrench`` (N², N·m², mixed).
        frame: the frame the wrench is expressed in (``"sensor"``, ``"base"``, ...).
        seq: sequence number of the measurement; it grows by one per new measurement.
        age: seconds between ``t`` and the moment it was read.
        stale: True when the source has delivered no new estimate for longer than its
            freshness limit (s since the newest one arrived), or cannot deliver any (a failed
            camera or model, a stopped stream).
        arrived: the driver time (s) at which this estimate became readable; ``arrived - t``
            is its delay (:attr:`delay`). None: the source does not say (a consumer then takes
            the time it first saw the estimate).
        raw: the unfiltered value (e.g. the network output), when the source has one.
        invalid: None for a usable estimate; else a short code saying why the source itself
            judged it unusable (e.g. ``"image_dark"`` when the camera image is not one the
            model was trained for). A safety monitor stops the robot on such an estimate.

    The defaults are those of an estimate built by hand (a test, a replay): in the sensor frame,
    where every source measures; ``seq`` 0, read at once (``age`` 0), fresh and usable, with no
    raw value and no arrival time. A source sets each of them.
    """

    t: float
    wrench: np.ndarray
    covariance: np.ndarray
    frame: str = "sensor"
    seq: int = 0
    age: float = 0.0
    stale: bool = False
    raw: np.ndarray | None = field(default=None, compare=False)
    invalid: str | None = None
    arrived: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "wrench", as_wrench(self.wrench))
        cov = np.asarray(self.covariance, dtype=np.float64)
        if cov.shape != (6, 6):
            raise InvalidWrenchError(f"covariance must have shape (6, 6), got {cov.shape}")
        if not np.all(np.isfinite(cov)):
            raise InvalidWrenchError("covariance holds non-finite values")
        object.__setattr__(self, "covariance", cov)
        if self.invalid is not None and (not isinstance(self.invalid, str) or not self.invalid):
            raise ValueError(f"invalid must be None or a non-empty reason code, got {self.invalid!r}")
        if self.raw is not None:
            object.__setattr__(self, "raw", as_wrench(self.raw, "raw"))
        if self.arrived is not None:
            arrived = float(self.arrived)
            if not np.isfinite(arrived) or arrived < self.t - 1e-9:
                raise ValueError(f"arrived must be a finite time at or after the capture time t = {self.t}, "
                                 f"got {self.arrived!r}")
            object.__setattr__(self, "arrived", arrived)

    @property
    def delay(self) -> float | None:
        """``arrived - t`` (s): how long after its capture the estimate became readable; None
        when the source does not say when it arrived."""
        return None if self.arrived is None else self.arrived - self.t

    @property
    def force(self) -> np.ndarray:
        """``[Fx, Fy, Fz]`` in N."""
        return self.wrench[:3]

    @property
    def torque(self) -> np.ndarray:
        """``[Tx, Ty, Tz]`` in N·m."""
        return self.wrench[3:]

    @property
    def force_magnitude(self) -> float:
        """‖F‖ in N."""
        return float(np.linalg.norm(self.wrench[:3]))

    def to_dict(self) -> dict[str, object]:
        """A JSON-serializable dict."""
        return {
            "t": self.t,
            "wrench": self.wrench.tolist(),
            "frame": self.frame,
            "seq": self.seq,
            "age": self.age,
            "stale": self.stale,
            "invalid": self.invalid,
            "arrived": self.arrived,
        }


def estimate_unchecked(
    t: float,
    wrench: np.ndarray,
    covariance: np.ndarray,
    frame: str = "sensor",
    seq: int = 0,
    age: float = 0.0,
    stale: bool = False,
    raw: np.ndarray | None = None,
    invalid: str | None = None,
    arrived: float | None = None,
) -> WrenchEstimate:
    """A :class:`WrenchEstimate` of values that are already what its constructor makes of valid
    input (float64 arrays of shape (6,) and (6, 6), finite), without checking them again.

    For a source's or a filter's per-sample path, on values it computed from checked ones;
    anything taken from outside goes through the constructor.
    """
    est = object.__new__(WrenchEstimate)
    est.__dict__.update(t=t, wrench=wrench, covariance=covariance, frame=frame, seq=seq, age=age, stale=stale,
                        raw=raw, invalid=invalid, arrived=arrived)
    return est


def replace_unchecked(estimate: WrenchEstimate, **changes: object) -> WrenchEstimate:
    """``dataclasses.replace(estimate, **changes)`` without the constructor's checks, for changes
    computed from the (checked) estimate itself: a float64 wrench, raw or covariance of the
    right shape, a frame name, an age."""
    est = object.__new__(type(estimate))
    d = est.__dict__
    d.update(estimate.__dict__)
    d.update(changes)
    return est


@dataclass(frozen=True)
class DelayStats:
    """Delay from capture to arrival of a run of estimates (s, driver clock).

    Attributes:
        median: the median delay (s).
        p95: the 95th percentile (s).
        spread: the standard deviation (s).
        n: how many estimates it was measured on.
    """

    median: float
    p95: float
    spread: float
    n: int

    @classmethod
    def from_delays(cls, delays: Iterable[float]) -> "DelayStats | None":
        """The statistics of ``delays`` (s); None for an empty list."""
        d = np.asarray([float(x) for x in delays], dtype=float)
        if d.size == 0:
            return None
        if not np.isfinite(d).all() or (d < -1e-9).any():
            raise ValueError(f"delays must be finite and >= 0 s, got {d.tolist()}")
        d = np.maximum(d, 0.0)
        return cls(float(np.median(d)), float(np.percentile(d, 95)), float(d.std()), int(d.size))

    @classmethod
    def from_estimates(cls, estimates: Iterable["WrenchEstimate"]) -> "DelayStats | None":
        """The statistics of the estimates' delays (``arrived - t``); None when none of them says
        when it arrived."""
        return cls.from_delays(e.delay for e in estimates if e.delay is not None)

    def to_dict(self) -> dict[str, float]:
        """JSON-serializable form, in s (``n`` a count)."""
        return {"median_s": self.median, "p95_s": self.p95, "spread_s": self.spread, "n": self.n}

    def describe(self) -> str:
        """One line: median and 95th percentile in ms."""
        return f"{1000 * self.median:.0f} ms median, {1000 * self.p95:.0f} ms 95th percentile (n={self.n})"


@runtime_checkable
class WrenchSource(Protocol):
    """Anything that yields wrench estimates."""

    def read(self) -> WrenchEstimate | None:
        """The newest estimate with its age at the time of the call, or None before the first."""
        ...


class Tare:
    """A bias subtracted from every estimate, as the ATI Net F/T's "bias" button does; a
    stateless stage of the estimate pipeline (:class:`robot_io.wrench.WrenchStage`).

    ``bias`` is a wrench in the frame of the estimates it is applied to (N, N·m); by default
    zero in the sensor frame (no tare, for the sensor-frame estimates every source gives). Build it from
    estimates taken at rest with :meth:`from_estimates`; save and restore it with
    :meth:`to_dict` / :meth:`from_dict` (JSON-serializable).
    """

    def __init__(self, bias: object | None = None, frame: str = "sensor", spread: object | None = None,
                 delay: DelayStats | None = None) -> None:
        self.bias = np.zeros(6) if bias is None else as_wrench(bias, "tare bias")
        self.frame = frame
        #: per-axis standard deviation (N, N·m) of the estimates the tare averaged, or None: how
        #: noisy the estimate was at rest
        self.spread = None if spread is None else as_wrench(spread, "tare spread")
        #: the delay (capture to arrival) of the estimates the tare averaged, or None when
        #: their source does not say when they arrived
        self.delay = delay

    @classmethod
    def from_estimates(cls, estimates: list[WrenchEstimate]) -> "Tare":
        """The mean of ``estimates`` (all in one frame) as the bias, their per-axis standard
        deviation as :attr:`spread`, their delay as :attr:`delay`; raises on an empty list."""
        if not estimates:
            raise ValueError("a tare needs at least one estimate")
        frames = {e.frame for e in estimates}
        if len(frames) != 1:
            raise ValueError(f"tare estimates mix frames: {sorted(frames)}")
        w = np.array([e.wrench for e in estimates])
        return cls(w.mean(axis=0), frames.pop(), spread=w.std(axis=0), delay=DelayStats.from_estimates(estimates))

    def apply(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """``estimate`` minus the bias (same time, covariance, frame and sequence number)."""
        if estimate.frame != self.frame:
            raise ValueError(f"tare was taken in frame {self.frame!r}, estimate is in {estimate.frame!r}")
        return replace_unchecked(estimate, wrench=estimate.wrench - self.bias)

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """:meth:`apply`, as a pipeline stage (:class:`robot_io.wrench.WrenchStage`)."""
        return self.apply(estimate)

    def reset(self) -> None:
        """Nothing to forget: the bias is a setting (made by :meth:`from_estimates`), not state
        that the estimates passing through build up."""

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        d: dict[str, object] = {"bias": self.bias.tolist(), "frame": self.frame}
        if self.spread is not None:
            d["spread"] = self.spread.tolist()
        return d

    @classmethod
    def from_dict(cls, data: dict[str, object]) -> "Tare":
        """Inverse of :meth:`to_dict`; raises naming a missing or unknown key."""
        check_known_keys("tare", data, ("bias", "frame", "spread"))
        if "bias" not in data:
            raise ValueError("tare data has no 'bias'")
        return cls(data["bias"], str(data.get("frame", "sensor")), data.get("spread"))
