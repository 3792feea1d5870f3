"""The bed-and-manikin world of the simulated Stretch: contact forces, blanket and cleaning markers.

The robot is position controlled, so the world does not integrate robot dynamics: each physics
step it turns the gripper's contact spheres (centres, velocities) into the forces the world
applies to them, and keeps the state of the blanket and of the dry-erase markers. Pure numpy, SI.

World frame ("odom"): x forward (the base starts at x = 0 facing +x), y left, z up, origin on the
floor. The arm reaches toward -y, so the bed is on the robot's right: mattress top x in [-0.6, 1.4]
(head of the bed at +x), y in [-1.35, -0.35], at z = ``bed_height``. The manikin lies on its back,
head toward +x; the limbs modelled, ``"forearm"`` and ``"thigh"``, are on the robot's side
(y ≈ -0.5; anatomically its right side, since a supine body with its head at +x has its left at -y).

Contact, per sphere and surface: ``delta = radius - signed_distance``; ``F_n = max(0, k*delta +
c*delta_dot)`` along the outward normal at the closest point; regularized Coulomb friction
``F_t = -mu*F_n*v_t/max(|v_t|, v_eps)``, ``v_eps = 1e-3 m/s``. The world is static. ``k`` is the
EFFECTIVE stiffness per sphere: the surface in series with the soft tendon-driven fingertip
(rubber cup on a spring-steel flexure, about 1-2 kN/m itself). Defaults:

- mattress k = 800 N/m: foam deflects ~1 cm under a ~10 N hand push (~1 kN/m); in series with
  the ~2 kN/m fingertip that gives 600-900 N/m.
- mattress c = 20 N·s/m: foam and rubber are lossy; 1 N extra at a 5 cm/s approach smooths the
  onset of contact without dominating the quasi-static force.
- mattress mu = 0.5: rubber or cotton cloth on a cotton sheet slides at mu ≈ 0.4-0.6.
- skin k = 1500 N/m: vinyl over foam is firmer than the mattress; in series with the fingertip
  it stays below the fingertip's own ~2 kN/m. c = 20 N·s/m (same lossy materials), mu = 0.4 (cloth
  on smooth vinyl slides a little easier than on a sheet).
- blanket: 5 mm thick; it only raises the mattress surface where it lies (same stiffness under
  it); limb contact ignores it. Floor: ignored (no contact off the mattress rectangle).

Blanket grasp: when a closing gripper's aperture drops below ``pinch_aperture`` (2 cm) with every
sphere named ``fingertip*`` within ``grasp_tolerance`` (1 cm) above the blanket top (or pressing
it), at most ``grasp_band_x`` (12 cm) behind its head-side edge in x and anywhere across the bed
in y, the blanket is held; opening past ``pinch_aperture + release_margin`` (3 cm) lets it go.
Closing in the air, off the band, holding the cloth, or lowering an already-closed gripper grasps
nothing. While held, the edge's x follows the grasp point's x (keeping the offset it had at the
grasp); released, the blanket lies where it is. It covers the target when it is not held and its
edge is at or past ``cover_target_x - cover_tolerance``.

Blanket: 1 kg, tucked in at its foot (``blanket_foot_x`` = -0.6, the anchor), head-side edge at
``blanket_top_x`` = 0.35 (the waist) with its head part folded back, so unfolded it reaches the
cover line ``cover_target_x`` = 0.95 (the shoulders): tether length ``L = blanket_length +
blanket_slack`` = 1.55 + 0.05 m, so a corner pulled toward +x goes taut when the edge is at about
the cover line. While held, its load on the gripper (a contact named ``"blanket"`` at the grasp
centre) is: the weight of the lifted part, ``mass*min(1, h/hang_length)*g`` down (``h`` the grasp
point's rise since the grasp, hang_length 0.5 m); the drag of the lying part,
``mu_b*g*m_lying*drag_fraction`` against the horizontal velocity (regularized; at most
0.3*9.81*1*0.3 = 0.88 N, so it never trips a 2.5 N pull threshold alone); and, once the distance
``d`` from the anchor (foot x, grasp y, blanket top) exceeds ``L``, ``T = max(0, k_t*(d - L) +
c_t*d_dot)`` toward the anchor, k_t = 300 N/m (a woven blanket stretched), c_t = 5 N·s/m (0.5 N at
10 cm/s: the taut moment is felt through the stiffness, not a damping jump). A load above
``slip_force`` (30 N, a soft gripper's pinch) pulls the blanket out of the gripper.

Markers: per limb a 40 x 24 grid over its upper surface (10-90 % of the length, |phi| <= 50 deg
from straight up). A cell is cleaned when the contact point of a sphere named ``"cloth"``
pressing the limb with more than ``clean_force_threshold`` (2 N) passes within ``wipe_radius``
(2 cm) of it; the path between consecutive steps is swept, so coarse steps skip no cell.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass, field, fields, replace
from typing import Iterable, Sequence

import numpy as np

from .typed_config import ConfigBase, check_fields
from .validation import check_number

#: Gravitational acceleration (m/s²).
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


def _vec3(name: str, value: object) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (3,) or not math.isfinite(sum(v.tolist())):  # nan/inf anywhere spoils the sum
        raise ValueError(f"{name} must be a finite 3-vector, got {value!r}")
    return v


@dataclass(frozen=True)
class ContactSphere:
    """A sphere of the gripper: ``center`` (m) and ``velocity`` (m/s) in the world, ``radius`` (m)."""

    name: str
    center: np.ndarray
    velocity: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3(f"ContactSphere({self.name!r}).center", self.center))
        object.__setattr__(self, "velocity", _vec3(f"ContactSphere({self.name!r}).velocity", self.velocity))
        _check(f"ContactSphere({self.name!r})", "radius", self.radius, positive=True)

    @classmethod
    def trusted(cls, name: str, center: np.ndarray, velocity: np.ndarray, radius: float) -> "ContactSphere":
        """Build without validation, for a simulator whose inputs are finite by construction."""
        obj = object.__new__(cls)
        obj.__dict__.update(name=name, center=center, velocity=velocity, radius=radius)
        return obj


@dataclass(frozen=True)
class GripperState:
    """The gripper this step: fingertip gap ``aperture_m`` (m), whether it is closing, whether it
    holds the cleaning cloth, and the grasp centre (m) and its velocity (m/s), world frame."""

    aperture_m: float
    closing: bool
    holding_cloth: bool = False
    grasp_center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    grasp_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        _check("GripperState", "aperture_m", self.aperture_m, nonneg=True)
        object.__setattr__(self, "grasp_center", _vec3("GripperState.grasp_center", self.grasp_center))
        object.__setattr__(self, "grasp_velocity", _vec3("GripperState.grasp_velocity", self.grasp_velocity))

    @classmethod
    def trusted(
        cls, aperture_m: float, closing: bool, holding_cloth: bool, grasp_center: np.ndarray, grasp_velocity: np.ndarray
    ) -> "GripperState":
        """Build without validation, for a simulator whose inputs are finite by construction."""
        obj = object.__new__(cls)
        obj.__dict__.update(aperture_m=aperture_m, closing=closing, holding_cloth=holding_cloth,
                            grasp_center=grasp_center, grasp_velocity=grasp_velocity)
        return obj


@dataclass(frozen=True)
class Contact:
    """The force (N, world) the world applies to ``sphere`` at ``point`` (m, world) on the surface.

    ``normal``: outward unit normal; ``normal_force`` (N): its component; ``depth`` (m): penetration.
    The blanket load (``sphere == surface == "blanket"``) acts at the grasp centre; its ``normal`` is
    the force's direction (zero if none), ``normal_force`` its magnitude, ``depth`` 0.
    """

    sphere: str
    surface: str
    point: np.ndarray
    force: np.ndarray
    normal: np.ndarray
    normal_force: float
    depth: float


@dataclass(frozen=True)
class BlanketState:
    """The blanket: grasped now / ever, release time (s) or None, head-side edge x (m), height (m)
    of the grasp point above where it was grasped, tether tension (N, 0 while slack), drag (N),
    total load on the gripper (N, world), whether it slipped out, tether length (m), distance (m)
    from the grasp point to the anchor (nan when not grasped)."""

    grasped: bool
    ever_grasped: bool
    released_at: float | None
    edge_x: float
    lifted_height: float
    tension: float
    drag: float
    force: np.ndarray
    slipped: bool
    tether_length: float
    anchor_distance: float


def total_wrench(contacts: Iterable[Contact], about_point: object) -> np.ndarray:
    """``[F, sum (p_i - about_point) x F_i]`` (N, N·m) of ``contacts`` in the world frame."""
    return wrench_about(contacts, *_vec3("about_point", about_point).tolist())


def wrench_about(contacts: Iterable[Contact], ox: float, oy: float, oz: float) -> np.ndarray:
    """:func:`total_wrench` about the point (``ox``, ``oy``, ``oz``), given as finite floats."""
    fx = fy = fz = tx = ty = tz = 0.0
    for c in contacts:  # plain floats: ~10x faster than np.cross for a handful of contacts
        (px, py, pz), (gx, gy, gz) = c.point.tolist(), c.force.tolist()
        px, py, pz = px - ox, py - oy, pz - oz
        fx, fy, fz = fx + gx, fy + gy, fz + gz
        tx, ty, tz = tx + py * gz - pz * gy, ty + pz * gx - px * gz, tz + px * gy - py * gx
    return np.array([fx, fy, fz, tx, ty, tz])


class _Limb:
    """Precomputed geometry of one limb (axis, taper, bounding box, marker cells)."""

    def __init__(self, cfg: LimbConfig, bed_height: float, n_s: int, n_phi: int) -> None:
        self.name = cfg.name
        r0, r1 = float(cfg.radius_start), float(cfg.radius_end)
        a = np.array([cfg.start[0], cfg.start[1], bed_height + r0])
        b = np.array([cfg.end[0], cfg.end[1], bed_height + r1])
        axis = b - a
        self.length = float(np.linalg.norm(axis))
        u = axis / self.length
        self.a, self.u, self.r0, self.r1 = a.tolist(), u.tolist(), r0, r1
        side = math.hypot(self.length, r1 - r0)
        self.e_t, self.e_r = self.length / side, (r1 - r0) / side  # side segment direction in (t, rho)
        self.n_t, self.n_r = -self.e_r, self.e_t  # its outward normal
        self.side = side
        up = np.array([0.0, 0.0, 1.0]) - u[2] * u
        up /= np.linalg.norm(up)
        self.up = up.tolist()
        lat = np.cross(up, u)
        rmax = max(r0, r1)
        self.box = (min(a[0], b[0]) - rmax, max(a[0], b[0]) + rmax, min(a[1], b[1]) - rmax,
                    max(a[1], b[1]) + rmax, bed_height - 1e-3, bed_height + 2 * rmax + 1e-3)
        s = (cfg.marker_s_min + (np.arange(n_s) + 0.5) * (cfg.marker_s_max - cfg.marker_s_min) / n_s) * self.length
        phi = ((2 * np.arange(n_phi) + 1) / n_phi - 1.0) * cfg.marker_phi_max  # cell centres
        rad = r0 + (r1 - r0) * s / self.length
        radial = np.cos(phi)[:, None] * up + np.sin(phi)[:, None] * lat  # (n_phi, 3)
        self.cells = a + s[:, None, None] * u + rad[:, None, None] * radial[None]  # (n_s, n_phi, 3)
        self.cell_s = s.tolist()
        self.cleaned = np.zeros((n_s, n_phi), dtype=bool)
        self.prev_wipe: tuple[float, float, float, float] | None = None

    def signed_distance(self, px: float, py: float, pz: float) -> tuple[float, float, float, float, float]:
        """Signed distance (m, <0 inside) from a point to the cone, outward normal, axial coordinate (m)."""
        ax, ay, az = self.a
        ux, uy, uz = self.u
        wx, wy, wz = px - ax, py - ay, pz - az
        t = wx * ux + wy * uy + wz * uz
        qx, qy, qz = wx - t * ux, wy - t * uy, wz - t * uz
        rho = math.sqrt(qx * qx + qy * qy + qz * qz)
        qx, qy, qz = (qx / rho, qy / rho, qz / rho) if rho > 1e-12 else self.up
        length, r0, r1 = self.length, self.r0, self.r1
        # side segment from (0, r0) to (L, r1) in the (t, rho) half-plane
        tau = min(max(t * self.e_t + (rho - r0) * self.e_r, 0.0), self.side)
        st, sr = t - tau * self.e_t, rho - (r0 + tau * self.e_r)
        d_side = math.hypot(st, sr)
        if 0.0 <= t <= length and rho <= r0 + (r1 - r0) * t / length:  # inside: nearest face
            depth, nt, nr = -(st * self.n_t + sr * self.n_r), self.n_t, self.n_r
            if t < depth:
                depth, nt, nr = t, -1.0, 0.0
            if length - t < depth:
                depth, nt, nr = length - t, 1.0, 0.0
            sd = -depth
        else:
            sd, dt_, dr_ = d_side, st, sr
            if t < 0.0 or t > length:  # flat end caps
                ct = 0.0 if t < 0.0 else length
                cr = min(rho, r0 if t < 0.0 else r1)
                d_cap = math.hypot(t - ct, rho - cr)
                if d_cap < sd:
                    sd, dt_, dr_ = d_cap, t - ct, rho - cr
            nt, nr = (dt_ / sd, dr_ / sd) if sd > 1e-12 else (self.n_t, self.n_r)
        return sd, nt * ux + nr * qx, nt * uy + nr * qy, nt * uz + nr * qz, t

    def wipe(self, p: tuple[float, float, float], radius: float) -> None:
        """Clean the cells within ``radius`` (m) of the path from the previous wipe point to ``p``."""
        ax, ay, az = self.a
        ux, uy, uz = self.u
        s = (p[0] - ax) * ux + (p[1] - ay) * uy + (p[2] - az) * uz
        prev = self.prev_wipe
        s_lo, s_hi = (min(s, prev[3]), max(s, prev[3])) if prev is not None else (s, s)
        i0 = bisect.bisect_left(self.cell_s, s_lo - radius)
        i1 = bisect.bisect_right(self.cell_s, s_hi + radius)
        self.prev_wipe = (p[0], p[1], p[2], s)
        if i0 >= i1:
            return
        w = self.cells[i0:i1] - np.array(p)
        if prev is not None:
            d = (prev[0] - p[0], prev[1] - p[1], prev[2] - p[2])
            dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            # sweep the segment only for long moves: discs 1/4 radius apart already leave no gap
            # wider than 0.16 mm at the edge of the path
            if dd > (0.25 * radius) ** 2:
                dv = np.array(d)
                lam = np.minimum(np.maximum((w @ dv) / dd, 0.0), 1.0)
                w = w - lam[..., None] * dv
        self.cleaned[i0:i1] |= np.einsum("ijk,ijk->ij", w, w) <= radius * radius


class World:
    """Bed, blanket and manikin limbs; :meth:`step` turns gripper spheres into contact forces."""

    def __init__(self, config: SceneConfig | None = None) -> None:
        self.config = SceneConfig() if config is None else config
        if not isinstance(self.config, SceneConfig):
            raise TypeError(f"config must be a SceneConfig, got {type(self.config).__name__}")
        c = self.config
        self._limbs = [_Limb(lc, c.bed_height, c.marker_cells_s, c.marker_cells_phi) for lc in c.limbs]
        self._by_name = {limb.name: limb for limb in self._limbs}
        self._mattress = (c.mattress_stiffness, c.mattress_damping, c.mattress_friction)
        self._skin = (c.skin_stiffness, c.skin_damping, c.skin_friction)
        self.reset()

    # ---------------------------------------------------------------- state
    def reset(self) -> None:
        """Put the blanket back where it started and clear every marker cleaning."""
        self._edge_x = float(self.config.blanket_top_x)
        self._grasped = self._ever_grasped = self._slipped = False
        self._released_at: float | None = None
        self._prev_aperture = math.inf
        self._offset = self._z_rest = 0.0
        self._anchor = (0.0, 0.0, 0.0)
        self._load = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.nan)  # force xyz, tension, drag, lift h, distance
        self.reset_markers()

    def reset_markers(self) -> None:
        """Mark every marker cell of every limb dirty again."""
        for limb in self._limbs:
            limb.cleaned[:] = False
            limb.prev_wipe = None

    @property
    def tether_length(self) -> float:
        """Anchor-to-grasp distance (m) beyond which the blanket pulls back."""
        return self.config.tether_length

    def _limb(self, name: str) -> _Limb:
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"unknown limb {name!r}; expected one of {', '.join(self._by_name)}") from None

    def cleaned_fraction(self, name: str) -> float:
        """Fraction (0..1) of ``name``'s marker cells cleaned so far."""
        return float(self._limb(name).cleaned.mean())

    def cleaned_cells(self, name: str) -> np.ndarray:
        """Copy of ``name``'s boolean cell grid, shape (marker_cells_s, marker_cells_phi)."""
        return self._limb(name).cleaned.copy()

    def marker_cells(self, name: str) -> np.ndarray:
        """World positions (m) of ``name``'s cell centres, shape (marker_cells_s, marker_cells_phi, 3)."""
        return self._limb(name).cells.copy()

    def blanket_cover_x(self) -> float:
        """Current x (m) of the blanket's head-side edge."""
        return self._edge_x

    @property
    def blanket_grasped(self) -> bool:
        """Whether the gripper holds the blanket now (cheaper than :meth:`blanket_state`)."""
        return self._grasped

    def blanket_state(self) -> BlanketState:
        """A snapshot of the blanket (see :class:`BlanketState`)."""
        fx, fy, fz, tension, drag, h, dist = self._load
        return BlanketState(
            grasped=self._grasped, ever_grasped=self._ever_grasped, released_at=self._released_at,
            edge_x=self._edge_x, lifted_height=h, tension=tension, drag=drag, force=np.array([fx, fy, fz]),
            slipped=self._slipped, tether_length=self.tether_length, anchor_distance=dist,
        )

    def blanket_covers_target(self) -> bool:
        """True when the blanket lies on the bed (not held) with its edge at the cover line or past it."""
        c = self.config
        return (not self._grasped) and self._edge_x >= c.cover_target_x - c.cover_tolerance

    def surface_height(self, x: float, y: float) -> float:
        """Height (m) of the top of whatever is under (x, y): limb, blanket, mattress; 0 (floor) off the bed."""
        c = self.config
        if not (c.bed_x_min <= x <= c.bed_x_max and c.bed_y_min <= y <= c.bed_y_max):
            return 0.0
        z = c.bed_height + (c.blanket_thickness if c.blanket_foot_x <= x <= self._edge_x else 0.0)
        for limb in self._limbs:
            ax, ay, az = limb.a
            ux, uy, uz = limb.u
            hn = math.hypot(ux, uy)
            t = ((x - ax) * ux + (y - ay) * uy) / hn  # horizontal axial coordinate
            if not 0.0 <= t <= limb.length * hn:
                continue
            lat = abs((x - ax) * uy - (y - ay) * ux) / hn
            r = limb.r0 + (limb.r1 - limb.r0) * t / (limb.length * hn)
            if lat < r:
                z = max(z, az + uz * t / hn + math.sqrt(r * r - lat * lat))
        return z

    def attach_blanket(self, grasp_center: object) -> None:
        """Start holding the blanket at ``grasp_center`` (m), as the paper's covering trials begin.

        The edge keeps its offset from the grasp point; the next step with an open gripper lets go.
        """
        c = self.config
        self._grasp(_vec3("grasp_center", grasp_center), c.bed_height + c.blanket_thickness)

    def _grasp(self, g: np.ndarray, z_rest: float) -> None:
        c = self.config
        gx, gy, _ = g.tolist()
        self._grasped = self._ever_grasped = True
        self._slipped = False
        self._released_at = None
        self._offset = self._edge_x - gx
        self._anchor = (c.blanket_foot_x, gy, c.bed_height + c.blanket_thickness)
        self._z_rest = z_rest

    def _can_grasp(self, spheres: Sequence[ContactSphere], gripper: GripperState) -> bool:
        c = self.config
        tips = [(s.center.tolist(), s.radius) for s in spheres if s.name.startswith("fingertip")]
        if not tips:
            tips = [(gripper.grasp_center.tolist(), 0.0)]
        top = c.bed_height + c.blanket_thickness
        return all(
            max(self._edge_x - c.grasp_band_x, c.blanket_foot_x) <= x <= self._edge_x + r
            and c.bed_y_min <= y <= c.bed_y_max + r and z - r - top <= c.grasp_tolerance
            for (x, y, z), r in tips
        )

    # ---------------------------------------------------------------- step
    def step(self, t: float, dt: float, spheres: Sequence[ContactSphere], gripper: GripperState) -> list[Contact]:
        """Advance blanket and markers one physics step (ending at ``t`` s, ``dt`` s long); return contacts.

        ``spheres``: the gripper's contact spheres (world frame); every force returned is the force
        the world applies to the gripper (N, world); a held blanket adds an entry ``"blanket"``.
        """
        if not dt > 0.0 or not math.isfinite(dt):
            raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
        c = self.config
        x0, x1, y0, y1, h = c.bed_x_min, c.bed_x_max, c.bed_y_min, c.bed_y_max, c.bed_height
        bx0, bx1, th = c.blanket_foot_x, self._edge_x, c.blanket_thickness
        contacts: list[Contact] = []
        wiped: set[int] = set()
        for s in spheres:
            (cx, cy, cz), v, rad = s.center.tolist(), s.velocity.tolist(), s.radius
            if x0 <= cx <= x1 and y0 <= cy <= y1:
                top = h + th if bx0 <= cx <= bx1 else h
                if rad > cz - top:
                    self._contact(contacts, s.name, MATTRESS, cx, cy, cz, cz - top, 0.0, 0.0, 1.0, rad, v, self._mattress)
            for i, limb in enumerate(self._limbs):
                bxa, bxb, bya, byb, bza, bzb = limb.box
                if cx < bxa - rad or cx > bxb + rad or cy < bya - rad or cy > byb + rad or cz > bzb + rad or cz < bza - rad:
                    continue
                sd, nx, ny, nz, _ = limb.signed_distance(cx, cy, cz)
                if rad > sd:
                    con = self._contact(contacts, s.name, limb.name, cx, cy, cz, sd, nx, ny, nz, rad, v, self._skin)
                    if s.name == CLOTH and con.normal_force > c.clean_force_threshold and i not in wiped:
                        limb.wipe(con.point.tolist(), c.wipe_radius)
                        wiped.add(i)
        for i, limb in enumerate(self._limbs):
            if i not in wiped:
                limb.prev_wipe = None
        blanket = self._step_blanket(t, spheres, gripper)
        if blanket is not None:
            contacts.append(blanket)
        return contacts

    def _contact(self, out: list[Contact], sphere: str, surface: str, cx: float, cy: float, cz: float, sd: float,
                 nx: float, ny: float, nz: float, rad: float, v: list[float], kcm: tuple[float, float, float]) -> Contact:
        """Append the spring-damper + friction contact of a sphere at signed distance ``sd`` (m)."""
        k, damp, mu = kcm
        vx, vy, vz = v
        vn = vx * nx + vy * ny + vz * nz
        fn = max(0.0, k * (rad - sd) - damp * vn)
        tx, ty, tz = vx - vn * nx, vy - vn * ny, vz - vn * nz
        sc = mu * fn / max(math.sqrt(tx * tx + ty * ty + tz * tz), self.config.friction_v_eps)
        con = Contact(sphere, surface, np.array([cx - sd * nx, cy - sd * ny, cz - sd * nz]),
                      np.array([fn * nx - sc * tx, fn * ny - sc * ty, fn * nz - sc * tz]), np.array([nx, ny, nz]),
                      fn, rad - sd)
        out.append(con)
        return con

    def _step_blanket(self, t: float, spheres: Sequence[ContactSphere], gripper: GripperState) -> Contact | None:
        c = self.config
        ap, prev_ap = gripper.aperture_m, self._prev_aperture
        self._prev_aperture = ap
        if not self._grasped:
            if (gripper.closing and ap < c.pinch_aperture <= prev_ap and not gripper.holding_cloth
                    and self._can_grasp(spheres, gripper)):
                self._grasp(gripper.grasp_center, float(gripper.grasp_center[2]))
            else:
                return None
        elif ap > c.pinch_aperture + c.release_margin and not gripper.closing:
            self._release(t)
            return None
        gx, gy, gz = gripper.grasp_center.tolist()
        vx, vy, vz = gripper.grasp_velocity.tolist()
        self._edge_x = min(max(gx + self._offset, c.blanket_foot_x), c.bed_x_max)
        lift_h = max(0.0, gz - self._z_rest)
        m_lift = c.blanket_mass * min(1.0, lift_h / c.hang_length)
        drag_k = c.blanket_friction * GRAVITY * (c.blanket_mass - m_lift) * c.blanket_drag_fraction
        vh = math.hypot(vx, vy)
        sc = drag_k / max(vh, c.friction_v_eps)
        fx, fy, fz, drag = -sc * vx, -sc * vy, -m_lift * GRAVITY, sc * vh
        ax, ay, az = self._anchor
        dx, dy, dz = gx - ax, gy - ay, gz - az
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        tension = 0.0
        if dist > self.tether_length:
            ddot = (dx * vx + dy * vy + dz * vz) / dist
            tension = max(0.0, c.tether_stiffness * (dist - self.tether_length) + c.tether_damping * ddot)
            fx, fy, fz = fx - tension * dx / dist, fy - tension * dy / dist, fz - tension * dz / dist
        mag = math.sqrt(fx * fx + fy * fy + fz * fz)
        self._load = (fx, fy, fz, tension, drag, lift_h, dist)
        if mag > c.slip_force:
            self._slipped = True
            self._release(t)
            return None
        n = np.array([fx, fy, fz]) / mag if mag > 0.0 else np.zeros(3)
        return Contact(BLANKET, BLANKET, gripper.grasp_center.copy(), np.array([fx, fy, fz]), n, mag, 0.0)

    def _release(self, t: float) -> None:
        self._grasped = False
        self._released_at = float(t)
        self._load = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.nan)
