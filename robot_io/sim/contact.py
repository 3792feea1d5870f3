"""What the simulated world and the gripper exchange each physics step: the gripper's contact
spheres and state in, the contacts (point, force, normal) out, and their total wrench."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from robot_io.util.validation import check_number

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
        check_number(f"ContactSphere({self.name!r}).radius", self.radius, positive=True)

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
        check_number("GripperState.aperture_m", self.aperture_m, nonneg=True)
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
