"""Wrenches and robot state to motion: frames, guarded moves, the wiping law, safety.

Pure control logic over the :class:`robot_io.StretchDriver` interface; never imports torch.
"""

from .frames import CompensatedWrench, GravityCompensation, authors_sensor_to_robot, collect_fresh, express, wrench_transform
from .guarded import GuardedMoveResult, MoveEnd, SlowDown, StopCondition, braking_distance, guarded_move
from .plausibility import EffortCheckConfig, EffortCrossCheck, FrozenConfig, FrozenDetector
from .retreat import BackOffResult, back_off
from .safety import SafetyConfig, SafetyMonitor, SafetyTrip, StopReason
from .wiping import WipingConfig, WipingResult, WipingStep, cartesian_to_joints, wipe, wiping_step
from .reversal import Reversal, ReversalPolicy

__all__ = [
    "BackOffResult",
    "CompensatedWrench",
    "EffortCheckConfig",
    "EffortCrossCheck",
    "FrozenConfig",
    "FrozenDetector",
    "GravityCompensation",
    "GuardedMoveResult",
    "MoveEnd",
    "Reversal",
    "ReversalPolicy",
    "SafetyConfig",
    "SafetyMonitor",
    "SafetyTrip",
    "SlowDown",
    "StopReason",
    "StopCondition",
    "WipingConfig",
    "WipingResult",
    "WipingStep",
    "authors_sensor_to_robot",
    "back_off",
    "braking_distance",
    "cartesian_to_joints",
    "collect_fresh",
    "express",
    "guarded_move",
    "wipe",
    "wiping_step",
    "wrench_transform",
]
