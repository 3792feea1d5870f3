"""Jerk-limited motion along one axis with ruckig's velocity interface: the online profile a
guarded move steps every control period (:class:`VelocityProfile`), and the distance a stop
from a speed covers (:func:`braking_distance`)."""

from __future__ import annotations

import functools

from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, Trajectory


def braking_distance(velocity: float, max_accel: float, max_jerk: float, accel: float = 0.0) -> float:
    """Distance (travel units) a jerk-limited stop from ``velocity`` (>= 0) covers, from ruckig offline.

    ``accel`` is the present acceleration along the motion (units/s², within ±``max_accel``).
    """
    if velocity <= 0.0 and accel <= 0.0:
        return 0.0
    return _braking_distance(float(velocity), float(max_accel), float(max_jerk), float(accel))


@functools.lru_cache(maxsize=1024)
def _braking_distance(velocity: float, max_accel: float, max_jerk: float, accel: float) -> float:
    """:func:`braking_distance` by ruckig, remembered: a cruise at constant speed asks the same
    question every control cycle, and ruckig's answer depends on nothing else."""
    inp = InputParameter(1)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position = [0.0]
    inp.current_velocity = [float(velocity)]
    inp.current_acceleration = [float(max(-max_accel, min(max_accel, accel)))]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_acceleration = [float(max_accel)]
    inp.max_jerk = [float(max_jerk)]
    traj = Trajectory(1)
    result = Ruckig(1).calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise RuntimeError(f"ruckig could not plan a stop from {velocity} m/s: {result}")
    pos, _, _ = traj.at_time(traj.duration)
    return float(pos[0])


class VelocityProfile:
    """A 1-DOF ruckig velocity-interface generator for the rate of travel, stepped every
    ``period`` (s): it ramps to ``speed`` at ``accel_up`` and brakes or slows at
    ``accel_brake`` (units/s²), with the jerk limit ``jerk`` (units/s³)."""

    def __init__(self, period: float, speed: float, accel_up: float, accel_brake: float, jerk: float) -> None:
        self.otg = Ruckig(1, period)
        self.inp = InputParameter(1)
        self.out = OutputParameter(1)
        self.inp.control_interface = ControlInterface.Velocity
        self.inp.current_position = [0.0]
        self.inp.current_velocity = [0.0]
        self.inp.current_acceleration = [0.0]
        self.inp.target_velocity = [speed]
        self.inp.target_acceleration = [0.0]
        self.inp.max_acceleration = [accel_up]
        self.inp.max_jerk = [jerk]
        self.accel_brake = accel_brake
        self.jerk = jerk
        self.finished = False

    @property
    def velocity(self) -> float:
        """The present rate of travel (units/s)."""
        return float(self.inp.current_velocity[0])

    @property
    def acceleration(self) -> float:
        """The present acceleration of travel (units/s²)."""
        return float(self.inp.current_acceleration[0])

    def slow_to(self, speed: float) -> None:
        """Switch the target to a lower ``speed``, decelerating at the braking acceleration."""
        self.inp.target_velocity = [speed]
        self.inp.max_acceleration = [self.accel_brake]
        self.finished = False

    def brake(self) -> None:
        """Switch the target to rest, at the braking acceleration."""
        self.inp.target_velocity = [0.0]
        self.inp.max_acceleration = [self.accel_brake]
        self.finished = False

    def braking_distance(self, accel: float | None = None) -> float:
        """Distance to rest from the present state, braking at ``accel`` (default: the braking one)."""
        a = self.accel_brake if accel is None else accel
        return braking_distance(self.velocity, a, self.jerk, self.acceleration)

    def step(self) -> float:
        """The velocity for the next cycle."""
        result = self.otg.update(self.inp, self.out)
        if result not in (Result.Working, Result.Finished):
            raise RuntimeError(f"ruckig failed: {result}")
        self.out.pass_to_input(self.inp)
        self.finished = result == Result.Finished
        v = float(self.out.new_velocity[0])
        if self.finished and abs(self.inp.target_velocity[0]) == 0.0:
            v = 0.0
        return v



__all__ = ["VelocityProfile", "braking_distance"]
