"""Wrenches and robot state to motion: frames, guarded moves, the wiping law, safety.

Pure control logic over the :class:`robot_io.StretchDriver` interface; never imports torch.
"""

from .frames import CompensatedWrench, GravityCompensation, authors_sensor_to_robot, collect_fresh, express, wrench_transform
from .guarded import GuardedMoveResult, StopCondition, braking_distance, guarded_move
from .safety import SafetyConfig, SafetyMonitor, SafetyTrip
from .wiping import WipingConfig, WipingResult, WipingStep, cartesian_to_joints, wipe, wiping_step

__all__ = [
    "CompensatedWrench",
    "GravityCompensation",
    "GuardedMoveResult",
    "SafetyConfig",
    "SafetyMonitor",
    "SafetyTrip",
    "StopCondition",
    "WipingConfig",
    "WipingResult",
    "WipingStep",
    "authors_sensor_to_robot",
    "braking_distance",
    "cartesian_to_joints",
    "collect_fresh",
    "express",
    "guarded_move",
    "wipe",
    "wiping_step",
    "wrench_transform",
]
