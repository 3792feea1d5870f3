"""Cartesian motion of the grasp centre through ``base_x``, ``lift`` and ``arm``.

The three joints are prismatic and the wrist and base rotation are held while the
controllers use them, so the 3x3 linear block of the grasp centre's Jacobian (rotated into
the base frame) maps joint displacements to base-frame displacements; its pseudo-inverse maps
back. At base_theta 0 and any wrist pose: x -> base_x, z -> lift, -y -> arm.
"""

from __future__ import annotations

import numpy as np

from robot_io import JOINTS, RobotStatus, StretchDriver

from .vectors import check_vector

#: The joints a Cartesian motion moves (the wrist and base rotation are held).
CARTESIAN_JOINTS: tuple[str, ...] = ("base_x", "lift", "arm")


def cartesian_block(robot: StretchDriver, status: RobotStatus) -> np.ndarray:
    """The 3x3 map from ``base_x``, ``lift``, ``arm`` displacements (m) to the grasp centre's
    displacement in the base frame (m) at ``status``: the linear rows of the local grasp-frame
    Jacobian, columns of those joints, rotated into the base frame."""
    pose, jac = robot.kinematics.fk_and_jacobian(status, "grasp_center")
    cols = [JOINTS.index(j) for j in CARTESIAN_JOINTS]
    return pose.rotation @ jac[:3, cols]


def solve_cartesian(block: np.ndarray, displacement: np.ndarray) -> np.ndarray:
    """Joint displacements (m, order :data:`CARTESIAN_JOINTS`) that move the grasp centre by
    ``displacement`` (base frame, m, or a rate in m/s giving joint rates): the pseudo-inverse
    of ``block`` (:func:`cartesian_block`) times it, the least-squares answer where the block
    cannot reach it."""
    return np.linalg.pinv(block) @ displacement


def cartesian_to_joints(robot: StretchDriver, status: RobotStatus, displacement: object) -> dict[str, float]:
    """Joint displacements of ``base_x``, ``lift``, ``arm`` (m) that move the grasp centre by
    ``displacement`` (base frame, m, a 3-vector), with the wrist and base rotation held.

    Raises:
        ValueError: a displacement that is not a finite 3-vector.
    """
    dq = solve_cartesian(cartesian_block(robot, status), check_vector("displacement", displacement))
    return {j: float(v) for j, v in zip(CARTESIAN_JOINTS, dq)}


__all__ = ["CARTESIAN_JOINTS", "cartesian_block", "cartesian_to_joints", "solve_cartesian"]
