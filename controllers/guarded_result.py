"""What a guarded move did: how it ended (:class:`MoveEnd`), its trace (:class:`TracePoint`)
and its result (:class:`GuardedMoveResult`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from robot_io.util.reasons import Reason


class MoveEnd(Reason):
    """How a guarded move ended when the safety monitor did not stop it (its reasons are
    :class:`~controllers.safety.StopReason`). A ``str`` enum: each member equals its value."""

    #: The stop condition held: a contact was felt.
    CONTACT = "contact"
    #: The move came to rest within ``max_travel`` without a contact.
    MAX_TRAVEL = "max_travel"
    #: ``timeout`` passed without a contact.
    TIMEOUT = "timeout"
    #: The joint's travel ends ahead (its soft limit): the move stopped before it. Not the
    #: monitor's ``joint_limit``, which stops a joint found outside its limits.
    TRAVEL_END = "travel_end"


@dataclass(frozen=True)
class TracePoint:
    """One control cycle of a guarded move.

    Attributes:
        t: driver time of the cycle (s).
        travel: travel along the motion so far (m, or rad for a rotary joint), positive forward.
        velocity_command: the commanded rate of travel sent this cycle (m/s, >= 0 while
            approaching, falling to 0 while braking).
        wrench: the newest estimate's wrench in the base frame (list of 6, N and N·m), None
            before the first.
        condition_met: whether a stop condition held this cycle (on the newest estimate or the
            present effort), before debouncing.
    """

    t: float
    travel: float
    velocity_command: float
    wrench: list[float] | None
    condition_met: bool

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return asdict(self)


@dataclass(frozen=True)
class GuardedMoveResult:
    """What a guarded move did. Times in s (driver clock), distances in m (rad for a rotary joint).

    Attributes:
        contact: True when the stop condition tripped (a contact was felt).
        stop_reason: what ended the motion: ``"contact"``, ``"max_travel"``, ``"timeout"``,
            ``"travel_end"`` (:class:`MoveEnd`), a
            safety monitor reason (``"force_limit"``, ``"stale_estimate"``, ``"invalid_estimate"``,
            ``"joint_limit"``, ``"runstop"``) or ``"exception"``. A safety trip after a contact
            (while braking or retracting) keeps ``contact=True`` and gives the safety reason.
        condition: the stop condition that tripped (``"force_z"``, ``"magnitude"``, ``"effort"``,
            ...), None when none did.
        start_time: when the motion began (after the tare), None if it never began.
        trip_time: when the stop was decided (condition, bound or safety trip).
        end_time: when the robot was at rest after the stop (before any retract).
        duration: ``end_time - start_time``.
        travel_at_trip: travel when the stop was decided.
        travel: travel at rest after braking, before retract.
        overshoot: ``travel - travel_at_trip``: how far the robot went after deciding to stop.
        expected_stopping_distance: the stated bound on the distance moved between the
            condition becoming true in the world and rest (see :func:`guarded_move`).
        trip_wrench: the base-frame wrench (list of 6) of the estimate that tripped the stop
            (the newest estimate for other stops), None if there was none.
        rest_positions: joint positions at rest after braking, before retract.
        final_positions: joint positions at the end (after retract, if any).
        retracted: distance actually moved back by the retract (m), 0 without one.
        backed_off: distance moved back after a failure (m, see ``backoff`` of
            :func:`guarded_move`), 0 when none was needed.
        backoff_detail: why the back-off fell short ("" when it completed or none was needed).
        error: the exception's type and message for ``stop_reason="exception"``, else None.
        trace: one :class:`TracePoint` per control cycle of the approach and the braking.
        joint, direction, speed: what was asked (``direction`` normalized).
        slowed_at: travel when a :class:`SlowDown` slowed the move, None if it did not.
        trip_force: the force the stop condition judged when a force condition tripped (N, base
            frame, list of 3): the ``force_filter``'s output, else the estimate's force. None
            for other stops.
        delay: the estimate's delay (s, capture to arrival) the move allowed for: the one
            measured at the tare (95th percentile), else the first estimate's, where longer
            than ``sensor_latency``; None if the move never began.
        moved_speed: the speed the move ran at (m/s or rad/s, > 0): ``|speed|``, or less when
            the delay bounds it (see :func:`~controllers.guarded.guarded_move`).
    """

    contact: bool
    stop_reason: str
    condition: str | None
    start_time: float | None
    trip_time: float | None
    end_time: float | None
    duration: float | None
    travel_at_trip: float | None
    travel: float
    overshoot: float | None
    expected_stopping_distance: float
    trip_wrench: list[float] | None
    rest_positions: dict[str, float]
    final_positions: dict[str, float]
    retracted: float
    error: str | None
    trace: list[TracePoint] = field(default_factory=list)
    backed_off: float = 0.0
    backoff_detail: str = ""
    joint: str | None = None
    direction: list[float] | None = None
    speed: float = 0.0
    slowed_at: float | None = None
    trip_force: list[float] | None = None
    delay: float | None = None
    moved_speed: float | None = None

    def to_dict(self) -> dict[str, object]:
        """A JSON-serializable dict (the trace as a list of dicts)."""
        d = asdict(self)
        d["trace"] = [p.to_dict() for p in self.trace]
        return d


__all__ = ["GuardedMoveResult", "MoveEnd", "TracePoint"]
