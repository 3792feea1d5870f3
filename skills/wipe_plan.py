"""Where to wipe: a limb's lines, as a user measures them on a real robot or the simulation
builds them from its scene (:func:`robot_io.sim.plan_wipe`).

A plan is plain data in the odometry frame (world-fixed: the base moves while wiping), so it
holds whatever the base does between planning and wiping. On a real robot the user writes it
in a YAML file (:meth:`WipePlan.from_yaml`; ``vfts-tasks --plan``), either line by
line or as parallel lines across the limb from one measured start point::

    limb: forearm
    lines:                      # odometry frame, m
      - {start: [0.10, -0.62, 0.74], direction: [1, 0, 0], length: 0.20}
      - {start: [0.30, -0.60, 0.74], direction: [-1, 0, 0], length: 0.20, normal: [0, 0, 1]}

    limb: thigh
    across: {start: [0.05, -0.60, 0.78], direction: [1, 0, 0], lateral_offsets: [-0.03, 0.0, 0.03], length: 0.25}
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from robot_io.util.config import ConfigBase, ConfigError, from_dict, read_yaml, unknown_keys_message
from robot_io.util.validation import check_number, check_vector

#: How far a wiping cloth folded in the Stretch's fingertips reaches below the grasp centre (m):
#: a plan's lines lie on the limb's surface, the cloth's lowest point this far below the grasp
#: centre. Measure the cloth at hand (``CleaningConfig.cloth_reach``); the simulated cloth is a
#: sphere of this radius about the grasp centre.
CLOTH_RADIUS_M = 0.025


def _vector(name: str, value: object, unit: bool = False) -> tuple[float, float, float]:
    """A finite 3-vector as floats (:func:`~robot_io.util.validation.check_vector`); ``unit``: a
    non-zero direction made unit (left as given when it is within 1e-9 of unit length)."""
    v = check_vector(name, value, nonzero=unit)
    if unit:
        n = float(np.linalg.norm(v))
        if abs(n - 1.0) > 1e-9:
            v = v / n
    return (float(v[0]), float(v[1]), float(v[2]))


@dataclass(frozen=True)
class WipeLine(ConfigBase):
    """One line to wipe.

    Attributes:
        start: the point on the limb's top surface where the line begins (odometry frame, m);
            the cloth crosses above it and is lowered onto it from there.
        direction: the wiping direction along the limb (odometry frame; made unit).
        length: the length to cover (m), or None when unknown (the wiper reverses on the
            limb's end by itself); a pass that reverses before ``CleaningConfig.min_wiped`` (80 %)
            of it is resumed.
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
class WipePlan(ConfigBase):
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

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "") -> "WipePlan":
        """A plan from plain data: ``limb`` (optional) and either ``lines`` (a list of
        :class:`WipeLine` mappings: ``start``, ``direction``, optional ``length`` and ``normal``)
        or ``across`` (the arguments of :meth:`across`: ``start``, ``direction``, optional
        ``lateral_offsets`` and ``length``). Odometry frame, m.

        Raises:
            ConfigError: not a mapping, unknown keys (named), neither or both of ``lines`` and
                ``across``, a value of the wrong type.
            ValueError: a value out of range (e.g. a zero direction), named with ``where``.
        """
        prefix = f"{where}: " if where else ""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{prefix}a WipePlan needs a mapping (limb, lines or across), got {type(data).__name__}")
        known = {"limb", "lines", "across"}
        unknown = sorted(str(k) for k in data if k not in known)
        if unknown:
            raise ConfigError(prefix + unknown_keys_message("WipePlan", unknown, known))
        if ("lines" in data) == ("across" in data):
            raise ConfigError(f"{prefix}a WipePlan needs either 'lines' (each line's start and direction) "
                              "or 'across' (one start point, a direction and lateral_offsets), not "
                              f"{'both' if 'lines' in data else 'neither'}")
        limb = data.get("limb", "limb")
        try:
            if "across" in data:
                args = data["across"]
                if not isinstance(args, Mapping):
                    raise ConfigError(f"'across' needs a mapping (start, direction, lateral_offsets, length), "
                                      f"got {type(args).__name__}")
                known_across = {"start", "direction", "lateral_offsets", "length"}
                bad = sorted(str(k) for k in args if k not in known_across)
                if bad:
                    raise ConfigError(unknown_keys_message("WipePlan.across", bad, known_across))
                missing = [k for k in ("start", "direction") if k not in args]
                if missing:
                    raise ConfigError(f"'across' needs {' and '.join(missing)}")
                return cls.across(args["start"], args["direction"], args.get("lateral_offsets", (0.0,)),
                                  length=args.get("length"), limb=limb)
            raw = data["lines"]
            if not isinstance(raw, (list, tuple)):
                raise ConfigError(f"'lines' needs a list of lines, got {type(raw).__name__}")
            lines = []
            for i, line in enumerate(raw):
                for key in ("start", "direction"):
                    if isinstance(line, Mapping) and key not in line:
                        raise ConfigError(f"lines[{i}] needs {key!r}")
                try:
                    lines.append(from_dict(WipeLine, line, where=f"lines[{i}]"))
                except ConfigError:
                    raise
                except ValueError as exc:  # a range check of WipeLine: say which line
                    raise ValueError(f"lines[{i}]: {exc}") from None
            return cls(tuple(lines), limb)
        except (ValueError, TypeError) as exc:
            if not where:
                raise
            kind = ConfigError if isinstance(exc, ConfigError) else type(exc)
            raise kind(f"{prefix}{exc}") from None

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> "WipePlan":
        """A plan from a YAML file (:meth:`from_dict`'s keys; messages name the file).

        Raises:
            FileNotFoundError: no file at ``path``.
            ConfigError, ValueError: as :func:`robot_io.util.config.read_yaml` and :meth:`from_dict`.
        """
        return cls.from_dict(read_yaml(path, "WipePlan"), where=str(path))
