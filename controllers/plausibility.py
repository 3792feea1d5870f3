"""Is the estimate still measuring anything? Two checks that a fresh, finite, in-range estimate can fail.

A stuck camera or a hung inference process keeps delivering one plausible value with new
timestamps, and a sensor that stopped seeing force keeps delivering noise around zero: neither
is stale, NaN or over a limit, so the basic checks of the
:class:`~controllers.safety.SafetyMonitor` pass them. Two pieces catch them; each is pure
logic over estimates and joint state, and the monitor runs both on the estimate in the sensor
frame (:func:`sensor_frame_vectors`):

- :class:`FrozenDetector` (here): new estimates whose value does not change (or, optionally,
  moves far less than the noise the source itself reports) for longer than a window.
- :class:`~controllers.effort_check.EffortCrossCheck` (:mod:`controllers.effort_check`): the
  motor efforts as a second, independent channel; a joint that carries a large load the
  estimate does not explain means the estimate is blind.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from robot_io import RobotStatus, StretchKinematics, WrenchEstimate
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number


def sensor_frame_vectors(
    estimate: WrenchEstimate, kinematics: StretchKinematics, status: RobotStatus
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(wrench, raw_or_wrench, covariance)`` of ``estimate`` in the sensor frame.

    A ``"base"``-frame estimate is rotated back with the present joint state; any other frame
    than ``"sensor"`` or ``"base"`` gives None (it cannot be judged here).
    """
    w = estimate.wrench
    v = estimate.raw if estimate.raw is not None else w
    cov = estimate.covariance
    if estimate.frame == "sensor":
        return w, v, cov
    if estimate.frame != "base":
        return None
    r = kinematics.sensor_to_base(status)
    a = np.zeros((6, 6))
    a[:3, :3] = r.T
    a[3:, 3:] = r.T
    return a @ w, a @ v, a @ cov @ a.T


@dataclass(frozen=True)
class FrozenConfig(ConfigBase):
    """When new estimates count as frozen.

    Two tests, each over new estimates only (distinct ``seq``), on all six axes at once, in
    the sensor frame, on ``raw`` when the estimate carries it (a filter's output moves on
    after its input froze):

    - unchanged: every axis stays within ``tolerance`` for ``window`` s. A stuck camera gives
      byte-identical frames and so the same network output; a hung process re-publishes its
      last value with new timestamps.
    - still (optional, ``spread`` not None): every axis moves less than ``spread`` times the
      noise std the source reports, for ``spread_window`` s. This holds for a source whose
      error is partly white from frame to frame (the simulated sensor); a trained network on a
      still scene can jitter far less than its test error, so it is off by default: measure
      the jitter of your model at rest before turning it on.

    Attributes:
        window: how long (s of capture time) the value must stay unchanged: 0.06 s is three
            frames at 30 Hz. Short on purpose: a base driving at 5 cm/s moves 3 mm in 0.06 s,
            and everything after the fault counts.
        tolerance: largest per-axis range (N, N·m) that counts as unchanged.
        spread: fraction of the per-axis noise std for the "still" test, None for off.
        spread_window: duration of the "still" test (s).
        min_std: a source that reports less noise than this on every axis (N, N·m: a
            noiseless simulation) cannot be told from a frozen one and is not checked.
    """

    window: float = 0.06
    tolerance: float = 1e-6
    spread: float | None = None
    spread_window: float = 0.3
    min_std: float = 1e-3

    def __post_init__(self) -> None:
        check_fields(self)
        check_number("FrozenConfig.window", self.window, positive=True)
        check_number("FrozenConfig.tolerance", self.tolerance, nonneg=True)
        if self.spread is not None:
            check_number("FrozenConfig.spread", self.spread, positive=True)
        check_number("FrozenConfig.spread_window", self.spread_window, positive=True)
        check_number("FrozenConfig.min_std", self.min_std, positive=True)


class FrozenDetector:
    """Watches the new estimates (distinct ``seq``) of one source for a value that stopped moving."""

    def __init__(self, config: FrozenConfig | None = None) -> None:
        self.config = config or FrozenConfig()
        self._history: deque[tuple[float, np.ndarray]] = deque()
        self._last_seq: int | None = None

    def reset(self) -> None:
        """Forget the history (e.g. before a new motion)."""
        self._history.clear()
        self._last_seq = None

    def update(self, t: float, seq: int, value: np.ndarray, std: np.ndarray) -> str | None:
        """Add one estimate (capture time ``t`` in s, its ``seq``, its sensor-frame value and
        per-axis noise std); return a detail text when the value is frozen."""
        if seq == self._last_seq:
            return None  # the same estimate read again: nothing new to judge
        self._last_seq = seq
        cfg = self.config
        if float(np.asarray(std).max()) < cfg.min_std:
            self._history.clear()
            return None
        hist = self._history
        hist.append((float(t), np.array(value, dtype=float)))
        longest = max(cfg.window, cfg.spread_window if cfg.spread is not None else 0.0)
        while len(hist) >= 2 and hist[1][0] <= t - longest + 1e-9:
            hist.popleft()
        detail = self._test(t, cfg.window, lambda r: bool(np.all(r <= cfg.tolerance)), "unchanged")
        if detail is None and cfg.spread is not None:
            limit = cfg.spread * np.maximum(std, cfg.min_std)
            detail = self._test(t, cfg.spread_window, lambda r: bool(np.all(r <= limit)),
                                f"moved less than {cfg.spread} of its noise std")
        return detail

    def _test(self, t: float, window: float, still, what: str) -> str | None:
        """Whether the newest estimates spanning ``window`` s pass ``still`` (a test of the per-axis range)."""
        hist = list(self._history)
        starts = [i for i, (ts, _) in enumerate(hist) if ts <= t - window + 1e-9]
        if not starts:
            return None  # not watched for the window yet
        tail = hist[starts[-1]:]  # the shortest tail that spans the window
        if len(tail) < 3:
            return None
        values = np.array([v for _, v in tail])
        if still(values.max(axis=0) - values.min(axis=0)):
            return f"{len(tail)} new estimates over {t - tail[0][0]:.3f} s {what}: the source is frozen"
        return None


__all__ = [
    "FrozenConfig",
    "FrozenDetector",
    "sensor_frame_vectors",
]
