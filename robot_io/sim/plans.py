"""A wipe plan from the simulated scene: the lines a person would lay out over a limb's marker."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .mock import MockStretch
from skills.wipe_plan import CLOTH_RADIUS_M, WipeLine, WipePlan


def plan_wipe(robot: MockStretch, limb: str, lateral_offsets: Sequence[float] | None = None) -> WipePlan:
    """Lines over ``limb``'s marker, side by side, one pass each, alternating ends.

    Each line starts just inside one end of the marked region on the limb's top (odometry
    frame), runs the marked length along the limb's axis, and carries the cross-section's
    normal at its offset. ``lateral_offsets`` (m, across the limb, cloth centre) default to as
    many strips as the limb's thickest end needs to cover the marker, the top first.

    Raises:
        ValueError: an unknown limb (naming the scene's limbs).
    """
    limbs = {l.name: l for l in robot.scene.limbs}
    if limb not in limbs:
        raise ValueError(f"unknown limb {limb!r}; the scene has {', '.join(limbs)}")
    cfg = limbs[limb]
    a = np.array([*cfg.start, 0.0])
    b = np.array([*cfg.end, 0.0])
    axis = (b - a) / np.linalg.norm(b - a)
    lateral = np.cross([0.0, 0.0, 1.0], axis)
    radius = 0.5 * (cfg.radius_start + cfg.radius_end)
    top = robot.scene.bed_height + 2 * radius
    offsets = lateral_offsets
    if offsets is None:
        # as many strips as the thickest end needs (there a strip's arc spans the least
        # angle), placed at the mean radius
        n = strip_count(max(cfg.radius_start, cfg.radius_end), cfg.marker_phi_max, robot.scene.wipe_radius)
        offsets = lateral_offsets_for(radius, cfg.marker_phi_max, robot.scene.wipe_radius, n)
    length = float(np.linalg.norm(b - a))
    ends = (cfg.marker_s_min * length, cfg.marker_s_max * length)
    surface = np.array([0.0, 0.0, top])
    lines = []
    for i, o in enumerate(offsets):
        s_start = ends[0] if i % 2 == 0 else ends[1]
        sign = 1.0 if i % 2 == 0 else -1.0
        phi = math.asin(max(-1.0, min(1.0, o / (radius + CLOTH_RADIUS_M))))
        normal = math.cos(phi) * np.array([0.0, 0.0, 1.0]) + math.sin(phi) * lateral
        lines.append(WipeLine(tuple(a + s_start * axis + o * lateral + surface), tuple(sign * axis),  # type: ignore[arg-type]
                              ends[1] - ends[0], tuple(normal)))  # type: ignore[arg-type]
    return WipePlan(tuple(lines), limb)


def strip_count(radius: float, phi_max: float, wipe_radius: float) -> int:
    """How many cleaned strips (± ``wipe_radius`` of arc around each contact) cover the marker's
    ±``phi_max`` (rad) on a limb of ``radius`` (m), overlapping by a fifth."""
    half = wipe_radius / radius  # rad of arc each strip cleans either side of its contact
    return max(1, math.ceil(2 * phi_max / (1.6 * half)))


def lateral_offsets_for(radius: float, phi_max: float, wipe_radius: float, n: int | None = None) -> list[float]:
    """Cloth-centre offsets (m) across a limb of ``radius`` for ``n`` cleaned strips (default
    :func:`strip_count` at ``radius``) spread over the marker's ±``phi_max`` (rad), the top
    first, then alternately outward."""
    half = wipe_radius / radius
    if n is None:
        n = strip_count(radius, phi_max, wipe_radius)
    span = max(0.0, phi_max - 0.6 * half)
    phis = [0.0] if n == 1 else list(np.linspace(-span, span, n))
    order = sorted(phis, key=abs)
    return [(radius + CLOTH_RADIUS_M) * math.sin(p) for p in order]
