"""Wrenches and robot state to motion: frames, guarded moves, the wiping law, safety.

Pure control logic over the :class:`robot_io.StretchDriver` interface; never imports torch.
"""

from .cartesian import cartesian_to_joints
from .frames import CompensatedWrench, GravityCompensation, authors_sensor_to_robot, collect_fresh, express, wrench_transform
from .guarded import guarded_move
from .guarded_config import GuardedMoveConfig
from .guarded_result import GuardedMoveResult, MoveEnd
from .hold_still import HeldStill, hold_still
from .motion_profile import braking_distance
from .effort_check import EffortCheckConfig, EffortCrossCheck
from .plausibility import FrozenConfig, FrozenDetector
from .retreat import BackOffResult, back_off
from .safety import SafetyMonitor, SafetyTrip, StopReason
from .safety_config import SafetyConfig
from .runtime import ControlAbort, base_frame_source, tare_timeout, wait_for_estimate
from .stop_condition import SlowDown, StopCondition
from .tick import ControlTick, Overrun
from .wiping import WipeEnd, WipingResult, wipe
from .wiping_config import LimbWipingConfig, WipingConfig
from .wiping_law import WipingStep, wiping_step
from .reversal import Reversal, ReversalPolicy

__all__ = [
    "BackOffResult",
    "CompensatedWrench",
    "ControlAbort",
    "ControlTick",
    "EffortCheckConfig",
    "EffortCrossCheck",
    "FrozenConfig",
    "FrozenDetector",
    "GravityCompensation",
    "GuardedMoveConfig",
    "GuardedMoveResult",
    "HeldStill",
    "LimbWipingConfig",
    "MoveEnd",
    "Overrun",
    "Reversal",
    "ReversalPolicy",
    "SafetyConfig",
    "SafetyMonitor",
    "SafetyTrip",
    "SlowDown",
    "StopReason",
    "StopCondition",
    "WipeEnd",
    "WipingConfig",
    "WipingResult",
    "WipingStep",
    "authors_sensor_to_robot",
    "back_off",
    "base_frame_source",
    "braking_distance",
    "cartesian_to_joints",
    "collect_fresh",
    "express",
    "guarded_move",
    "hold_still",
    "tare_timeout",
    "wait_for_estimate",
    "wipe",
    "wiping_step",
    "wrench_transform",
]
