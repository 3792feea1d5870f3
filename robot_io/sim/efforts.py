"""The simulated Stretch's motor efforts: what the contact and the gripper's weight exert on each
joint, in stretch_body's units and signs (docs/conventions.md), with friction play, slow drift
and noise as :class:`~robot_io.sim.mock_config.MockConfig` sets them.

Each motor supplies the opposite of its joint's load to hold still. The lift's feed-forward
current carries the arm's weight, so the steppers see the contact alone; the wrist servos also
hold the gripper's weight.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..kinematics import StretchKinematics
from ..specs import EffortConstants, joint_force_to_effort
from ..types import EFFORT_NAMES, JOINTS

__all__ = ["EFFORT_PLAY_JOINTS", "REALISTIC_EFFORT_DRIFT", "REALISTIC_EFFORT_PLAY", "SimEfforts"]

_LIFT, _ARM, _YAW, _PITCH, _ROLL = (JOINTS.index(n) for n in ("lift", "arm", "wrist_yaw", "wrist_pitch", "wrist_roll"))

#: Joints whose reported effort can lag the load by a friction band
#: (:attr:`~robot_io.sim.mock_config.MockConfig.effort_play`).
EFFORT_PLAY_JOINTS: tuple[str, ...] = ("lift", "arm", "wrist_roll", "wrist_pitch", "wrist_yaw")
#: Friction bands of about a real Stretch's size: the lift's belt and carriage and the arm's
#: telescoping sections (N), the wrist servos' gear trains (N·m). Sized with
#: ``benchmarks/effort_realism.py`` so that an MLP on the six efforts reads the wrench about as
#: poorly as the paper's Effort Baseline did on a real robot (0.80 of the Mean-Guesser's RMSE_F,
#: 0.63 of its RMSE_T, tendon gripper).
REALISTIC_EFFORT_PLAY: dict[str, float] = {"lift": 12.0, "arm": 9.0, "wrist_roll": 0.225, "wrist_pitch": 0.3,
                                           "wrist_yaw": 0.225}
#: Slow drifts of the efforts (standard deviations, N and N·m;
#: :attr:`~robot_io.sim.mock_config.MockConfig.effort_drift`), sized with the bands above.
REALISTIC_EFFORT_DRIFT: dict[str, float] = {"lift": 6.0, "arm": 4.5, "wrist_roll": 0.15, "wrist_pitch": 0.225,
                                            "wrist_yaw": 0.15}


def _play(output: float, load: float, width: float) -> float:
    """The backlash ("play") operator: ``output`` follows ``load`` only once they differ by more
    than ``width / 2``, then trails it by that much."""
    half = 0.5 * width
    return min(max(output, load - half), load + half)


class SimEfforts:
    """The efforts one simulated robot reports, reading after reading.

    Args:
        kinematics: the robot's model (its sensor Jacobian maps wrenches onto the joints).
        constants: the stepper constants the lift's and arm's efforts are computed with.
        seed: seeds the noise and the drift (the robot's seed).

    Each reading takes the noise, friction bands and drifts it is given: the robot's config as
    it is then (:attr:`~robot_io.sim.mock_config.MockConfig.effort_noise_pct`, ``effort_play``, ``effort_drift``).
    """

    def __init__(self, kinematics: StretchKinematics, constants: EffortConstants, seed: int) -> None:
        self._kinematics = kinematics
        self._constants = constants
        self._rng = np.random.default_rng([seed, 1])
        self._play: dict[str, float] = {}  # the lagging loads (effort_play)
        drift_rng = np.random.default_rng([seed, 7])
        # per joint: a constant and three (amplitude, frequency (Hz), phase) for effort_drift
        self._drift = {name: (drift_rng.normal() / math.sqrt(2.0), drift_rng.normal(size=3) / math.sqrt(3.0),
                              drift_rng.uniform(1 / 60, 1 / 10, size=3), drift_rng.uniform(0, 2 * math.pi, size=3))
                       for name in EFFORT_PLAY_JOINTS}
        self._memo: tuple | None = None  # (physics state, noiseless efforts)

    def read(self, noise_pct: float, play: Mapping[str, float], drift: Mapping[str, float], q: np.ndarray,
             contact_wrench: np.ndarray, true_wrench: np.ndarray, tare_gravity: np.ndarray, holding: bool,
             t: float) -> dict[str, float]:
        """One reading of the six efforts (%, :data:`~robot_io.EFFORT_NAMES`).

        Args:
            noise_pct: the reading's noise std (%).
            play: friction band per joint of :data:`EFFORT_PLAY_JOINTS` (N, N·m).
            drift: drift std per joint of :data:`EFFORT_PLAY_JOINTS` (N, N·m).
            q: the robot's configuration.
            contact_wrench: the contact wrench at the sensor (N, N·m, sensor frame).
            true_wrench: the sensor's true wrench (the contact plus the gripper's weight, less
                the tare's).
            tare_gravity: the gripper's weight at the tare (N, N·m, sensor frame).
            holding: whether the gripper squeezes something.
            t: simulated time (s).
        """
        state = (q, contact_wrench, true_wrench, holding)
        memo = self._memo
        plain = not play and not drift
        if plain and memo is not None and all(a is b for a, b in zip(memo[0], state)):
            # the physics state is the very same (a second status at one instant, or at rest):
            # the same noiseless efforts
            return self._noisy(memo[1], noise_pct)
        jt = self._kinematics.sensor_jacobian(q).T
        tau_c = jt @ contact_wrench
        tau = jt @ (true_wrench + tare_gravity)
        load = {"lift": tau_c[_LIFT], "arm": tau_c[_ARM], "wrist_roll": tau[_ROLL], "wrist_pitch": tau[_PITCH],
                "wrist_yaw": tau[_YAW]}
        for name, width in play.items():
            true_load = float(load[name])
            load[name] = self._play[name] = _play(self._play.get(name, true_load), true_load, float(width))
        for name, sd in drift.items():
            const, amp, freq, phase = self._drift[name]
            wander = float(np.sum(amp * np.sin(2 * math.pi * freq * t + phase)))
            load[name] += float(sd) * (const + wander / math.sqrt(2.0))
        c = self._constants
        e = np.array([
            joint_force_to_effort("lift", load["lift"], c),
            joint_force_to_effort("arm", load["arm"], c),
            joint_force_to_effort("wrist_roll", load["wrist_roll"]),
            joint_force_to_effort("wrist_pitch", load["wrist_pitch"]),
            joint_force_to_effort("wrist_yaw", load["wrist_yaw"]),
            -40.0 if holding else 0.0,  # a squeezing gripper reads about -40 % while it holds something
        ])
        if plain:
            self._memo = (state, e)
        return self._noisy(e, noise_pct)

    def _noisy(self, e: np.ndarray, noise_pct: float) -> dict[str, float]:
        """The noiseless efforts ``e`` with this reading's noise (std ``noise_pct`` %), clipped to
        ±100 % (np.clip's values)."""
        e = e + self._rng.normal(0.0, noise_pct, size=6)
        return {name: min(max(x, -100.0), 100.0) for name, x in zip(EFFORT_NAMES, e.tolist())}
