"""The bed-and-manikin world of the simulated Stretch: each physics step turns the gripper's
contact spheres into the forces the world applies to them, and keeps the state of the blanket
and of the limbs' markers. Pure numpy, SI; the model and its parameters: docs/simulation.md."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .contact import Contact, ContactSphere, GripperState, _vec3
from .limbs import LimbGeometry
from .scene import BLANKET, CLOTH, GRAVITY, MATTRESS, SceneConfig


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


class World:
    """Bed, blanket and manikin limbs; :meth:`step` turns gripper spheres into contact forces."""

    def __init__(self, config: SceneConfig | None = None) -> None:
        self.config = SceneConfig() if config is None else config
        if not isinstance(self.config, SceneConfig):
            raise TypeError(f"config must be a SceneConfig, got {type(self.config).__name__}")
        c = self.config
        self._limbs = [LimbGeometry(lc, c.bed_height, c.marker_cells_s, c.marker_cells_phi) for lc in c.limbs]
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

    def _limb(self, name: str) -> LimbGeometry:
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
