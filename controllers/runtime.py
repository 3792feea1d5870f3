"""What every controller and skill runs on: the abort, the base-frame wrench source, the tare's
time-out and the wait for an estimate, written once.

- :class:`ControlAbort`: raised inside a running controller or skill to end it with a reason.
- :func:`base_frame_source`: a wrench source in the robot's base frame from any source.
- :func:`tare_timeout`: how long a tare may wait for its estimates; :func:`run_tare`: a tare
  whose estimates do not come ends the run with ``stale_estimate`` or ``no_estimate``.
- :func:`wait_for_estimate`: poll a source until it gives an estimate one accepts (on the driver's
  clock; the loop itself is :mod:`robot_io.polling`'s, shared with the live sensor).
- :func:`wait_until_still`: sleep in control periods until the robot (or some joints) stops.
- :func:`collect_at_rest`: hold still, skip a settle time and gather the new estimates after it.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence, TypeVar

from robot_io import StretchDriver, Tare, WrenchEstimate, WrenchSource
from robot_io.polling import EstimateWait, poll_estimate

from .frames import CompensatedWrench, GravityCompensation
from .safety import SafetyMonitor, StopReason

T = TypeVar("T")

#: The frames a wrench source's estimates may be in.
SOURCE_FRAMES: tuple[str, ...] = ("sensor", "base")


class ControlAbort(Exception):
    """Raised inside a running controller or skill to end it with ``reason`` (a stop reason,
    e.g. a :class:`~controllers.safety.StopReason`) and a human-readable ``detail``; whoever
    raises it has stopped the robot, whoever catches it turns it into a result."""

    def __init__(self, reason: str, detail: str = "") -> None:
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason
        self.detail = detail


def base_frame_source(
    source: WrenchSource,
    robot: StretchDriver,
    frame: str | None,
    gravity: GravityCompensation | None = None,
    *,
    default_gravity: bool = False,
) -> WrenchSource:
    """A source of base-frame estimates from ``source``, whose estimates are in ``frame``.

    - a :class:`~controllers.frames.CompensatedWrench` is used as it is when it gives the base
      frame (its own gravity compensation applies, a ``gravity`` given is refused; ``frame`` is
      not looked at);
    - ``frame == "sensor"``: wrapped in a ``CompensatedWrench`` into the base frame with
      ``gravity`` (None: none, or with ``default_gravity`` the URDF's gripper load,
      :class:`~controllers.frames.GravityCompensation` ``(robot.kinematics)``);
    - ``frame == "base"``: used as it is; a ``gravity`` given is refused (it applies to
      sensor-frame estimates only);
    - anything else is refused, naming the frame.

    ``frame`` is the frame of the source's estimates, e.g. its first estimate's
    (:func:`wait_for_estimate`). Nothing is read or tared here.

    Raises:
        ValueError: a ``CompensatedWrench`` into another frame than the base, a base-frame
            source or a ``CompensatedWrench`` with ``gravity``, or an unknown ``frame`` (named).
    """
    if isinstance(source, CompensatedWrench):
        if source.frame != "base":
            raise ValueError(f"a CompensatedWrench source must give frame 'base', got {source.frame!r}")
        if gravity is not None:
            raise ValueError("gravity compensation applies to a sensor-frame source; a CompensatedWrench has its own")
        return source
    if frame == "sensor":
        if gravity is None and default_gravity:
            gravity = GravityCompensation(robot.kinematics)
        return CompensatedWrench(source, robot, "base", gravity)
    if frame == "base":
        if gravity is not None:
            raise ValueError("gravity compensation applies to a sensor-frame source; this one is in 'base'")
        return source
    raise ValueError(f"the wrench source gives frame {frame!r}; expected one of {', '.join(map(repr, SOURCE_FRAMES))}")


#: The shortest wait for a tare's estimates (s).
TARE_TIMEOUT_MIN_S = 2.0
#: A tare may take this many times its estimates' time at the control rate (dropped frames).
TARE_TIMEOUT_FACTOR = 4.0


def tare_timeout(n: int, period: float) -> float:
    """How long (s) a tare of ``n`` estimates arriving every ``period`` (s) may wait for them:
    :data:`TARE_TIMEOUT_FACTOR` times their time (dropped frames), at least
    :data:`TARE_TIMEOUT_MIN_S`. Only a failing tare waits that long."""
    return max(TARE_TIMEOUT_MIN_S, TARE_TIMEOUT_FACTOR * n * period)


def run_tare(robot: StretchDriver, monitor: SafetyMonitor, tare: Callable[[], T], raw: WrenchSource | None,
             prefix: str = "") -> T:
    """Run ``tare()`` (a tare that raises TimeoutError when its estimates do not arrive) and
    return what it returns; on a time-out stop the robot and raise :class:`ControlAbort`:
    ``stale_estimate`` when estimates came before (the monitor received one, or the ``raw``
    source gives one now), else ``no_estimate``, with ``prefix`` and the time-out's text.

    The delay the tare measured (its ``delay``, a :class:`~robot_io.DelayStats`, when it
    returns a :class:`~robot_io.Tare`) becomes the monitor's reference
    (:meth:`~controllers.safety.SafetyMonitor.set_delay`); a delay beyond what the controllers
    are built for stops the robot and raises :class:`ControlAbort` with ``estimate_too_late``."""
    try:
        result = tare()
    except TimeoutError as exc:
        robot.stop()
        seen = monitor.received or raw is not None and raw.read() is not None
        raise ControlAbort(StopReason.STALE_ESTIMATE if seen else StopReason.NO_ESTIMATE, f"{prefix}{exc}") from exc
    if isinstance(result, Tare):
        try:
            monitor.set_delay(result.delay)  # None when its source does not say
        except ValueError as exc:
            robot.stop()
            raise ControlAbort(StopReason.ESTIMATE_TOO_LATE, f"{prefix}{exc}; the robot did not move") from exc
    return result


def wait_for_estimate(
    robot: StretchDriver,
    read: Callable[[], WrenchEstimate | None],
    *,
    poll: float,
    timeout: float = math.inf,
    accept: Callable[[WrenchEstimate], bool] | None = None,
    between: Callable[[], bool] | None = None,
) -> EstimateWait:
    """Read ``read()`` every ``poll`` s of driver time until it gives an estimate ``accept``
    takes (default: any estimate), for at most ``timeout`` s (default: no limit):
    :func:`robot_io.polling.poll_estimate` on the driver's clock.

    Each round: read; an accepted estimate ends the wait; else ``between()`` (e.g. a safety
    check) ends it when it returns True; else the deadline ends it; else sleep ``poll`` s.
    The robot is not stopped here: on a failed wait (``estimate`` None) the caller decides.
    """
    return poll_estimate(read, now=robot.now, sleep=robot.sleep, poll=poll, deadline=robot.now() + timeout,
                         accept=accept, between=between)


def wait_until_still(
    robot: StretchDriver,
    timeout: float,
    period: float,
    *,
    joints: Sequence[str] | None = None,
    each: Callable[[], None] | None = None,
) -> bool:
    """Sleep ``period`` s at a time (driver time) while any joint moves (or any of ``joints``),
    calling ``each()`` after every sleep (e.g. a safety check, which may raise); True once
    still, False when ``timeout`` s passed first (the robot is not stopped here)."""
    deadline = robot.now() + timeout
    while _moving(robot, joints):
        if robot.now() >= deadline:
            return False
        robot.sleep(period)
        if each is not None:
            each()
    return True


def collect_at_rest(
    robot: StretchDriver,
    settle: float,
    duration: float,
    cycle: Callable[[], tuple[WrenchEstimate | None, bool]],
    value: Callable[[WrenchEstimate], T],
) -> list[T]:
    """While the robot stands still for ``settle + duration`` s (driver time), run ``cycle()``
    (wait one control period, read and check: it returns the estimate and whether it is new)
    and gather ``value(estimate)`` of each new estimate captured after the first ``settle`` s.

    Why the settle: the error that made a controller stop is correlated in time, so the frames
    right after the stop would still carry it; averaging the later ones tells a real contact
    (the force stays) from a run of noise (it averages toward zero). The caller averages.
    """
    start = robot.now() + settle
    end = start + duration
    values: list[T] = []
    while robot.now() < end:
        est, is_new = cycle()
        if is_new and est is not None and est.t >= start:
            values.append(value(est))
    return values


def _moving(robot: StretchDriver, joints: Sequence[str] | None) -> bool:
    if joints is None:
        return robot.get_status().is_moving()
    return any(robot.get_status().is_moving(j) for j in joints)


__all__ = [
    "ControlAbort",
    "EstimateWait",
    "SOURCE_FRAMES",
    "TARE_TIMEOUT_FACTOR",
    "TARE_TIMEOUT_MIN_S",
    "base_frame_source",
    "collect_at_rest",
    "run_tare",
    "tare_timeout",
    "wait_for_estimate",
    "wait_until_still",
]
