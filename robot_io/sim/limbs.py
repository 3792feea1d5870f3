"""One manikin limb's geometry in the simulated world: a tapered cylinder on the bed (signed
distance and outward normal for contacts) and the grid of dry-erase marker cells over its top,
cleaned where the cloth passes."""

from __future__ import annotations

import bisect
import math

import numpy as np

from .scene import LimbConfig



class LimbGeometry:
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
