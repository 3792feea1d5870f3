"""Is the estimate blind? The motor efforts as a second, independent channel.

:class:`EffortCrossCheck` does what stretch_body's guarded contacts do with the motor efforts:
the load each joint's effort says it carries is compared with the load the estimated wrench
puts on it (Jᵀ w, the effort model of :func:`robot_io.specs.effort_to_joint_force`); a joint
that carries a large load the estimate does not explain means the estimate is blind. The
:class:`~controllers.safety.SafetyMonitor` feeds it the estimate's ``raw`` value when it
carries one (the measurement before a filter, as the efforts are measurements): a Kalman filter
that takes a frame or two to follow a touch is not a blind sensor, and a blind sensor's raw
value is blind too. The other plausibility check, a frozen estimate, is
:mod:`controllers.plausibility`'s.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from robot_io import RobotStatus, StretchKinematics
from robot_io.specs import EFFORT_OF_JOINT, EffortConstants, effort_to_joint_force, robot_effort_constants
from robot_io.util import numeric
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

__all__ = ["EffortCheckConfig", "EffortCrossCheck"]

_WRIST = ("wrist_yaw", "wrist_pitch", "wrist_roll")


def _default_thresholds() -> dict[str, float]:
    return {"lift": 6.0, "arm": 6.0, "wrist_yaw": 0.2, "wrist_pitch": 0.5, "wrist_roll": 0.2}


def _default_effort_std() -> dict[str, float]:
    # 0.5 % effort noise (the simulated Stretch's) in load units: lift 0.5 % x 4.4 A x 75 N/A,
    # arm x 55.9 N/A, wrist 0.5 % of the servos' full torque
    return {"lift": 1.65, "arm": 1.23, "wrist_yaw": 0.007, "wrist_pitch": 0.021, "wrist_roll": 0.007}


@dataclass(frozen=True)
class EffortCheckConfig(ConfigBase):
    """When the motor efforts contradict the estimate.

    A joint is implausible when, averaged over ``samples`` new estimates, the load ``m`` its
    effort says it carried at their capture times (change since the reference, N or N·m)
    exceeds ``thresholds[joint]`` and the load ``p`` the estimate explains falls short of it
    (in the same direction) by more than both ``(1 - explained) |m|`` and ``sigmas`` standard
    deviations of the difference (the estimate's own covariance through Jᵀ, and
    ``effort_std``), on ``persist`` consecutive new estimates.

    Attributes:
        thresholds: per joint, the smallest unexplained load that counts (N for lift and arm,
            N·m for the wrist). Why: the estimate carries the paper-level error (about 1.3 N on
            a base-frame force axis) and the efforts their own noise, which is a simulator
            figure here (the simulated Stretch's 0.5 %: 1.7 N on the lift, 1.2 N on the arm;
            a real Stretch adds friction and acceleration: record its efforts during your
            skills and raise these until normal runs never trip, ``docs/safety.md``); the
            ``sigmas`` test below adds the margin for both. The wrist servos see a fingertip
            force through a lever of about 0.1-0.2 m. 6 N on the steppers is about 4 mm of
            press into the simulated mattress (800 N/m per fingertip, 1.6 kN/m under two).
        explained: fraction of the effort's load the estimate must account for (0.5: an
            estimate that reads half the load or more is merely inaccurate, not blind).
        sigmas: how many standard deviations of (effort load - estimate load) the shortfall
            must also exceed (3: with the paper-level error, about 6 N on the lift; the learned
            offset below removes the reference's own error, so this is the noise of now).
        effort_std: per joint, the noise std of the effort's load reading (N, N·m). The
            defaults are a simulator figure (the simulated Stretch's 0.5 % effort noise in load
            units); measure a real robot's at rest.
        samples: moving-average length over new estimates (3: 0.1 s at 30 Hz).
        persist: consecutive new estimates the condition must hold.
        reference_samples: control cycles averaged into the reference after a reset (5:
            the effort noise of one reading is 1.7 N on the lift). Nothing is judged before.
        offset_time: time constant (s) with which a slow offset between the effort's load
            and the estimate's is learned while they agree to within half the detection
            level: the reference's own noise (the estimate's error is correlated over 0.2 s,
            so five readings leave about 1 N), a drifting bias, friction. A blind estimate
            departs within a fraction of a second and is not absorbed.
        offset_limit: the largest learned offset, as a fraction of the joint's threshold (0.5).
            The offset may only ever excuse part of a shortfall, never create one: a joint is
            judged on the smaller of its shortfall with and without the offset. Why: an offset
            learned from friction (a held servo's effort stays inside its friction band while
            the estimate's load grows) vanishes at once when the joint slips or the contact
            changes; applied then, it would read as a load the estimate misses. The limit keeps
            a slowly blinding estimate from being absorbed without end.
    """

    thresholds: Mapping[str, float] = field(default_factory=_default_thresholds)
    explained: float = 0.5
    sigmas: float = 4.0
    effort_std: Mapping[str, float] = field(default_factory=_default_effort_std)
    samples: int = 3
    persist: int = 1
    reference_samples: int = 5
    offset_time: float = 2.0
    offset_limit: float = 0.5

    def __post_init__(self) -> None:
        check_fields(self)
        for joint, v in self.thresholds.items():
            if joint not in EFFORT_OF_JOINT:
                raise ValueError(f"EffortCheckConfig.thresholds: no effort for joint {joint!r}; "
                                 f"expected some of {', '.join(EFFORT_OF_JOINT)}")
            check_number(f"EffortCheckConfig.thresholds[{joint!r}]", v, positive=True)
        object.__setattr__(self, "thresholds", dict(self.thresholds))
        for joint, v in self.effort_std.items():
            if joint not in EFFORT_OF_JOINT:
                raise ValueError(f"EffortCheckConfig.effort_std: no effort for joint {joint!r}")
            check_number(f"EffortCheckConfig.effort_std[{joint!r}]", v, nonneg=True)
        object.__setattr__(self, "effort_std", dict(self.effort_std))
        check_number("EffortCheckConfig.sigmas", self.sigmas, nonneg=True)
        check_number("EffortCheckConfig.offset_time", self.offset_time, positive=True)
        check_number("EffortCheckConfig.offset_limit", self.offset_limit, nonneg=True)
        e = check_number("EffortCheckConfig.explained", self.explained, positive=True)
        if e >= 1.0:
            raise ValueError(f"EffortCheckConfig.explained must be in (0, 1), got {e}")
        for name in ("samples", "persist", "reference_samples"):
            v = getattr(self, name)
            if v < 1:
                raise ValueError(f"EffortCheckConfig.{name} must be an int >= 1, got {v!r}")


class EffortCrossCheck:
    """Compares, per joint, the load the motor effort reports with the load the estimate implies.

    The two are compared at the same moment: an estimate describes its frame's capture time,
    so it is set against the effort read at that time (the efforts of recent statuses are
    kept), not the newer one; otherwise the estimate's latency alone would read as a mismatch
    on every fast change of force. The reference (effort load and estimate load) is taken at
    the first check after :meth:`reset`, with the robot at rest, so constant loads (the arm's
    weight, the tare) cancel. While a wrist joint moves, the wrist's own loads change with its
    pose: the wrist joints are re-referenced and not judged until it stops.

    The test is one-sided: it fires when the effort reports a load the estimate does not
    account for (the estimate stays near zero while a joint presses), not when the estimate
    reads more than the effort (that is the force limit's business).

    Efforts are read in stretch_body's signs and units (docs/conventions.md) and turned into loads
    with the robot's motor ``constants`` (default the SE3's); :meth:`for_robot` takes them from a
    driver's ``effort_constants`` when it has them.
    """

    _HISTORY_S = 0.6  # s of efforts kept for matching capture times

    def __init__(self, kinematics: StretchKinematics, config: EffortCheckConfig | None = None,
                 constants: EffortConstants | None = None) -> None:
        self.kinematics = kinematics
        self.config = config or EffortCheckConfig()
        if constants is not None and not isinstance(constants, EffortConstants):
            raise TypeError(f"EffortCrossCheck: constants must be an EffortConstants, got {type(constants).__name__}")
        #: the motor constants the lift's and arm's efforts are converted with (None: the SE3's)
        self.constants = constants
        self._joints = tuple(self.config.thresholds)
        self._idx = {j: i for i, j in enumerate(("base_x", "base_theta", "lift", "arm", *_WRIST))}
        self.reset()

    @classmethod
    def for_robot(cls, robot: object, config: EffortCheckConfig | None = None) -> "EffortCrossCheck":
        """The check for a driver: its ``kinematics`` and its ``effort_constants`` when it has them
        (:func:`robot_io.specs.robot_effort_constants`; the SE3's otherwise)."""
        return cls(robot.kinematics, config, robot_effort_constants(robot))  # type: ignore[attr-defined]

    def reset(self) -> None:
        """Forget the reference and the history (e.g. before a new motion, at rest)."""
        self._ref: dict[str, tuple[float, float]] = {}
        self._ref_samples: dict[str, list[tuple[float, float]]] = {j: [] for j in self._joints}
        self._offset: dict[str, float] = {}
        self._offset_t: dict[str, float] = {}
        self._efforts: deque[tuple[float, dict[str, float]]] = deque()
        self._hist: dict[str, deque[tuple[float, float]]] = {j: deque(maxlen=self.config.samples) for j in self._joints}
        self._count: dict[str, int] = dict.fromkeys(self._joints, 0)
        self._last_seq: int | None = None

    def effort_loads(self, status: RobotStatus) -> dict[str, float]:
        """Per checked joint, the load (N or N·m) its effort reports."""
        out = {}
        for j in self._joints:
            e = status.efforts.get(EFFORT_OF_JOINT[j])
            if e is not None and math.isfinite(float(e)):
                out[j] = effort_to_joint_force(j, float(e), self.constants)
        return out

    def estimate_loads(self, status: RobotStatus, wrench_sensor: np.ndarray,
                       cov_sensor: np.ndarray | None = None) -> dict[str, tuple[float, float]]:
        """Per checked joint, the load (N or N·m) the sensor-frame wrench puts on it (Jᵀ w) and
        its std from the wrench's covariance (Jᵀ C J; 0 without one)."""
        jt = self.kinematics.sensor_jacobian(status).T
        tau = jt @ np.asarray(wrench_sensor, float)
        var = np.einsum("ij,jk,ik->i", jt, cov_sensor, jt) if cov_sensor is not None else np.zeros(len(tau))
        tau_l, var_l, idx = tau.tolist(), var.tolist(), self._idx  # plain floats, as float() of each entry
        return {j: (tau_l[idx[j]], math.sqrt(max(var_l[idx[j]], 0.0))) for j in self._joints}

    def _effort_at(self, t: float) -> dict[str, float]:
        """The effort loads at time ``t`` (s), interpolated linearly between the statuses read
        around it (the oldest or newest kept outside them)."""
        prev = self._efforts[0]
        if t <= prev[0]:
            return prev[1]
        for ts, loads in self._efforts:
            if ts >= t:
                f = (t - prev[0]) / (ts - prev[0]) if ts > prev[0] else 1.0
                return {j: prev[1][j] + f * (loads[j] - prev[1][j]) for j in loads if j in prev[1]}
            prev = (ts, loads)
        return prev[1]

    def update(self, status: RobotStatus, wrench_sensor: np.ndarray, t: float, seq: int,
               cov_sensor: np.ndarray | None = None) -> str | None:
        """One control cycle: the present status, and the estimate's sensor-frame wrench (and
        its covariance) with its capture time ``t`` (s) and ``seq``. Returns a detail text when a joint's effort
        reports a load the estimate does not explain."""
        cfg = self.config
        now = status.time
        loads_now = self.effort_loads(status)
        self._efforts.append((now, loads_now))
        while len(self._efforts) > 2 and self._efforts[1][0] <= now - self._HISTORY_S:
            self._efforts.popleft()
        wrist_moving = any(status.is_moving(j) for j in _WRIST)
        predicted = self.estimate_loads(status, wrench_sensor, cov_sensor)
        new = seq != self._last_seq
        self._last_seq = seq
        at_capture = self._effort_at(t)
        for j in self._joints:
            if j not in loads_now:
                continue
            if wrist_moving and j in _WRIST:
                self._ref.pop(j, None)
                self._offset.pop(j, None)
                self._offset_t.pop(j, None)
                self._ref_samples[j].clear()
                self._hist[j].clear()
                self._count[j] = 0
                continue
            if j not in self._ref:  # the reference: a mean over a few readings (effort noise)
                self._ref_samples[j].append((loads_now[j], predicted[j][0]))
                if len(self._ref_samples[j]) >= cfg.reference_samples:
                    self._ref[j] = tuple(np.mean(self._ref_samples[j], axis=0).tolist())  # type: ignore[assignment]
                    self._ref_samples[j].clear()
                continue
            if not new:
                continue
            r_e, r_w = self._ref[j]
            self._hist[j].append((at_capture.get(j, loads_now[j]) - r_e, predicted[j][0] - r_w))
            if len(self._hist[j]) < cfg.samples:
                continue
            m = numeric.mean([h[0] for h in self._hist[j]])
            p = numeric.mean([h[1] for h in self._hist[j]])
            # the effort's noise averages down over the samples; the estimate's is taken whole
            # (its error is partly correlated from frame to frame)
            sigma = math.hypot(predicted[j][1], cfg.effort_std.get(j, 0.0) / math.sqrt(cfg.samples))
            level = max(cfg.thresholds[j], cfg.sigmas * sigma)
            # a slow offset between the two (the reference's own noise, a drifting bias,
            # friction) is learned while the two agree; a fast shortfall is not absorbed
            resid = m - p - self._offset.get(j, 0.0)
            last_t = self._offset_t.get(j, t)
            if abs(resid) < 0.5 * level:
                a = min(1.0, max(t - last_t, 0.0) / cfg.offset_time)
                cap = cfg.offset_limit * cfg.thresholds[j]
                self._offset[j] = min(max(self._offset.get(j, 0.0) + a * resid, -cap), cap)
            self._offset_t[j] = t
            # the offset may excuse a shortfall, never make one
            sign = math.copysign(1.0, m)
            offset = self._offset.get(j, 0.0)
            if sign * offset < 0.0:
                offset = 0.0
            shortfall = sign * (m - p - offset)
            bad = abs(m) > cfg.thresholds[j] and shortfall > max((1.0 - cfg.explained) * abs(m), cfg.sigmas * sigma)
            self._count[j] = self._count[j] + 1 if bad else 0
            if self._count[j] >= cfg.persist:
                unit = "N" if j in ("lift", "arm") else "N·m"
                learned = f", after a learned offset of {offset:+.2f} {unit}" if abs(offset) >= 0.005 else ""
                return (f"{j}: its effort reports a load of {m:+.2f} {unit} but the estimate explains only "
                        f"{p:+.2f} {unit}{learned} (threshold {cfg.thresholds[j]} {unit})")
        return None
