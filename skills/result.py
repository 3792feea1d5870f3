"""The record every skill returns: success, reason, duration, metrics and a trace of
:class:`controllers.trace.TracePoint` (the shape the wipe traces in too)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from robot_io.util.json_safe import json_safe

from controllers.trace import TracePoint


@dataclass(frozen=True)
class SkillResult:
    """What a skill did.

    Attributes:
        skill: the skill's name.
        success: whether the task succeeded by the skill's own criterion.
        reason: why it ended (``"done"`` on success, else e.g. ``"no_contact"``, ``"force_limit"``):
            a :class:`~skills.reasons.SkillReason` or :class:`~controllers.StopReason` value.
        duration: driver time the skill took (s).
        metrics: numbers the skill measured (documented per skill); every skill also reports
            ``backed_off_m``, how far it backed off after a failure to relieve a contact.
        trace: samples over time.
        final_position: where the skill left the grasp centre (base frame, m), None if the
            driver could not say.
    """

    skill: str
    success: bool
    reason: str
    duration: float
    metrics: dict[str, Any] = field(default_factory=dict)
    trace: tuple[TracePoint, ...] = ()
    final_position: tuple[float, float, float] | None = None

    def to_dict(self, with_trace: bool = True) -> dict[str, Any]:
        """JSON-serializable form (numpy values become plain floats; NaN becomes None)."""
        out: dict[str, Any] = {
            "skill": self.skill,
            "success": bool(self.success),
            "reason": self.reason,
            "duration": float(self.duration),
            "metrics": json_safe(self.metrics),
            "final_position": json_safe(self.final_position),
        }
        if with_trace:
            out["trace"] = [p.to_dict() for p in self.trace]
        return out

    def to_json(self, with_trace: bool = False) -> str:
        """One line of JSON."""
        return json.dumps(self.to_dict(with_trace), allow_nan=False)
