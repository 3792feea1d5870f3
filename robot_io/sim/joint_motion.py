"""Speed- and acceleration-limited joint motion for the simulated Stretch.

Each joint follows a trapezoidal velocity profile: it accelerates at most at ``accel`` toward the
commanded speed and brakes so that it stops on its target (position mode), at zero (stop) or
before a soft limit (velocity mode). Pure Python on floats: it runs for eight joints every
physics step. Discretization: the step that settles on a target takes the remaining speed (below
2·accel·dt, e.g. 4 mm/s for the lift at 10 ms steps) to zero at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..types import JointSpec

HOLD, POSITION, VELOCITY = "hold", "position", "velocity"


@dataclass
class JointMotion:
    """State of one simulated joint (units of its :class:`JointSpec`)."""

    spec: JointSpec
    position: float = 0.0
    velocity: float = 0.0
    mode: str = HOLD
    target: float = 0.0
    speed: float = 0.0
    accel: float = 0.0

    def command_position(self, target: float, speed: float, accel: float | None = None) -> None:
        """Move to ``target`` at up to ``speed`` with acceleration ``accel`` (default: the spec's)."""
        self.mode, self.target, self.speed = POSITION, target, speed
        self.accel = accel if accel is not None else self.spec.default_accel

    def command_velocity(self, velocity: float, accel: float | None = None) -> None:
        """Drive at ``velocity`` (signed) until stopped or a soft limit is near."""
        self.mode, self.target, self.speed = VELOCITY, velocity, abs(velocity)
        self.accel = accel if accel is not None else self.spec.default_accel

    def brake(self) -> None:
        """Stop as fast as the spec allows (maximum deceleration)."""
        if self.velocity == 0.0:
            self.mode = HOLD
            return
        self.mode, self.target, self.speed, self.accel = VELOCITY, 0.0, 0.0, self.spec.max_accel

    @property
    def moving(self) -> bool:
        """True while a command is being executed or the joint still has speed."""
        return self.mode != HOLD or self.velocity != 0.0

    def step(self, dt: float) -> None:
        """Advance by ``dt`` seconds (velocity first, then position: semi-implicit Euler)."""
        if self.mode == HOLD:
            self.velocity = 0.0
            return
        a = self.accel
        dv = a * dt
        if self.mode == POSITION:
            err = self.target - self.position
            v_des = math.copysign(min(self.speed, _braking_speed(abs(err), a, dt)), err)
        else:
            v_des = self.target
            lo, hi = self.spec.lower, self.spec.upper
            if v_des > 0.0 and hi != math.inf:
                v_des = min(v_des, _braking_speed(max(hi - self.position, 0.0), a, dt))
            elif v_des < 0.0 and lo != -math.inf:
                v_des = max(v_des, -_braking_speed(max(self.position - lo, 0.0), a, dt))
        v = self.velocity + max(-dv, min(dv, v_des - self.velocity))
        new = self.position + v * dt
        if self.mode == POSITION:
            err = self.target - self.position
            if (self.target - new) * err <= 0.0:  # reaches the target this step: settle on it
                self.position, self.velocity, self.mode = self.target, 0.0, HOLD
                return
        else:
            new = min(max(new, self.spec.lower), self.spec.upper)
            if v == 0.0 and (self.target == 0.0 or new in (self.spec.lower, self.spec.upper)):
                self.position, self.velocity, self.mode = new, 0.0, HOLD
                return
        self.position, self.velocity = new, v


def _braking_speed(distance: float, accel: float, dt: float) -> float:
    """Largest speed (unit/s) from which steps of ``dt`` braking at ``accel`` stop within ``distance``.

    With semi-implicit steps the speeds n·a·dt, (n-1)·a·dt, ..., a·dt cover
    a·dt²·n(n+1)/2, so n = -1/2 + sqrt(1/4 + 2·distance/(a·dt²)).
    """
    u = accel * dt
    n = -0.5 + math.sqrt(0.25 + 2.0 * distance / (u * dt))
    return n * u
