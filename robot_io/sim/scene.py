"""The simulated scene's configuration: the bed, the blanket, the manikin's limbs and their
physical parameters (SI units; why each default is what it is: docs/simulation.md)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..typed_config import ConfigBase, check_fields
from ..validation import check_number

GRAVITY = 9.81
#: Surface names used in :class:`Contact`.
MATTRESS = "mattress"
BLANKET = "blanket"
#: Spheres with this name clean markers.
CLOTH = "cloth"


def _check(owner: str, name: str, value: float, *, positive: bool = False, nonneg: bool = False) -> None:
    """Raise ValueError naming ``owner.name`` unless ``value`` is a finite number (and >0 / >=0)."""
    check_number(f"{owner}.{name}", value, positive=positive, nonneg=nonneg)


@dataclass(frozen=True)
class LimbConfig(ConfigBase):
    """One manikin limb: a truncated cone whose lowest line rests on the mattress.

    ``start``/``end`` are the (x, y) ends of its axis (m, world frame); the axis height at each end
    is ``bed_height + radius`` there. Markers cover axial fractions ``marker_s_min..marker_s_max``
    of the length and angles |phi| <= ``marker_phi_max`` (rad) from straight up; phi > 0 is on the
    side of ``up x (end - start)``.
    """

    name: str
    start: tuple[float, float]
    end: tuple[float, float]
    radius_start: float
    radius_end: float
    marker_s_min: float = 0.1
    marker_s_max: float = 0.9
    marker_phi_max: float = math.radians(50.0)

    def __post_init__(self) -> None:
        check_fields(self)
        o = f"LimbConfig({self.name!r})"
        if not self.name:
            raise ValueError(f"LimbConfig.name must be a non-empty string, got {self.name!r}")
        for attr in ("start", "end"):
            xy = getattr(self, attr)
            object.__setattr__(self, attr, (float(xy[0]), float(xy[1])))
        for attr in ("radius_start", "radius_end", "marker_phi_max", "marker_s_max"):
            _check(o, attr, getattr(self, attr), positive=True)
        _check(o, "marker_s_min", self.marker_s_min, nonneg=True)
        if self.length <= 1e-6:
            raise ValueError(f"{o}: start and end must differ (length {self.length:.3g} m)")
        for ok, name, rule in ((self.marker_s_min < self.marker_s_max <= 1.0, "marker_s_max", "be in (marker_s_min, 1]"),
                               (self.marker_phi_max <= math.pi, "marker_phi_max", "be at most pi rad")):
            if not ok:
                raise ValueError(f"{o}.{name} must {rule}, got {getattr(self, name)}")

    @property
    def length(self) -> float:
        """Horizontal length of the axis (m)."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


def default_limbs() -> tuple[LimbConfig, ...]:
    """The forearm (elbow at x = 0.55 to wrist at 0.30) and thigh (hip -0.05 to knee -0.45)."""
    return (
        LimbConfig("forearm", (0.55, -0.50), (0.30, -0.50), 0.038, 0.030),
        LimbConfig("thigh", (-0.05, -0.58), (-0.45, -0.58), 0.080, 0.060),
    )


#: SceneConfig fields that must be > 0, and those that may be negative (positions); others are >= 0.
_POSITIVE = frozenset({"mattress_stiffness", "skin_stiffness", "tether_stiffness", "bed_height", "friction_v_eps",
                       "wipe_radius", "blanket_mass", "hang_length", "pinch_aperture", "grasp_band_x", "slip_force"})
_SIGNED = frozenset({"bed_x_min", "bed_x_max", "bed_y_min", "bed_y_max", "blanket_foot_x", "blanket_top_x",
                     "cover_target_x"})
#: What the simulator represents, per parameter: (low, high, why). Outside, a scene starts the
#: gripper inside the mattress or gives forces no gripper could survive, so it is refused.
_RANGES: dict[str, tuple[float, float, str]] = {
    "bed_height": (0.2, 1.0, "a bed the Stretch's lift can reach over (m)"),
    "mattress_stiffness": (10.0, 20000.0, "from a soft topper to a hard table, per contact sphere (N/m)"),
    "skin_stiffness": (10.0, 20000.0, "from soft tissue to a rigid limb, per contact sphere (N/m)"),
    "mattress_damping": (0.0, 1000.0, "N·s/m"),
    "skin_damping": (0.0, 1000.0, "N·s/m"),
    "mattress_friction": (0.0, 2.0, "a friction coefficient"),
    "skin_friction": (0.0, 2.0, "a friction coefficient"),
    "blanket_friction": (0.0, 2.0, "a friction coefficient"),
    "blanket_mass": (0.0, 10.0, "a blanket the gripper can pull (kg)"),
    "tether_stiffness": (0.0, 20000.0, "N/m"),
    "blanket_thickness": (0.0, 0.1, "m"),
}


class _class_or_instance_method:
    """Like classmethod, but also passes the instance (or None when called on the class)."""

    def __init__(self, func) -> None:  # type: ignore[no-untyped-def]
        self.func = func
        self.__doc__ = func.__doc__

    def __get__(self, obj, cls):  # type: ignore[no-untyped-def]
        @functools.wraps(self.func)
        def bound(*args, **kwargs):  # type: ignore[no-untyped-def]
            return self.func(cls, obj, *args, **kwargs)

        return bound


