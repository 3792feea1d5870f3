"""Wrenches and robot state to motion: frames, guarded moves, the wiping law, safety.

Pure control logic over the :class:`robot_io.StretchDriver` interface; never imports torch.
"""

from .frames import CompensatedWrench, GravityCompensation, authors_sensor_to_robot, collect_fresh, express, wrench_transform
from .guarded import GuardedMoveResult, StopCondition, braking_distance, guarded_move
from .safety import SafetyConfig, SafetyMonitor, SafetyTrip

__all__ = [
    "CompensatedWrench",
    "GravityCompensation",
    "GuardedMoveResult",
    "SafetyConfig",
    "SafetyMonitor",
    "SafetyTrip",
    "StopCondition",
    "authors_sensor_to_robot",
    "braking_distance",
    "collect_fresh",
    "express",
    "guarded_move",
    "wrench_transform",
]
