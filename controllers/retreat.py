"""Relieve a contact without trusting the wrench: back the joints off along the last motion.

When a controller or skill fails while it may be pressing on something (a frozen or blind
sensor, a force over the limit, an exception), stopping is not enough: a stopped gripper keeps
pressing with whatever force it had. :func:`back_off` moves the joints of the last approaching
motion back by a small stated distance, then stops. It reads no estimate (the estimate may be
what failed): moving back along the approach can only lower the contact force. It still
refuses to move while run-stopped, keeps every target within the soft limits, bounds the time,
and stops the robot on any error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from robot_io import JOINTS, StretchDriver
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.validation import check_number

from .runtime import wait_until_still

#: Default back-off distance (m): more than the surface compresses under the 25 N force limit,
#: so the contact is relieved. Sized on the simulator's softest default surface, the mattress
#: (800 N/m per fingertip, 1.6 kN/m under two: 16 mm at 25 N); a softer real surface needs at
#: least the force limit over its stiffness.
DEFAULT_BACKOFF_M = 0.03
#: Default back-off speed (m/s, or rad/s for a rotary joint), along the motion.
DEFAULT_BACKOFF_SPEED = 0.05


@dataclass(frozen=True)
class BackOffResult:
    """What :func:`back_off` did.

    Attributes:
        distance: how far the robot moved back along the reversed motion (m, or rad for a
            rotary joint), >= 0 when it moved away.
        positions: joint positions at the end (joint units).
        completed: the whole distance was moved (False: run-stopped, a soft limit, the time
            bound, or an error; see ``detail``).
        detail: what stopped it short, "" when completed.
    """

    distance: float
    positions: dict[str, float] = field(default_factory=dict)
    completed: bool = True
    detail: str = ""

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return {"distance": self.distance, "positions": dict(self.positions), "completed": self.completed,
                "detail": self.detail}


def back_off(
    robot: StretchDriver,
    motion: Mapping[str, float],
    distance: float = DEFAULT_BACKOFF_M,
    *,
    speed: float = DEFAULT_BACKOFF_SPEED,
    period: float = 1 / CAMERA_RATE_HZ,
    timeout: float = 5.0,
) -> BackOffResult:
    """Stop, then move back by ``distance`` opposite ``motion``, and stop again.

    Args:
        robot: the driver.
        motion: the last approaching motion as joint rates per unit of travel, e.g.
            ``{"lift": -1.0}`` for a descent of the lift, or the three rates of a Cartesian
            move through ``base_x``, ``lift`` and ``arm``. Each joint moves by
            ``-rate * distance`` (clipped to its soft limits).
        distance: how far to back off (m, or rad), > 0.
        speed: rate of travel of the back-off (m/s or rad/s), > 0; each joint's share is capped
            at its max speed.
        period: how often the motion is watched (s of driver time).
        timeout: longest time (s of driver time) for stopping and backing off together.

    Returns:
        A :class:`BackOffResult`; never raises for a driver failure (the robot is stopped and
        the error is in ``detail``).

    Raises:
        ValueError: a bad ``distance``, ``speed``, ``period``, ``timeout`` or ``motion``.
    """
    distance = check_number("back_off distance", distance, positive=True)
    speed = check_number("back_off speed", speed, positive=True)
    period = check_number("back_off period", period, positive=True)
    timeout = check_number("back_off timeout", timeout, positive=True)
    rates = {j: check_number(f"back_off motion[{j!r}]", r) for j, r in motion.items()}
    for j in rates:
        if j not in JOINTS or j == "gripper":
            raise ValueError(f"back_off: {j!r} is not a joint that can back off; expected one of {', '.join(JOINTS[:-1])}")
    norm2 = sum(r * r for r in rates.values())
    if norm2 < 1e-18:
        raise ValueError(f"back_off: motion has no non-zero rate: {dict(motion)!r}")
    start: dict[str, float] = {}
    try:
        robot.stop()
        deadline = robot.now() + timeout  # for stopping and backing off together
        wait_until_still(robot, timeout, period)
        status = robot.get_status()
        start = status.positions()
        if status.runstop or robot.runstopped:
            return BackOffResult(0.0, start, False, "run-stopped: the robot cannot back off until the run-stop is released")
        detail = ""
        for j, r in rates.items():
            if abs(r) < 1e-12:
                continue
            spec = robot.spec(j)
            target = start[j] - r * distance
            clipped = min(max(target, spec.lower), spec.upper)
            if abs(clipped - target) > 1e-9:
                detail = f"{j} backs off only to its soft limit {clipped:.4f}"
            if abs(clipped - start[j]) < 1e-9:
                continue
            share = min(spec.max_speed, max(abs(r) * speed / math.sqrt(norm2), 1e-3))
            robot.move_to(j, clipped, speed=share)
        while robot.now() < deadline:
            robot.sleep(period)
            status = robot.get_status()
            if status.runstop:
                robot.stop()
                detail = "the run-stop was engaged while backing off"
                break
            if not any(status.is_moving(j) for j in rates):
                break
        else:
            robot.stop()
            detail = detail or f"the back-off did not finish within {timeout} s"
        end = robot.get_status().positions()
    except Exception as exc:  # noqa: BLE001 - the robot must end stopped; the caller reports
        try:
            robot.stop()
        except Exception:  # noqa: BLE001
            pass
        return BackOffResult(_travelled(rates, start, start, norm2), dict(start), False,
                             f"backing off failed: {type(exc).__name__}: {exc}")
    moved = _travelled(rates, start, end, norm2)
    completed = not detail and moved >= distance - 1e-3
    return BackOffResult(moved, end, completed, detail if not completed else "")


def halt(robot: StretchDriver, timeout: float = 2.0, period: float = 0.01) -> str:
    """Stop every joint and wait (driver time, at most ``timeout`` s, in ``period`` steps) until
    none moves.

    Returns "" or the text of the error that stopping raised (it is not re-raised: the caller
    is already reporting a failure).
    """
    try:
        robot.stop()
        wait_until_still(robot, timeout, period)
        return ""
    except Exception as exc:  # noqa: BLE001 - a failing driver must not hide the original error
        return f"{type(exc).__name__}: {exc}"


def _travelled(rates: Mapping[str, float], start: Mapping[str, float], end: Mapping[str, float], norm2: float) -> float:
    """Travel along the reversed motion between two joint states (m or rad)."""
    if not start or not end:
        return 0.0
    return -sum(r * (end[j] - start[j]) for j, r in rates.items()) / math.sqrt(norm2)


__all__ = ["BackOffResult", "DEFAULT_BACKOFF_M", "DEFAULT_BACKOFF_SPEED", "back_off", "halt"]
