"""The wipe's motion: a base-frame step of the law becomes ``base_x``, ``lift`` and ``arm``
motion through the grasp centre's Jacobian (:func:`~controllers.cartesian.cartesian_to_joints`;
the wrist is held), kept above the minimum height and off the joints' soft limits, and
commanded to cruise for one period."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from robot_io import RobotStatus, StretchDriver

from .cartesian import cartesian_to_joints
from .wiping_law import WipingStep

#: The joints a pass keeps ``joint_margin`` away from their soft limits (``base_x`` has none
#: that a wipe reaches).
MARGIN_JOINTS: tuple[str, ...] = ("lift", "arm")


def return_to_contact(step: WipingStep, direction: np.ndarray, odom: np.ndarray, last_contact: np.ndarray,
                      step_length: float) -> np.ndarray:
    """The law's displacement (m, base frame), or, out of contact after a reversal, a return to
    the last contact point.

    Out of contact the law searches along the last normal only; after a reversal off the
    surface that would never bring the cloth back. So while the last contact point
    (``last_contact``, odometry frame, m) lies ahead along ``direction`` (horizontally) of the
    grasp centre (``odom``), the cloth returns instead: it first rises to the height of that
    point (it may have sunk beside the surface, and moving sideways there would push into the
    surface's side), then moves horizontally toward it, up to ``step_length`` (m) per cycle
    each; from above that point the law's search resumes.
    """
    dx = step.displacement.copy()
    if step.in_contact:
        return dx
    d_h = np.array([direction[0], direction[1], 0.0])
    norm = float(np.linalg.norm(d_h))
    if norm < 1e-9:
        return dx
    d_h /= norm
    back = float((last_contact - odom) @ d_h)
    if back <= 0.5 * step_length:
        return dx
    below = float(last_contact[2] - odom[2])
    if below > 0.5 * step_length:
        return np.array([0.0, 0.0, min(step_length, below)])
    return min(step_length, back) * d_h + np.array([0.0, 0.0, max(below, 0.0)])


def joint_step(robot: StretchDriver, status: RobotStatus, pos: np.ndarray, dx: np.ndarray,
               min_z: float) -> dict[str, float]:
    """Joint displacements (m) for the base-frame displacement ``dx`` (m) of the grasp centre at
    ``pos`` (base frame, m), never commanding it below ``min_z`` (m; going up is always allowed)."""
    dx = dx.copy()
    if pos[2] + dx[2] < min_z:
        dx[2] = max(dx[2], min(min_z - pos[2], 0.0) if pos[2] >= min_z else 0.0)
    return cartesian_to_joints(robot, status, dx)


def near_limit(robot: StretchDriver, status: RobotStatus, dq: Mapping[str, float], margin: float) -> bool:
    """Whether ``dq`` would take a joint of :data:`MARGIN_JOINTS` within ``margin`` (m) of a soft
    limit it moves toward."""
    for joint in MARGIN_JOINTS:
        spec = robot.spec(joint)
        target = status.position(joint) + dq[joint]
        if (dq[joint] > 0 and target > spec.upper - margin) or (dq[joint] < 0 and target < spec.lower + margin):
            return True
    return False


def clamp_to_margin(robot: StretchDriver, status: RobotStatus, dq: Mapping[str, float],
                    margin: float) -> dict[str, float]:
    """``dq`` with each joint of :data:`MARGIN_JOINTS` stopped ``margin`` (m) short of its soft
    limits (a joint already inside the margin is not moved further in)."""
    out = dict(dq)
    for joint in MARGIN_JOINTS:
        spec = robot.spec(joint)
        cur = status.position(joint)
        lo, hi = spec.lower + margin, spec.upper - margin
        target = cur + out[joint]
        if out[joint] > 0 and target > hi:
            out[joint] = max(hi - cur, 0.0)
        elif out[joint] < 0 and target < lo:
            out[joint] = min(lo - cur, 0.0)
    return out


def command(robot: StretchDriver, status: RobotStatus, dq: Mapping[str, float], period: float) -> None:
    """Command each joint to move by ``dq`` (m) over one ``period`` (s).

    The speed is ``|dq| / period`` (at most the joint's max speed). The target is ``dq``
    away, or the braking distance at that speed (``v² / 2a``, default acceleration) when
    that is farther, so that a joint re-commanded every period cruises at the speed
    instead of braking toward a target it never reaches: every joint then makes its own
    share of the Cartesian step and the gripper moves in the direction the law asks.
    """
    for joint, delta in dq.items():
        spec = robot.spec(joint)
        current = status.position(joint)
        speed = min(max(abs(delta) / period, 1e-3), spec.max_speed)
        if abs(delta) < 1e-7:
            target = current
        else:
            reach = max(abs(delta), speed * speed / (2.0 * spec.default_accel))
            target = current + math.copysign(reach, delta)
        target = min(max(target, spec.lower), spec.upper)
        robot.move_to(joint, target, speed)


__all__ = ["MARGIN_JOINTS", "clamp_to_margin", "command", "joint_step", "near_limit", "return_to_contact"]
