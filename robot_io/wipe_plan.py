"""Where to wipe: a limb's lines, as a user measures them on a real robot or the simulation
builds them from its scene (:func:`robot_io.sim.plan_wipe`).

A plan is plain data in the odometry frame (world-fixed: the base moves while wiping), so it
holds whatever the base does between planning and wiping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import check_number, check_vector

#: How far the wiping cloth reaches below the grasp centre (m): the simulated cloth is a sphere
#: of this radius there; a folded cloth in the Stretch's fingertips reaches about as far.
CLOTH_RADIUS_M = 0.025


def _vector(name: str, value: object, unit: bool = False) -> tuple[float, float, float]:
    """A finite 3-vector as floats (:func:`~robot_io.validation.check_vector`); ``unit``: a
    non-zero direction made unit (left as given when it is within 1e-9 of unit length)."""
    v = check_vector(name, value, nonzero=unit)
    if unit:
        n = float(np.linalg.norm(v))
        if abs(n - 1.0) > 1e-9:
            v = v / n
    return (float(v[0]), float(v[1]), float(v[2]))


@dataclass(frozen=True)
class WipeLine:
    """One line to wipe.

    Attributes:
        start: the point on the limb's top surface where the line begins (odometry frame, m);
            the cloth crosses above it and is lowered onto it from there.
        direction: the wiping direction along the limb (odometry frame; made unit).
        length: the length to cover (m), or None when unknown (the wiper reverses on the
            limb's end by itself); a pass that reverses before 80 % of it is resumed.
        normal: the limb's surface normal under the line (odometry frame; made unit):
            straight up for a limb lying on a bed when nothing better is known.
    """

    start: tuple[float, float, float]
    direction: tuple[float, float, float]
    length: float | None = None
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vector("WipeLine.start", self.start))
        object.__setattr__(self, "direction", _vector("WipeLine.direction", self.direction, unit=True))
        object.__setattr__(self, "normal", _vector("WipeLine.normal", self.normal, unit=True))
        if self.length is not None:
            object.__setattr__(self, "length", check_number("WipeLine.length", self.length, positive=True))


@dataclass(frozen=True)
class WipePlan:
    """The lines to wipe on one limb, in order (consecutive lines usually alternate direction).

    Attributes:
        lines: at least one :class:`WipeLine`.
        limb: a name for logs (e.g. ``"forearm"``).
    """

    lines: tuple[WipeLine, ...]
    limb: str = "limb"

    def __post_init__(self) -> None:
        lines = tuple(self.lines)
        if not lines:
            raise ValueError("a WipePlan needs at least one line")
        for i, line in enumerate(lines):
            if not isinstance(line, WipeLine):
                raise TypeError(f"WipePlan.lines[{i}] must be a WipeLine, got {type(line).__name__}")
        if not isinstance(self.limb, str) or not self.limb:
            raise ValueError(f"WipePlan.limb must be a non-empty name, got {self.limb!r}")
        object.__setattr__(self, "lines", lines)

    @classmethod
    def across(cls, start: object, direction: object, lateral_offsets: object = (0.0,), *,
               length: float | None = None, limb: str = "limb") -> "WipePlan":
        """Parallel lines from one measured start point on the limb's top (odometry frame, m),
        shifted across the limb by ``lateral_offsets`` (m, along ``z x direction``, horizontal),
        alternating direction, each with the normal straight up."""
        s = np.asarray(_vector("start", start))
        d = np.asarray(_vector("direction", direction, unit=True))
        lateral = np.cross([0.0, 0.0, 1.0], d)
        offsets = [check_number(f"lateral_offsets[{i}]", o) for i, o in enumerate(lateral_offsets)]  # type: ignore[arg-type]
        if not offsets:
            raise ValueError("lateral_offsets must hold at least one offset (m)")
        return cls(tuple(WipeLine(tuple(s + o * lateral), tuple(d if i % 2 == 0 else -d), length)  # type: ignore[arg-type]
                         for i, o in enumerate(offsets)), limb)
