"""The safety monitor's limits: :class:`SafetyConfig` (why each default is what it is), apart
from the monitor that applies them (:mod:`controllers.safety`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from robot_io import JOINTS
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

from .effort_check import EffortCheckConfig
from .plausibility import FrozenConfig

__all__ = ["SafetyConfig"]


@dataclass(frozen=True)
class SafetyConfig(ConfigBase):
    """Limits of the safety monitor.

    Attributes:
        force_limit: largest allowed ‖F‖ (N) of the mean force of the newest ``force_window``
            estimates.
        force_window: how many of the newest estimates (distinct captures) the limit averages;
            1 judges each estimate alone. Why 3 (0.1 s at 30 Hz): a third less noise, one
            frame later. Judged one at a time, estimates at twice the paper's error (Fz 5 N per
            frame) go over 25 N on noise alone while wiping at 5 N: that stopped 4 of 20
            cleaning trials whose true force stayed under 12 N (``vfts-tasks --noise-scale 2``,
            seed 0; ``docs/controllers.md``).
        spike_factor: one estimate over ``spike_factor`` times ``force_limit`` (37.5 N) stops
            at once, without waiting for the window.
        stale_timeout: longest allowed gap (s) since the newest estimate arrived (its
            ``arrived`` time; a source that does not give it is judged by the age of its
            newest capture). Why 0.19 s: two dropped frames in a row at 30 Hz leave a gap of
            0.1 s, with room for a real camera's and network's jitter (at 2 % dropped frames,
            the simulated camera's rate, two in a row happen about once a minute); six in a row
            (0.2 s) are a fault, and in the simulator a stream that stops still has the robot at
            rest within the fault table's 0.3 s (``benchmarks/bench_faults.py``). It does not
            depend on the delay.
        first_estimate_timeout: how long (s) after the start (or a :meth:`SafetyMonitor.reset`)
            a motion may run before any estimate has ever arrived. Why 0.19 s: a motion must not
            run blind for long; a wait at rest for the first estimate of a stream that has just
            started waits longer (:attr:`SafetyMonitor.first_estimate_wait`), since its first
            estimate comes one delay after the first capture.
        max_delay: the longest delay (s, capture to arrival) the controllers are built for:
            a tare that measures more refuses to move (``estimate_too_late``), and before a
            tare an estimate later than this stops the robot (``late_estimate``). Why 0.3 s:
            a simulator figure: the skills meet their goals on the simulated Stretch up to 8
            frames (0.267 s) at 30 Hz (``vfts-robustness``, ``docs/controllers.md``);
            the paper's VFTS-Net, at 25 fps on the robot's CPU, delivers in about 2 frames.
        delay_margin: how much (s) the delay may grow over the one measured at the tare
            (:meth:`SafetyMonitor.set_delay`) before it stops the robot (``late_estimate``);
            the margin is at least four times the measured spread. Why 0.067 s: two frames,
            above a real camera's frame-to-frame jitter, and half of the smallest delay a
            doubling would add at 4 frames.
        contact_stiffness: the stiffest contact (N/m: the surface in series with the soft
            gripper) a guarded move under this monitor is to stop on without the force after
            the touch passing the force limit, whatever the delay: its speed is bounded so that
            the travel from the touch to rest adds at most 80 % of the room between its
            threshold and the limit (:func:`controllers.delay.delay_limited_speed`). None
            (default): the speed is only scaled so that the travel during the reaction stays
            what it is at the delay the skills were tuned at (2 frames).
        joint_limits: tighter (lower, upper) limits per joint for the task (joint units); the
            driver's soft limits always apply too.
        limit_tolerance: slack on the soft limits (joint units) for sensor rounding.
        frozen: when new estimates count as frozen; None turns the check off.
        effort_check: when the efforts contradict the estimate; None turns the check off.
    """

    force_limit: float = field(default=25.0, metadata={"unit": "N"})
    force_window: int = 3
    spike_factor: float = 1.5
    stale_timeout: float = field(default=0.19, metadata={"unit": "s"})
    first_estimate_timeout: float = field(default=0.19, metadata={"unit": "s"})
    max_delay: float = field(default=0.3, metadata={"unit": "s"})
    delay_margin: float = field(default=0.067, metadata={"unit": "s"})
    contact_stiffness: float | None = field(default=None, metadata={"unit": "N/m"})
    joint_limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    limit_tolerance: float = 1e-4
    frozen: FrozenConfig | None = field(default_factory=FrozenConfig)
    effort_check: EffortCheckConfig | None = field(default_factory=EffortCheckConfig)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.force_window < 1:
            raise ValueError(f"SafetyConfig.force_window must be a positive integer, got {self.force_window!r}")
        if self.spike_factor < 1:
            raise ValueError(f"SafetyConfig.spike_factor must be a number >= 1, got {self.spike_factor!r}")
        for name in ("force_limit", "stale_timeout", "first_estimate_timeout", "max_delay", "delay_margin"):
            v = getattr(self, name)
            if v <= 0:
                raise ValueError(f"SafetyConfig.{name} must be a positive number, got {v!r}")
        if self.contact_stiffness is not None and not self.contact_stiffness > 0:
            raise ValueError(f"SafetyConfig.contact_stiffness must be a positive number (N/m) or None, "
                             f"got {self.contact_stiffness!r}")
        for joint, lim in self.joint_limits.items():
            if joint not in JOINTS:
                raise ValueError(f"SafetyConfig.joint_limits: unknown joint {joint!r}")
            if not lim[0] < lim[1]:
                raise ValueError(f"SafetyConfig.joint_limits[{joint!r}] must be (lower, upper) with lower < upper, got {lim!r}")

    def check_force_setting(self, name: str, value: float) -> float:
        """Raise ValueError unless ``value`` (N) is a finite positive force below :attr:`force_limit`."""
        v = check_number(name, value, positive=True)
        if v >= self.force_limit:
            raise ValueError(f"{name} = {v:g} N is at or above the safety monitor's force limit "
                             f"({self.force_limit:g} N): the monitor would stop the robot before it could be reached")
        return v
