"""When a wiping pass turns back: the wiping controller's reversal rules, apart from the robot.

The paper's wiper reverses "at the end of the limb, at a minimum vertical position, or after
losing contact"; :func:`controllers.wipe` adds a pass-length bound, a stall rule and a joint
margin. :class:`ReversalPolicy` holds the rules' state for one run and is fed what the
controller measured each cycle (time, grasp position, filtered force, contact), so it is tested
on numbers alone.
"""

from __future__ import annotations

import math

import numpy as np

from robot_io.util.reasons import Reason


class Reversal(Reason):
    """Why a pass reversed (a ``str`` enum: each member equals its value)."""

    #: The estimated normal leaned past ``edge_angle`` toward the wiping direction (the limb's
    #: end), or contact was lost while it leaned that way (ran off an edge).
    EDGE = "edge"
    #: The grasp centre reached ``min_z`` (the paper's minimum vertical position).
    MIN_Z = "min_z"
    #: No contact for ``no_contact_timeout`` s.
    CONTACT_LOST = "contact_lost"
    #: The pass reached ``max_pass_length``.
    PASS_LENGTH = "pass_length"
    #: Less than ``stall_distance`` of progress in the last ``no_contact_timeout`` s.
    STALLED = "stalled"
    #: ``lift`` or ``arm`` would come within ``joint_margin`` of a soft limit.
    JOINT_MARGIN = "joint_margin"


class ReversalPolicy:
    """The reversal rules of one wiping run.

    Args:
        edge_angle: lean of the normal toward the wiping direction (rad) that marks the limb's
            end; None: off.
        edge_after: travel along the pass (m) before the edge rule is armed (also at least
            ``stall_distance``: friction leans the force toward the motion until the cloth
            slides the new way).
        min_z: lowest grasp-centre height (m, base frame).
        no_contact_timeout: longest time without contact (s), and the stall rule's window.
        stall_distance: least progress (m) in that window.
        max_pass_length: longest pass (m).
        now: the run's start time (s); ``start``: the grasp centre then (odometry frame, m);
        normal: the contact normal the approach found (unit, base frame).
    """

    def __init__(self, *, edge_angle: float | None, edge_after: float, min_z: float, no_contact_timeout: float,
                 stall_distance: float, max_pass_length: float, now: float, start: np.ndarray,
                 normal: np.ndarray) -> None:
        self.sin_edge = math.sin(edge_angle) if edge_angle is not None else math.inf
        self.edge_after = max(stall_distance, edge_after)
        self.min_z = min_z
        self.no_contact_timeout = no_contact_timeout
        self.stall_distance = stall_distance
        self.max_pass_length = max_pass_length
        self.last_lean = normal
        self.last_contact_t = now
        self.pass_start = start
        self.progress: list[tuple[float, float]] = [(now, 0.0)]  # (t, travel along d) this pass
        self.min_z_armed = self.joint_armed = self.was_in_contact = True
        self.edge_hits = 0

    def check(self, now: float, odom: np.ndarray, z: float, force: np.ndarray, in_contact: bool,
              direction: np.ndarray) -> Reversal | None:
        """This cycle's reversal by every rule but the joint margin (:meth:`check_joints`), or
        None. ``odom``: the grasp centre (odometry frame, m); ``z``: its height (base frame, m);
        ``force``: the filtered force (base frame, N); ``direction``: the pass's (unit)."""
        travelled = float((odom - self.pass_start) @ direction)
        progress = self.progress
        progress.append((now, travelled))
        while len(progress) > 2 and progress[1][0] <= now - self.no_contact_timeout:
            progress.pop(0)
        edge_armed = travelled >= self.edge_after
        sin_edge = self.sin_edge
        if in_contact:
            self.last_contact_t = now
            fn = float(np.linalg.norm(force))
            self.last_lean = force / fn  # the force's own direction (the normal may be smoothed)
            leaning = edge_armed and float(force @ direction) > sin_edge * fn
            self.edge_hits = self.edge_hits + 1 if leaning else 0
        if z > self.min_z + 0.005:
            self.min_z_armed = True
        if in_contact and self.edge_hits >= 2:
            return Reversal.EDGE
        if (not in_contact and self.was_in_contact and edge_armed
                and float(self.last_lean @ direction) > 0.5 * sin_edge):
            return Reversal.EDGE  # contact lost while the surface fell away ahead: ran off an edge
        if z <= self.min_z + 1e-4 and self.min_z_armed:
            return Reversal.MIN_Z
        if now - self.last_contact_t > self.no_contact_timeout:
            return Reversal.CONTACT_LOST
        if travelled >= self.max_pass_length:
            return Reversal.PASS_LENGTH
        if now - progress[0][0] >= self.no_contact_timeout and travelled - progress[0][1] < self.stall_distance:
            return Reversal.STALLED
        return None

    def check_joints(self, reason: Reversal | None, near_limit: bool) -> Reversal | None:
        """``reason``, or :attr:`Reversal.JOINT_MARGIN` when the next step would come within the
        joint margin (once per approach to a limit: armed again once a step keeps clear)."""
        if near_limit:
            if reason is None and self.joint_armed:
                return Reversal.JOINT_MARGIN
        else:
            self.joint_armed = True
        return reason

    def reversed(self, reason: Reversal, now: float, odom: np.ndarray) -> None:
        """A new pass begins at ``odom`` (odometry frame, m) at ``now`` (s) after ``reason``."""
        self.min_z_armed = self.min_z_armed and reason != Reversal.MIN_Z
        self.joint_armed = self.joint_armed and reason != Reversal.JOINT_MARGIN
        self.pass_start = odom
        self.progress = [(now, 0.0)]
        self.last_contact_t = now
        self.edge_hits = 0

    def end_cycle(self, in_contact: bool) -> None:
        """Remember whether this cycle was in contact (the edge rule's contact-lost case)."""
        self.was_in_contact = in_contact
