"""The axis a guarded move travels along: one joint, or a base-frame direction through
``base_x``, ``lift`` and ``arm`` (:mod:`controllers.cartesian`)."""

from __future__ import annotations

import math

import numpy as np

from robot_io import RobotStatus, StretchDriver

from .cartesian import CARTESIAN_JOINTS, cartesian_block, solve_cartesian


#: Joint rate per unit rate of travel below which a Cartesian move holds the joint (m/m).
_HELD_SHARE = 1e-4


class MotionAxis:
    """Maps the rate of travel onto joint velocities and joint positions onto travel."""

    def __init__(self, robot: StretchDriver, status: RobotStatus, joint: str | None, direction: np.ndarray | None,
                 sign: float) -> None:
        self.start = status.positions()
        if joint is not None:
            self.rates = {joint: sign}  # joint rate per unit rate of travel
            self.jacobian = None
        else:
            # base_x, lift and arm are prismatic and the wrist and base_theta are held, so the
            # block is constant during the move: one evaluation maps the whole straight line.
            b = cartesian_block(robot, status)
            u = solve_cartesian(b, direction)
            if np.linalg.norm(b @ u - direction) > 1e-6:
                raise ValueError(f"direction {direction.tolist()} is not reachable with base_x, lift and arm")
            self.jacobian = b
            # a joint whose share is under _HELD_SHARE (its mount's tilt in the URDF: 4e-6 for base_x
            # and arm in a vertical move) is held: it would move microns, yet end the move at once
            # when it sits at its soft limit (an arm at 0.52 m under a straight descent)
            self.rates = {j: float(x) for j, x in zip(CARTESIAN_JOINTS, u) if abs(x) > _HELD_SHARE}
            self.direction = direction
        self.joints = tuple(self.rates)

    def limits(self, robot: StretchDriver) -> tuple[float, float, float]:
        """Largest rate of travel, ramp-up and braking acceleration that every joint allows."""
        vmax = amax_up = amax = math.inf
        for j, r in self.rates.items():
            s = robot.spec(j)
            vmax = min(vmax, s.max_speed / abs(r))
            amax_up = min(amax_up, s.default_accel / abs(r))
            amax = min(amax, s.max_accel / abs(r))
        return vmax, amax_up, amax

    def travel(self, status: RobotStatus) -> float:
        """Travel along the motion at ``status``."""
        return self.travel_of(status.positions())

    def travel_of(self, positions: dict[str, float]) -> float:
        """Travel along the motion at joint ``positions``: exact, since the joints are prismatic."""
        if self.jacobian is None:
            (j, r), = self.rates.items()
            return r * (positions[j] - self.start[j])
        dq = np.array([positions[j] - self.start[j] for j in CARTESIAN_JOINTS])
        return float(self.direction @ (self.jacobian @ dq))

    def command(self, robot: StretchDriver, rate: float, accel: float) -> None:
        """Command each joint's share of ``rate``, reached with its share of ``accel``."""
        for j, r in self.rates.items():
            robot.set_velocity(j, r * rate, accel=min(abs(r) * accel, robot.spec(j).max_accel))

    def room(self, robot: StretchDriver, status: RobotStatus) -> float:
        """Travel left before a commanded joint reaches its soft limit."""
        room = math.inf
        for j, r in self.rates.items():
            s = robot.spec(j)
            p = status.position(j)
            left = (s.upper - p) if r > 0 else (p - s.lower)
            room = min(room, left / abs(r))
        return room



__all__ = ["MotionAxis"]
