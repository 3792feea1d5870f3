"""A driver clock only, for tests of loops that need nothing but time: ``now()`` and ``sleep()``."""

from __future__ import annotations


class Clock:
    """A driver clock only: ``now()`` and ``sleep()``, which records each sleep and advances
    ``t`` by it; a test moves ``t`` itself for the work a cycle takes."""

    def __init__(self) -> None:
        self.t = 0.0
        self.sleeps: list[float] = []

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.t += seconds
