"""One fixed-rate control tick on the driver's clock: :class:`ControlTick`.

A control loop does its cycle's work, then waits for the next tick, ``period`` s after the
last one. What happens when a cycle ran past its tick (an overrun) is the loop's choice,
:class:`Overrun`:

- :attr:`Overrun.CATCH_UP`: keep the schedule. The late cycle is followed at once by the
  next ones until the loop is back on its ticks, so the loop runs as many cycles per second
  of driver time as the rate says. A guarded move uses it: its travel bound looks one period
  ahead, and a cycle lost for good would let it travel a period further than it looked.
- :attr:`Overrun.SKIP`: drop the missed ticks and restart the schedule from the present
  time, so a late cycle is never followed by a burst of cycles without sleep. The wiper uses
  it: each of its cycles commands a step of motion sized for one period, and a burst would
  send several such steps in no time.

Only driver time is used (:meth:`StretchDriver.now` / :meth:`StretchDriver.sleep`), so a loop
runs the same, faster than real time, on a simulated driver.
"""

from __future__ import annotations

import enum

from robot_io import StretchDriver
from robot_io.util.validation import check_number


class Overrun(enum.Enum):
    """What a :class:`ControlTick` does after a cycle that ran past its tick."""

    #: Keep the schedule: the next ticks come without sleeping until it is met again.
    CATCH_UP = "catch_up"
    #: Restart the schedule from the present time: the missed ticks are dropped.
    SKIP = "skip"


class ControlTick:
    """Ticks every ``period`` s of driver time, from ``start`` (default: now).

    Args:
        robot: the driver whose clock ticks.
        period: the control period (s, > 0).
        overrun: what a late cycle does (:class:`Overrun`).
        min_sleep: the shortest wait (s, >= 0) worth a sleep; a wait up to this long counts as
            no time left. A guarded move gives 1e-9 s: its ticks are sums of periods, and what
            they differ from the clock by when on time is rounding, not time to wait.
        start: the driver time (s) of the first tick, the one the first cycle runs at
            (default: ``robot.now()``).

    Raises:
        ValueError: a non-finite or non-positive ``period``, a negative ``min_sleep``.
        TypeError: ``overrun`` not an :class:`Overrun`.
    """

    def __init__(self, robot: StretchDriver, period: float, *, overrun: Overrun, min_sleep: float = 0.0,
                 start: float | None = None) -> None:
        self.period = check_number("period", period, positive=True)
        self.min_sleep = check_number("min_sleep", min_sleep, nonneg=True)
        if not isinstance(overrun, Overrun):
            raise TypeError(f"overrun must be an Overrun, got {overrun!r}")
        self.robot = robot
        self.overrun = overrun
        #: the driver time (s) of the tick the present cycle runs at
        self.last: float = robot.now() if start is None else float(start)

    def restart(self) -> None:
        """Make the present driver time the tick the present cycle runs at (after a pause the
        loop did not tick through: a tare, another controller's motion)."""
        self.last = self.robot.now()

    def wait(self) -> None:
        """Sleep until the next tick, ``period`` s after the last (driver time); after an
        overrun, do what :attr:`overrun` says."""
        self.last += self.period
        wait = self.last - self.robot.now()
        if wait > self.min_sleep:
            self.robot.sleep(wait)
        elif self.overrun is Overrun.SKIP:
            self.last = self.robot.now()


__all__ = ["ControlTick", "Overrun"]