@dataclass(frozen=True)
class SceneConfig(ConfigBase):
    """Every parameter of the world (SI units). See the module docstring for the reasons.

    Stiffness in N/m per contact sphere, damping in N·s/m, friction coefficients unitless,
    positions in m (world frame), masses in kg, forces in N, apertures in m. The physical
    parameters are bounded to what the simulator represents (``_RANGES``: e.g. a bed 0.2-1.0 m
    high, stiffness 10-20,000 N/m, friction 0-2, a blanket up to 10 kg); a value outside raises
    ValueError naming it and its range.
    """

    bed_x_min: float = -0.6
    bed_x_max: float = 1.4
    bed_y_min: float = -1.35
    bed_y_max: float = -0.35
    bed_height: float = 0.60
    mattress_stiffness: float = 800.0
    mattress_damping: float = 20.0
    mattress_friction: float = 0.5
    skin_stiffness: float = 1500.0
    skin_damping: float = 20.0
    skin_friction: float = 0.4
    friction_v_eps: float = 1e-3
    limbs: tuple[LimbConfig, ...] = field(default_factory=default_limbs)
    marker_cells_s: int = 40
    marker_cells_phi: int = 24
    clean_force_threshold: float = 2.0
    wipe_radius: float = 0.02
    blanket_foot_x: float = -0.6
    blanket_top_x: float = 0.35
    blanket_thickness: float = 0.005
    blanket_mass: float = 1.0
    blanket_length: float | None = None  # unfolded length from the foot; None: up to cover_target_x
    blanket_slack: float = 0.05
    blanket_friction: float = 0.3
    blanket_drag_fraction: float = 0.3
    hang_length: float = 0.5
    tether_stiffness: float = 300.0
    tether_damping: float = 5.0
    slip_force: float = 30.0
    pinch_aperture: float = 0.02
    release_margin: float = 0.01
    grasp_tolerance: float = 0.01
    grasp_band_x: float = 0.12
    cover_target_x: float = 0.95
    cover_tolerance: float = 0.05

    def __post_init__(self) -> None:
        check_fields(self)
        o = "SceneConfig"
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("limbs", "blanket_length"):
                continue
            if f.name.startswith("marker_cells"):
                if v < 1:
                    raise ValueError(f"{o}.{f.name} must be a positive integer, got {v!r}")
                continue
            _check(o, f.name, v, positive=f.name in _POSITIVE, nonneg=f.name not in _SIGNED)
            if f.name in _RANGES:
                lo, hi, why = _RANGES[f.name]
                if not lo <= v <= hi:
                    raise ValueError(f"{o}.{f.name} = {v:g} is outside what the simulator represents: "
                                     f"[{lo:g}, {hi:g}] ({why})")
        if self.blanket_length is not None:
            _check(o, "blanket_length", self.blanket_length, positive=True)
        for ok, name, rule in (
            (self.blanket_drag_fraction <= 1.0, "blanket_drag_fraction", "be at most 1"),
            (self.bed_x_min < self.bed_x_max, "bed_x_max", "exceed bed_x_min"),
            (self.bed_y_min < self.bed_y_max, "bed_y_max", "exceed bed_y_min"),
            (self.bed_x_min <= self.blanket_foot_x, "blanket_foot_x", "be on the bed (>= bed_x_min)"),
            (self.blanket_foot_x < self.blanket_top_x <= self.bed_x_max, "blanket_top_x",
             "lie in (blanket_foot_x, bed_x_max]"),
            (self.blanket_foot_x < self.cover_target_x <= self.bed_x_max, "cover_target_x",
             "lie in (blanket_foot_x, bed_x_max]"),
        ):
            if not ok:
                raise ValueError(f"{o}.{name} must {rule}, got {getattr(self, name)}")
        names = [limb.name for limb in self.limbs]
        if len(set(names)) != len(names):
            raise ValueError(f"{o}.limbs must hold LimbConfig objects with unique names, got {self.limbs!r}")
        for limb in self.limbs:
            for xy in (limb.start, limb.end):
                if not (self.bed_x_min <= xy[0] <= self.bed_x_max and self.bed_y_min <= xy[1] <= self.bed_y_max):
                    raise ValueError(f"{o}.limbs: {limb.name!r} end {xy} is off the mattress")

    @property
    def tether_length(self) -> float:
        """Distance (m) from the blanket's foot anchor at which the pulled blanket goes taut."""
        length = self.cover_target_x - self.blanket_foot_x if self.blanket_length is None else self.blanket_length
        return float(length + self.blanket_slack)

    @_class_or_instance_method
    def randomized(cls, self: SceneConfig | None, rng: np.random.Generator, base: SceneConfig | None = None
                   ) -> SceneConfig:
        """A perturbed copy of ``base``, deterministic given ``rng``.

        ``SceneConfig.randomized(rng)`` perturbs the default scene, ``SceneConfig.randomized(rng,
        base)`` and ``base.randomized(rng)`` perturb ``base``.

        Uniform perturbations: bed height ±0.05 m, blanket top x ±0.05 m, each limb shifted by
        ±0.03 m in x and in y and both its radii scaled by one factor in [0.9, 1.1].
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        base = base if base is not None else self if self is not None else cls()
        bed_height = base.bed_height + rng.uniform(-0.05, 0.05)
        top_x = base.blanket_top_x + rng.uniform(-0.05, 0.05)
        limbs = []
        for lb in base.limbs:
            dx, dy = rng.uniform(-0.03, 0.03, size=2)
            k = rng.uniform(0.9, 1.1)
            limbs.append(replace(lb, start=(lb.start[0] + dx, lb.start[1] + dy), end=(lb.end[0] + dx, lb.end[1] + dy),
                                 radius_start=lb.radius_start * k, radius_end=lb.radius_end * k))
        return replace(base, bed_height=float(bed_height), blanket_top_x=float(top_x), limbs=tuple(limbs))
