"""The robot's recent statuses by time, so an estimate meets the state it was captured in.

An estimate arrives one delay after its capture; by then the joints have moved on. Whatever
compares an estimate with the robot's state (the frame transform, gravity compensation, the
effort cross-check) looks the state up at the estimate's capture time here instead of taking
the newest one, so both describe the same instant.
"""

from __future__ import annotations

import bisect
from collections import deque

from robot_io import RobotStatus

#: How far back (s) a history keeps statuses: longer than any delay the controllers allow
#: (``SafetyConfig.max_delay``, 0.3 s) with room for a slow control loop.
HISTORY_S = 1.0


class StatusHistory:
    """Statuses recorded as a controller reads them (:meth:`add`), looked up by time (:meth:`at`).

    Args:
        horizon: how long (s of driver time) statuses are kept, > 0.
    """

    def __init__(self, horizon: float = HISTORY_S) -> None:
        if not horizon > 0:
            raise ValueError(f"horizon must be > 0 s, got {horizon!r}")
        self.horizon = float(horizon)
        self._times: deque[float] = deque()
        self._statuses: deque[RobotStatus] = deque()

    def add(self, status: RobotStatus) -> None:
        """Record ``status`` (at its own ``time``, s); statuses older than the horizon go."""
        t = float(status.time)
        if self._times and t < self._times[-1]:
            self.clear()  # the clock went back (a new run on the same object): start afresh
        if self._times and t == self._times[-1]:
            self._statuses[-1] = status
        else:
            self._times.append(t)
            self._statuses.append(status)
        while len(self._times) > 1 and self._times[1] <= t - self.horizon:
            self._times.popleft()
            self._statuses.popleft()

    def at(self, t: float) -> RobotStatus | None:
        """The status in force at time ``t`` (s): the newest one recorded at or before ``t``;
        the oldest one kept for a ``t`` before all of them; None when nothing is recorded."""
        if not self._times:
            return None
        i = bisect.bisect_right(self._times, float(t) + 1e-9) - 1
        return self._statuses[max(i, 0)]

    def clear(self) -> None:
        """Forget every status."""
        self._times.clear()
        self._statuses.clear()

    def __len__(self) -> int:
        return len(self._times)


__all__ = ["HISTORY_S", "StatusHistory"]
