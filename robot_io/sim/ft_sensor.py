"""The simulated Stretch's reference force/torque sensor: what the authors' ATI Mini45 behind the
gripper reads, for labels (recording) and ground truth. Noiseless and without latency."""

from __future__ import annotations

import numpy as np

from ..wrench import WrenchEstimate
from .mock import MockStretch

_EXACT = np.zeros((6, 6))


class SimForceTorqueSensor:
    """The true wrench at the simulated sensor (sensor frame, N and N·m, the gripper's weight
    change from the level pose included, as a biased ATI reads it), with the Net F/T's software
    bias: :meth:`bias` zeroes the present reading.

    ``read()`` follows the wrench-source contract: the reading now (capture time
    ``robot.now()``, s), a new ``seq`` whenever the simulated clock has moved, never stale.
    """

    def __init__(self, robot: MockStretch) -> None:
        self.robot = robot
        self._bias = np.zeros(6)
        self._seq = 0
        self._t: float | None = None

    def read(self) -> WrenchEstimate:
        """The reading now, less the bias (N, N·m, sensor frame)."""
        t = self.robot.now()
        if t != self._t:
            self._seq += 1
            self._t = t
        return WrenchEstimate(t, self.robot.true_wrench("sensor") - self._bias, _EXACT, "sensor", seq=self._seq, arrived=t)

    def bias(self) -> None:
        """Zero the present reading (the Net F/T's bias command), with the gripper at rest."""
        self._bias = self.robot.true_wrench("sensor")


__all__ = ["SimForceTorqueSensor"]
