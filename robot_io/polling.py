"""Polling a wrench source on any clock: wait for one estimate a caller accepts
(:func:`poll_estimate`), or gather ``n`` new ones (:func:`collect_estimates`).

One loop for every wait on estimates: the controllers' first estimate and tares run it on the
driver's clock (``robot.now`` / ``robot.sleep``), the live visual sensor's tare on its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .wrench import NewEstimates, WrenchEstimate


@dataclass(frozen=True)
class EstimateWait:
    """How :func:`poll_estimate` ended.

    Attributes:
        estimate: the accepted estimate; None when the wait ended without one.
        last: the last value read (an estimate or None).
        seen: whether any estimate was read at all.
    """

    estimate: WrenchEstimate | None
    last: WrenchEstimate | None
    seen: bool


def poll_estimate(
    read: Callable[[], WrenchEstimate | None],
    *,
    now: Callable[[], float],
    sleep: Callable[[float], None],
    poll: float,
    deadline: float,
    accept: Callable[[WrenchEstimate], bool] | None = None,
    between: Callable[[], bool] | None = None,
) -> EstimateWait:
    """Read ``read()`` every ``poll`` s until it gives an estimate ``accept`` takes (default:
    any), or until ``now()`` reaches ``deadline`` (s, on the same clock).

    Each round: read; an accepted estimate ends the wait; else ``between()`` (e.g. a safety
    check) ends it when it returns True; else the deadline ends it; else ``sleep(poll)``.
    Nothing is stopped here: on a failed wait (``estimate`` None) the caller decides.
    """
    seen = False
    while True:
        est = read()
        if est is not None:
            seen = True
            if accept is None or accept(est):
                return EstimateWait(est, est, True)
        if between is not None and between():
            return EstimateWait(None, est, seen)
        if now() >= deadline:
            return EstimateWait(None, est, seen)
        sleep(poll)


def collect_estimates(
    read: Callable[[], WrenchEstimate | None],
    n: int,
    *,
    now: Callable[[], float],
    sleep: Callable[[float], None],
    poll: float,
    timeout: float,
    accept: Callable[[WrenchEstimate], bool] | None = None,
    what: str = "fresh estimates",
) -> list[WrenchEstimate]:
    """``n`` estimates with distinct sequence numbers that ``accept`` takes (default: any), read
    again at once after each and every ``poll`` s otherwise, within ``timeout`` s of ``now()``.

    Raises:
        ValueError: ``n`` < 1.
        TimeoutError: fewer than ``n`` arrived in time; the message says how many ``what``.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    out: list[WrenchEstimate] = []
    deadline = now() + timeout
    taken = NewEstimates()

    def new(est: WrenchEstimate) -> bool:
        return taken.is_new(est) and (accept is None or accept(est))

    while len(out) < n:
        got = poll_estimate(read, now=now, sleep=sleep, poll=poll, deadline=deadline, accept=new)
        if got.estimate is None:
            raise TimeoutError(f"only {len(out)} of {n} {what} arrived within {timeout} s")
        taken.take(got.estimate)
        out.append(got.estimate)
    return out


__all__ = ["EstimateWait", "collect_estimates", "poll_estimate"]
