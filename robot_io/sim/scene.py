"""The simulated scene's configuration: the bed, the blanket, the manikin's limbs and their
physical parameters (SI units; why each default is what it is: docs/simulation.md)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..specs import stretch_joint_specs
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

GRAVITY = 9.81
#: Surface names used in :class:`Contact`.
MATTRESS = "mattress"
BLANKET = "blanket"
#: Spheres with this name clean markers.
CLOTH = "cloth"


def _check(owner: str, name: str, value: float, *, positive: bool = False, nonneg: bool = False) -> None:
    """Raise ValueError naming ``owner.name`` unless ``value`` is a finite number (and >0 / >=0)."""
    check_number(f"{owner}.{name}", value, positive=positive, nonneg=nonneg)


def _check_range(owner: str, name: str, value: float, bounds: tuple[float, float, str]) -> None:
    """Raise ValueError naming ``owner.name``, its value, the range and why, unless ``value``
    lies in ``bounds`` = (low, high, why): what the simulator represents."""
    lo, hi, why = bounds
    if not lo <= value <= hi:
        raise ValueError(f"{owner}.{name} = {value:g} is outside what the simulator represents: "
                         f"[{lo:g}, {hi:g}] ({why})")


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
        for attr in ("radius_start", "radius_end"):
            _check_range(o, attr, getattr(self, attr), LIMB_RADIUS_RANGE)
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
#: The lift's highest position (m), :func:`robot_io.specs.stretch_joint_specs` (stretch_body's 1.1 m).
LIFT_MAX_M = stretch_joint_specs()["lift"].upper
#: How far above the bed height the simulated Stretch's default start holds the lift (m):
#: :data:`robot_io.sim.mock_config.DEFAULT_START`'s 0.80 m lift for its 0.60 m bed, moved with the bed.
START_LIFT_OVER_BED_M = 0.20
#: Layers of blanket the fingertips pinch when they grasp its edge (the gripper closes on
#: this many thicknesses, :class:`~robot_io.sim.mock.MockStretch`).
PINCHED_LAYERS = 2
#: What the bounds on contact stiffness and damping are sized with: the physics step (s,
#: :class:`~robot_io.sim.mock_config.MockConfig`'s default), the fastest approach to a surface that the
#: skills then press (m/s: the wiper's 1.5 cm/s; the grasp's descent slows to 0.75 cm/s) and
#: their contact threshold (N: the grasp's 3 N).
BOUNDS_STEP_S = 0.01
BOUNDS_APPROACH_M_S = 0.015
BOUNDS_CONTACT_N = 3.0
#: Stiffest contact (N/m) whose onset the step still shows: one step of the approach (0.15 mm)
#: then adds the whole contact threshold; stiffer, a contact is all or nothing from one step to
#: the next (a 1e9 N/m mattress gives 150 kN in one step).
STIFFNESS_MAX = BOUNDS_CONTACT_N / (BOUNDS_APPROACH_M_S * BOUNDS_STEP_S)
#: Softest contact (N/m): the contact threshold is met 3 cm into the surface, the forearm's
#: radius; softer, the fingertip sinks through a limb before any skill feels it.
STIFFNESS_MIN = BOUNDS_CONTACT_N / 0.03
#: Most damping (N·s/m): at the approach speed the damping alone is the contact threshold.
DAMPING_MAX = BOUNDS_CONTACT_N / BOUNDS_APPROACH_M_S



def _contact_stiffness(inside: str) -> tuple[float, float, str]:
    """The bounds of a contact's stiffness (N/m per contact sphere) and why, for the ``inside`` of
    a surface or a limb."""
    return (STIFFNESS_MIN, STIFFNESS_MAX,
            f"N/m per contact sphere: stiffer, one {BOUNDS_STEP_S * 1000:g} ms physics step at "
            f"{BOUNDS_APPROACH_M_S * 100:g} cm/s jumps the force past the {BOUNDS_CONTACT_N:g} N contact "
            f"threshold; softer, that threshold lies 3 cm inside the {inside}")


#: The bounds of a contact's damping (N·s/m) and why.
_CONTACT_DAMPING = (0.0, DAMPING_MAX, f"N·s/m: more, the damping alone at {BOUNDS_APPROACH_M_S * 100:g} cm/s "
                                      f"exceeds the {BOUNDS_CONTACT_N:g} N contact threshold")

#: What the simulator represents, per parameter: (low, high, why). Outside, a scene starts the
#: gripper inside the mattress or gives forces no gripper could survive, so it is refused with
#: the name, the value, the range and the reason (docs/simulation.md, "Bounds").
_RANGES: dict[str, tuple[float, float, str]] = {
    "bed_height": (0.2, LIFT_MAX_M - START_LIFT_OVER_BED_M,
                   f"m: the default start holds the lift {START_LIFT_OVER_BED_M:g} m above the bed, and the lift "
                   f"reaches {LIFT_MAX_M:g} m; below 0.2 m the mattress is under the arm's lowest height (0.195 m)"),
    "mattress_stiffness": _contact_stiffness("surface"),
    "skin_stiffness": _contact_stiffness("limb"),
    "mattress_damping": _CONTACT_DAMPING,
    "skin_damping": _CONTACT_DAMPING,
    "mattress_friction": (0.0, 2.0, "a friction coefficient: cloth and rubber on a sheet slide at 0.4-0.6"),
    "skin_friction": (0.0, 2.0, "a friction coefficient: cloth and rubber on vinyl slide at 0.3-0.6"),
    "blanket_friction": (0.0, 2.0, "a friction coefficient: a blanket on a sheet slides at 0.2-0.5"),
    "blanket_mass": (0.0, 10.0, "kg: a heavy duvet is 2-3 kg; 10 kg hung from the gripper is 98 N"),
    "tether_stiffness": (10.0, STIFFNESS_MAX,
                         f"N/m: stiffer, one {BOUNDS_STEP_S * 1000:g} ms step of a 5 cm/s pull on the taut blanket "
                         "adds 10 N, a third of the default 30 N slip force; softer, it holds the blanket back by "
                         "less than 20 N across the whole 2 m bed"),
    "tether_damping": (0.0, DAMPING_MAX, "N·s/m: more, the damping alone at a 5 cm/s pull exceeds 10 N"),
}
#: A limb's radius (m) at either end: (low, high, why), as :data:`_RANGES`.
LIMB_RADIUS_RANGE: tuple[float, float, str] = (
    0.01, 0.15, "m: thinner than the gripper's 12 mm fingertips it is no limb to wipe; an adult's thigh is "
                "6-9 cm, 15 cm nearly twice that")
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
    parameters are bounded to what the simulator represents (``_RANGES``, and the blanket's and
    limbs' sizes against the gripper and the bed; docs/simulation.md, "Bounds"): e.g. a bed
    0.2-0.9 m high (the lift's reach above the default start), contact stiffness 100-20,000 N/m
    (the physics step), damping up to 200 N·s/m, friction 0-2, a blanket up to 10 kg. A value
    outside raises ValueError naming it, its value, the range and why.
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
                _check_range(o, f.name, v, _RANGES[f.name])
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
        held = PINCHED_LAYERS * self.blanket_thickness
        if held > self.pinch_aperture + self.release_margin:
            raise ValueError(f"{o}.blanket_thickness = {self.blanket_thickness:g} is outside what the simulator "
                             f"represents: a held blanket is pinched to {PINCHED_LAYERS} layers ({held:g} m), which "
                             f"must stay within pinch_aperture + release_margin "
                             f"({self.pinch_aperture + self.release_margin:g} m) or the gripper lets go at once")
        bed_length = self.bed_x_max - self.bed_x_min
        if self.hang_length > bed_length:
            raise ValueError(f"{o}.hang_length = {self.hang_length:g} is outside what the simulator represents: "
                             f"(0, {bed_length:g}] (m: the blanket hangs from the gripper by at most the bed's length)")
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
