"""What a wipe did: how it ended (:class:`WipeEnd`), the phases its trace names, the per-pass
statistics of its own estimate (:class:`PassStats`) and its result (:class:`WipingResult`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robot_io.util.reasons import Reason

from .trace import TracePoint


class WipeEnd(Reason):
    """How a wipe ended when the safety monitor did not stop it (its reasons are
    :class:`~controllers.safety.StopReason`). A ``str`` enum: each member equals its value."""

    #: ``passes`` passes were wiped.
    COMPLETED = "completed"
    #: ``duration`` passed first.
    DURATION = "duration"
    #: The approach found no contact within its travel (nothing touched).
    NO_CONTACT = "no_contact"


COMPLETED, DURATION, NO_CONTACT = WipeEnd.COMPLETED, WipeEnd.DURATION, WipeEnd.NO_CONTACT

#: The phases a wipe's trace names. ``"wipe"``: a cycle with a new estimate, on which the law
#: stepped (the cycles :class:`PassStats` counts); ``"reverse"``: such a cycle on which the pass
#: reversed (the last of its pass); ``"coast"``: a wipe-phase cycle without a new estimate (the
#: last command goes on); ``"approach"`` (the descent and its confirmation at rest) and
#: ``"retract"`` (lifting the cloth off at the end).
APPROACH, WIPE, COAST, REVERSE, RETRACT = "approach", "wipe", "coast", "reverse", "retract"
#: The phases of the cycles the law stepped on, pass by pass.
LAW_PHASES: tuple[str, ...] = (WIPE, REVERSE)


class PassStats:
    """Per pass, the law's cycles and those "in contact" by the controller's filtered estimate
    (its force measure >= ``threshold``, N), and ``| measure - contact_force |`` (N) of each
    cycle in contact."""

    def __init__(self, threshold: float, contact_force: float) -> None:
        self.threshold = threshold
        self.contact_force = contact_force
        self.cycles: list[int] = [0]
        self.contact: list[int] = [0]
        self.errors: list[float] = []

    def count(self, magnitude: float) -> None:
        """One law cycle of the open pass, whose force measure was ``magnitude`` (N)."""
        self.cycles[-1] += 1
        if magnitude >= self.threshold:
            self.contact[-1] += 1
            self.errors.append(abs(magnitude - self.contact_force))

    def next_pass(self) -> None:
        """Open the next pass (after a reversal)."""
        self.cycles.append(0)
        self.contact.append(0)

    def contact_fraction(self) -> list[float]:
        """Per pass with cycles (the open one counts only if it has some), the fraction in contact."""
        return [c / n for c, n in zip(self.contact, self.cycles) if n > 0]

    def force_error(self) -> float | None:
        """The mean error (N) over the cycles in contact; None when there were none."""
        return float(np.mean(self.errors)) if self.errors else None


@dataclass
class WipingResult:
    """What :func:`~controllers.wiping.wipe` did, as its own sensing saw it.

    Attributes:
        success: the run made contact and ended normally: ``passes`` passes done or
            ``duration`` reached. It cannot tell a false contact (noise above the approach
            threshold) from a real one: how well it wiped is for a ground truth to say, read
            from outside at the trace's times (in simulation
            :func:`robot_io.sim.judges.judge_wipe`).
        reason: ``"completed"``, ``"duration"``, ``"no_contact"`` (the approach found nothing;
            :class:`WipeEnd`), or the safety monitor's reason (``"force_limit"``,
            ``"stale_estimate"``, ``"joint_limit"``, ``"runstop"``, ...) or ``"exception"``.
        detail: human-readable detail (the trip's or the exception's text).
        duration: driver time from the call to the end (s).
        passes_completed: passes ended by a reversal (the last one by reaching ``passes``).
        contact_fraction: per pass started (the last may be partial), the fraction of its law
            cycles (a new estimate) whose force measure, as the controller saw it (filtered),
            is >= 0.5 k_F: "in contact" (:class:`PassStats`).
        force_error: mean ``| measure - k_F |`` (N) over the law cycles in contact, from the
            controller's (filtered) estimate; None if there were none.
        reversals: ``{"t", "reason", "direction"}`` per reversal: driver time (s), the rule
            (``"edge"``, ``"min_z"``, ``"contact_lost"``, ``"pass_length"``, ``"stalled"``,
            ``"joint_margin"``: :class:`~controllers.reversal.Reversal`) and the unit direction
            (base frame) of the pass it ended.
        trace: one :class:`~controllers.trace.TracePoint` per control cycle from the approach
            on (driver time; the phases: ``APPROACH`` ... ``RETRACT``).
        backed_off: how far the cloth was lifted off after a failure (m; see
            ``WipingConfig.backoff``), 0 when none was needed.
        final_position: the grasp centre at the end (base frame, m), where the run left it.
        unconfirmed_touches: approach stops that the mean at rest did not confirm
            (``approach_confirm``): runs of noise the descent went on through.
    """

    success: bool
    reason: str
    detail: str = ""
    duration: float = 0.0
    passes_completed: int = 0
    contact_fraction: list[float] = field(default_factory=list)
    force_error: float | None = None
    reversals: list[dict[str, object]] = field(default_factory=list)
    trace: list[TracePoint] = field(default_factory=list)
    backed_off: float = 0.0
    final_position: list[float] | None = None
    unconfirmed_touches: int = 0

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return {
            "backed_off": self.backed_off,
            "unconfirmed_touches": self.unconfirmed_touches,
            "final_position": None if self.final_position is None else list(self.final_position),
            "success": self.success,
            "reason": self.reason,
            "detail": self.detail,
            "duration": self.duration,
            "passes_completed": self.passes_completed,
            "contact_fraction": list(self.contact_fraction),
            "force_error": self.force_error,
            "reversals": [dict(r) for r in self.reversals],
            "trace": [p.to_dict() for p in self.trace],
        }


__all__ = ["APPROACH", "COAST", "COMPLETED", "DURATION", "LAW_PHASES", "NO_CONTACT", "PassStats", "RETRACT", "REVERSE",
           "WIPE", "WipeEnd", "WipingResult"]
