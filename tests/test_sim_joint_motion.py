"""Trapezoidal joint motion: reaches targets, respects speed, acceleration and soft limits."""

from __future__ import annotations

import math

import pytest

from robot_io.sim.joint_motion import HOLD, JointMotion
from robot_io.types import JointSpec

SPEC = JointSpec("lift", 0.0, 1.1, 0.11, 0.15, 0.2, 0.3, "m")
DT = 0.005


def _run(j: JointMotion, max_t: float = 30.0) -> tuple[float, list[float]]:
    t, vs = 0.0, []
    while j.moving and t < max_t:
        j.step(DT)
        vs.append(j.velocity)
        t += DT
    return t, vs


@pytest.mark.parametrize("distance", [0.3, 0.01, -0.2])
def test_reaches_target_within_limits(distance: float) -> None:
    j = JointMotion(SPEC, position=0.5)
    j.command_position(0.5 + distance, speed=0.1, accel=0.2)
    t, vs = _run(j)
    assert j.position == 0.5 + distance and j.velocity == 0.0 and j.mode == HOLD
    assert max(abs(v) for v in vs) <= 0.1 + 1e-12
    acc = [abs(b - a) / DT for a, b in zip([0.0] + vs, vs)]
    assert max(acc[:-1]) <= 0.2 * (1 + 1e-9)
    # settling on the target may take the last, slower-than-2·a·dt speed to zero in one step
    assert acc[-1] <= 2 * 0.2 * (1 + 1e-9)
    # time-optimal trapezoid (or triangle for short moves), within a few steps
    d = abs(distance)
    ideal = d / 0.1 + 0.1 / 0.2 if d > 0.1**2 / 0.2 else 2 * math.sqrt(d / 0.2)
    assert ideal - 2 * DT <= t <= ideal + 10 * DT


def test_velocity_mode_brakes_before_the_soft_limit() -> None:
    j = JointMotion(SPEC, position=1.0)
    j.command_velocity(0.15, accel=0.3)
    _run(j)
    assert j.position <= SPEC.upper and j.position > SPEC.upper - 1e-3
    assert j.mode == HOLD


def test_brake_stops_at_max_deceleration() -> None:
    j = JointMotion(SPEC, position=0.2)
    j.command_velocity(0.15, accel=0.3)
    for _ in range(200):
        j.step(DT)
    assert j.velocity == pytest.approx(0.15)
    p0 = j.position
    j.brake()
    t, vs = _run(j)
    assert t == pytest.approx(0.15 / SPEC.max_accel, abs=2 * DT)
    assert j.position - p0 == pytest.approx(0.15**2 / (2 * SPEC.max_accel), abs=1e-3)  # stopping distance v²/2a
    assert j.velocity == 0.0 and j.mode == HOLD
