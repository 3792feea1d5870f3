"""When a guarded move stops (:class:`StopCondition`) and when it slows (:class:`SlowDown`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_io import EFFORT_NAMES
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number, check_vector

from .vectors import unit

#: Default number of consecutive NEW estimates that must satisfy a stop condition. Why 5:
#: neighbouring estimates err alike (the error is correlated over 0.2 s), so each more frame
#: only about halves the false stops while it costs a period of stopping distance; 5 keeps a
#: false stop in free air below 1 % (0.65 %) over a 5-second approach at 0.58 of the paper's
#: error, and at the paper's error the grasp confirms each stop at rest (figures:
#: ``docs/controllers.md``, ``benchmarks/bench_guarded_move.py --study``).
DEFAULT_DEBOUNCE = 5

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class StopCondition(ConfigBase):
    """When a guarded move stops. Any condition that is set can trip it; at least one must be set.

    Forces are the force the world applies to the gripper, in the robot's base frame
    (x forward, y left, z up), in N.

    Attributes:
        force_axis: ``"x"``, ``"y"`` or ``"z"``: trip on that base-frame force component.
        force_direction: a base-frame direction (3-vector, normalized here; exclusive with
            ``force_axis``): trip on the force along it, ``F . n``. Example: a limb's expected
            surface normal, so that only the surface's push counts, not friction along it.
        force_threshold: with ``force_axis`` or ``force_direction``: trip when
            ``force_sign * F[axis] > force_threshold`` (or ``force_sign * F . n``) (N, > 0).
            Example: the bed pushing the gripper up with more than 3 N is
            ``force_axis="z", force_threshold=3.0, force_sign=+1``.
        force_sign: +1 or -1, the sign of the component that counts (see above).
        magnitude_threshold: trip when ``‖F‖ > magnitude_threshold`` (N, > 0).
        effort: ``(name, threshold)``: trip when ``|effort - effort at the start| > threshold``
            (%, > 0) for an effort of :data:`robot_io.EFFORT_NAMES`, as stretch_body's guarded
            contacts threshold motor effort. The reference is the mean of a few readings at rest
            just before the motion.
        debounce: how many consecutive NEW estimates (distinct ``seq``) must satisfy a force
            condition, or consecutive control cycles (each brings a new status) an effort
            condition, before the move stops (an int >= 1). Default
            :data:`DEFAULT_DEBOUNCE` (5): see its comment for why.

    Raises:
        ValueError: no condition set, or a bad value (named in the message).
    """

    force_axis: str | None = None
    force_direction: tuple[float, float, float] | None = None
    force_threshold: float | None = None
    force_sign: int = 1
    magnitude_threshold: float | None = None
    effort: tuple[str, float] | None = None
    debounce: int = DEFAULT_DEBOUNCE

    def __post_init__(self) -> None:
        check_fields(self)
        if self.force_axis is not None and self.force_direction is not None:
            raise ValueError("StopCondition: give force_axis or force_direction, not both")
        along = self.force_axis is not None or self.force_direction is not None
        if along != (self.force_threshold is not None):
            raise ValueError("StopCondition: force_threshold and force_axis (or force_direction) must be given together")
        if self.force_axis is not None and self.force_axis not in _AXES:
            raise ValueError(f"StopCondition.force_axis must be 'x', 'y' or 'z', got {self.force_axis!r}")
        if self.force_direction is not None:
            n = unit("StopCondition.force_direction", check_vector("StopCondition.force_direction", self.force_direction))
            object.__setattr__(self, "force_direction", (float(n[0]), float(n[1]), float(n[2])))
        if self.force_threshold is not None:
            object.__setattr__(self, "force_threshold", check_number("StopCondition.force_threshold", self.force_threshold, positive=True))
        if self.force_sign not in (1, -1):
            raise ValueError(f"StopCondition.force_sign must be +1 or -1, got {self.force_sign!r}")
        if self.magnitude_threshold is not None:
            object.__setattr__(self, "magnitude_threshold", check_number("StopCondition.magnitude_threshold", self.magnitude_threshold, positive=True))
        if self.effort is not None:
            name, threshold = self.effort
            if name not in EFFORT_NAMES:
                raise ValueError(f"StopCondition.effort: unknown effort {name!r}; expected one of {', '.join(EFFORT_NAMES)}")
            object.__setattr__(self, "effort", (name, check_number("StopCondition.effort threshold", threshold, positive=True)))
        if self.debounce < 1:
            raise ValueError(f"StopCondition.debounce must be an int >= 1, got {self.debounce!r}")
        if not along and self.magnitude_threshold is None and self.effort is None:
            raise ValueError("StopCondition needs at least one condition: force_axis/force_threshold, "
                             "force_direction/force_threshold, magnitude_threshold or effort")

    @property
    def uses_force(self) -> bool:
        """Whether a force condition (axis, direction or magnitude) is set."""
        return self.force_threshold is not None or self.magnitude_threshold is not None

    def force_condition(self, wrench: np.ndarray) -> str | None:
        """The name of the force condition that ``wrench`` (base frame; its first three values,
        the force in N, are judged, so a force 3-vector does too) satisfies, or None.

        Names: ``"force_x"``, ``"force_y"``, ``"force_z"``, ``"force_along"``, ``"magnitude"``.
        """
        f = wrench[:3]
        if self.force_axis is not None and self.force_sign * f[_AXES[self.force_axis]] > self.force_threshold:
            return f"force_{self.force_axis}"
        if self.force_direction is not None:
            if self._along(f) > self.force_threshold:
                return "force_along"
        if self.magnitude_threshold is not None and float(np.linalg.norm(f)) > self.magnitude_threshold:
            return "magnitude"
        return None

    def force_measure(self, force: np.ndarray) -> float:
        """The measure the first force condition compares with its threshold (N): the signed
        axis component, the signed component along ``force_direction``, else ``||F||``.

        Raises:
            ValueError: no force condition is set.
        """
        f = force[:3]
        if self.force_axis is not None:
            return float(self.force_sign * f[_AXES[self.force_axis]])
        if self.force_direction is not None:
            return float(self._along(f))
        if self.magnitude_threshold is not None:
            return float(np.linalg.norm(f))
        raise ValueError("StopCondition.force_measure: no force condition is set")

    def _along(self, f: np.ndarray) -> float:
        """``force_sign * F . force_direction`` (N; exact float code: it runs on every estimate)."""
        n = self.force_direction
        return self.force_sign * (f[0] * n[0] + f[1] * n[1] + f[2] * n[2])  # type: ignore[index]

    def effort_condition(self, efforts: dict[str, float] | None, reference: float | None) -> bool:
        """Whether the effort condition holds for ``efforts`` against the start ``reference`` (%)."""
        if self.effort is None or efforts is None or reference is None:
            return False
        name, threshold = self.effort
        return abs(float(efforts[name]) - reference) > threshold


@dataclass(frozen=True)
class SlowDown(ConfigBase):
    """Approach fast while far, slowly once the estimate starts to rise.

    Once the stop condition's force measure (its axis component, or ``||F||``) exceeds
    ``threshold`` (N, below the stop's threshold) on ``debounce`` consecutive new estimates,
    the move slows to ``speed`` (at the braking acceleration) and stays slow. Noise that
    crosses the lower threshold in free air costs time only, never a false stop. The touch
    itself usually triggers it, so the robot is still decelerating when the stop trips, which
    cuts the peak contact force (figures: ``docs/controllers.md``, ``tests/test_guarded.py``).

    Attributes:
        threshold: force that slows the move (N, > 0).
        speed: the slow speed (same units as ``guarded_move``'s ``speed``, > 0, below it).
        debounce: consecutive new estimates over ``threshold`` (int >= 1).
    """

    threshold: float
    speed: float
    debounce: int = 2

    def __post_init__(self) -> None:
        check_fields(self)
        object.__setattr__(self, "threshold", check_number("SlowDown.threshold", self.threshold, positive=True))
        object.__setattr__(self, "speed", check_number("SlowDown.speed", self.speed, positive=True))
        if self.debounce < 1:
            raise ValueError(f"SlowDown.debounce must be an int >= 1, got {self.debounce!r}")

    def condition_for(self, stop: StopCondition) -> StopCondition:
        """The stop condition's force measure at this lower threshold."""
        if not stop.uses_force:
            raise ValueError("SlowDown needs a stop condition with a force condition (axis or magnitude)")
        return StopCondition(force_axis=stop.force_axis, force_direction=stop.force_direction,
                             force_threshold=self.threshold if stop.force_threshold is not None else None,
                             force_sign=stop.force_sign,
                             magnitude_threshold=self.threshold if stop.magnitude_threshold is not None else None)



__all__ = ["DEFAULT_DEBOUNCE", "SlowDown", "StopCondition"]
