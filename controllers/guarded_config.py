"""The settings of one guarded move: :class:`GuardedMoveConfig`."""

from __future__ import annotations

from dataclasses import dataclass

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.config import ConfigBase, check_fields

from .guarded_speed import DEFAULT_SENSOR_LATENCY
from .retreat import DEFAULT_BACKOFF_M
from .stop_condition import SlowDown, StopCondition


@dataclass(frozen=True)
class GuardedMoveConfig(ConfigBase):
    """How a guarded move goes and when it stops (:func:`controllers.guarded.guarded_move`);
    where it goes (joint or direction), how far and how long at most are the call's.

    Loadable from YAML like the other configs (``GuardedMoveConfig.from_yaml(path)``; ``stop``
    and ``slow_down`` as mappings of their fields), e.g.::

        speed: -0.03              # lower the lift at 3 cm/s
        stop: {force_axis: z, force_threshold: 3.0}
        tare: true
        retract: 0.01

    Attributes:
        speed: the move's speed: along a joint the joint velocity (joint units/s, signed: the
            sign is the direction, ``-0.03`` lowers the lift at 3 cm/s), along a direction the
            Cartesian speed (m/s, > 0). Not 0.
        stop: the stop condition (:class:`~controllers.stop_condition.StopCondition`).
        slow_down: slow to a lower speed once the force starts to rise
            (:class:`~controllers.stop_condition.SlowDown`, its threshold below the stop's and
            its speed below ``|speed|``; decelerating at ``max_accel``). The expected stopping
            distance stays the full speed's: a touch can come before the slow-down. None: none.
        tare: zero the wrench at the start pose (at rest, out of contact) first.
        retract: distance (m, > 0) to move back opposite the motion after a contact; None: none.
        period: control period (s, > 0): one cycle per camera frame
            (:data:`robot_io.specs.CAMERA_RATE_HZ`), so one per new estimate.
        max_jerk: jerk limit (units/s³, > 0); None: ``max_accel / 0.1 s``.
        sensor_latency: the least capture-to-readable delay (s, >= 0) to allow for
            (:data:`~controllers.guarded_speed.DEFAULT_SENSOR_LATENCY`); a longer one measured
            at the tare or given by the first estimate replaces it.
        backoff: distance (m, > 0) to back off opposite the motion after a failure that may
            leave the gripper pressing (:func:`~controllers.retreat.back_off`); None: stop only.

    Raises:
        ValueError, TypeError: a bad value or type (:class:`~robot_io.util.config.ConfigError`
            for a type), naming the field.
    """

    speed: float
    stop: StopCondition
    slow_down: SlowDown | None = None
    tare: bool = False
    retract: float | None = None
    period: float = 1 / CAMERA_RATE_HZ
    max_jerk: float | None = None
    sensor_latency: float = DEFAULT_SENSOR_LATENCY
    backoff: float | None = DEFAULT_BACKOFF_M

    def __post_init__(self) -> None:
        check_fields(self)
        o = "GuardedMoveConfig"
        if self.speed == 0.0:
            raise ValueError(f"{o}.speed must not be 0")
        if not self.period > 0:
            raise ValueError(f"{o}.period must be positive, got {self.period}")
        if self.sensor_latency < 0:
            raise ValueError(f"{o}.sensor_latency must be >= 0 s, got {self.sensor_latency}")
        for name in ("retract", "max_jerk", "backoff"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ValueError(f"{o}.{name} must be positive (or None), got {value}")
        slow = self.slow_down
        if slow is not None:
            slow.condition_for(self.stop)  # ValueError without a force condition
            top = self.stop.force_threshold if self.stop.force_threshold is not None else self.stop.magnitude_threshold
            if slow.threshold >= float(top):  # type: ignore[arg-type]
                raise ValueError(f"SlowDown.threshold ({slow.threshold:g} N) must be below the stop's ({top:g} N)")
            if slow.speed >= abs(self.speed):
                raise ValueError(f"SlowDown.speed ({slow.speed:g}) must be below the move's speed ({abs(self.speed):g})")


__all__ = ["GuardedMoveConfig"]
