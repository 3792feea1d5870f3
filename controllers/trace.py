"""One sample of a control loop, as the wipe and the skills record it: :class:`TracePoint`.

A trace says what the robot's own sensing saw, cycle by cycle: when (driver time), the estimate
(base frame), where the grasp centre was (base frame) and what the loop was doing (its phase).
The wipe (:func:`controllers.wipe`) records one per control cycle and the skills
(:class:`skills.SkillResult`) one per sample; what scores a run against a ground truth reads
the truth from outside at the trace's times (in simulation :mod:`robot_io.sim.judges`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from robot_io.util.json_safe import json_safe

#: A trace point's wrench when the loop had no estimate yet.
NO_WRENCH: tuple[float, ...] = (math.nan,) * 6


@dataclass(frozen=True)
class TracePoint:
    """One sample: driver time (s), wrench in the base frame (N, N·m; NaN before the first
    estimate), grasp-centre position in the base frame (m) and the loop's phase."""

    t: float
    wrench: tuple[float, ...]
    gripper_position: tuple[float, float, float]
    phase: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-serializable form (a NaN becomes None)."""
        return {"t": float(self.t), "wrench": json_safe(self.wrench),
                "gripper_position": json_safe(self.gripper_position), "phase": self.phase}


__all__ = ["NO_WRENCH", "TracePoint"]
