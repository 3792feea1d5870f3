"""The wipe's passes (:class:`Passes`): from the first contact on, one law step per new
estimate, commanded as joint motion, reversing on the :class:`~controllers.reversal.ReversalPolicy`'s
rules, until ``passes`` passes or ``duration`` s."""

from __future__ import annotations

import numpy as np

from .reversal import ReversalPolicy
from .wiping_cycle import WipeCycle
from .wiping_force import ForceLoop
from .wiping_motion import clamp_to_margin, command, joint_step, near_limit, return_to_contact
from .wiping_result import COAST, COMPLETED, DURATION, REVERSE, WIPE, PassStats, WipeEnd


class Passes:
    """The back and forth of one wipe, starting along the unit base-frame ``direction``.

    Attributes:
        direction: the present pass's direction (unit, base frame).
        stats: the per-pass statistics of the controller's own estimate.
        reversals: ``{"t", "reason", "direction"}`` per reversal so far (driver time, s).
        completed: passes ended by a reversal so far.
    """

    def __init__(self, cycle: WipeCycle, force: ForceLoop, direction: np.ndarray) -> None:
        self.cycle = cycle
        self.force = force
        self.cfg = cycle.cfg
        self.direction = direction
        self.stats = PassStats(self.cfg.contact_threshold, self.cfg.contact_force)
        self.reversals: list[dict[str, object]] = []
        self.completed = 0

    def run(self, contact_z: float, normal: np.ndarray) -> WipeEnd:
        """Wipe from the contact the approach found at height ``contact_z`` (m, base z) with the
        surface ``normal`` (unit, base frame); return ``"completed"`` or ``"duration"``.

        Per cycle with a new estimate: the filtered force, the law's step, a return toward the
        last contact point when out of contact after a reversal
        (:func:`~controllers.wiping_motion.return_to_contact`), the reversal rules, the joint
        step kept above ``min_z`` (the height at first contact minus ``max_drop`` when unset)
        and off the joints' margins. A cycle without one keeps the last command (``"coast"``)."""
        cfg, cycle = self.cfg, self.cycle
        robot = cycle.robot
        min_z = cfg.min_z if cfg.min_z is not None else contact_z - cfg.max_drop
        end_t = cycle.t0 + cfg.duration
        status = robot.get_status()
        self.force.last_normal = normal
        last_contact = cycle.grasp_position(status, "odom")
        rules = ReversalPolicy(edge_angle=cfg.edge_angle, edge_after=cfg.edge_after, min_z=min_z,
                               no_contact_timeout=cfg.no_contact_timeout, stall_distance=cfg.stall_distance,
                               max_pass_length=cfg.max_pass_length, now=robot.now(), start=last_contact,
                               normal=normal)
        while True:
            cycle.tick()
            est, status, is_new = cycle.read()
            now = robot.now()
            pos = cycle.grasp_position(status)
            if now >= end_t:
                return DURATION
            if not is_new or est is None:  # no new estimate (dropped frame): keep the last command
                cycle.record(COAST, est, pos)
                continue
            force = self.force.filter(est)
            step = self.force.step(force, self.direction)
            magnitude = step.force_magnitude
            odom = cycle.grasp_position(status, "odom")
            self.stats.count(magnitude)
            if step.in_contact:
                last_contact = odom
            reason = rules.check(now, odom, float(pos[2]), force, step.in_contact, self.direction)
            dq = joint_step(robot, status, pos, return_to_contact(step, self.direction, odom, last_contact, cfg.step),
                            min_z)
            reason = rules.check_joints(reason, near_limit(robot, status, dq, cfg.joint_margin))
            cycle.record(REVERSE if reason else WIPE, est, pos)
            if reason is not None:
                self.reversals.append({"t": now, "reason": str(reason), "direction": self.direction.tolist()})
                self.completed += 1
                if self.completed >= cfg.passes:
                    return COMPLETED
                rules.reversed(reason, now, odom)
                self.direction = -self.direction
                self.stats.next_pass()
                step = self.force.step(force, self.direction)  # this cycle's step in the new direction
                dq = joint_step(robot, status, pos,
                                return_to_contact(step, self.direction, odom, last_contact, cfg.step), min_z)
            rules.end_cycle(step.in_contact)
            self.force.update(step, magnitude)
            command(robot, status, clamp_to_margin(robot, status, dq, cfg.joint_margin), cfg.period)


__all__ = ["Passes"]
