"""A conformance suite that any :class:`~robot_io.StretchDriver` can be run through.

Each check takes a freshly opened driver, makes only small motions (a few cm, a few tenths of a
radian) around its present pose, and raises :class:`ConformanceError` with a message on a
failure. Run them all with :func:`run_conformance` or one by one from pytest::

    @pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
    def test_my_driver(check):
        with MyDriver() as robot:
            check(robot)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from robot_io.driver import CameraFrame, StretchDriver
from robot_io.types import (
    EFFORT_NAMES,
    JOINTS,
    DriverClosedError,
    InvalidCommandError,
    JointLimitError,
    RobotStatus,
    RunstopError,
    UnknownJointError,
)


class ConformanceError(AssertionError):
    """A driver that does not behave as the :class:`StretchDriver` contract says."""


def _expect(condition: bool, message: str) -> None:
    if not condition:
        raise ConformanceError(message)


def _raises(exc: type[BaseException], fn: Callable[[], object], what: str, must_mention: tuple[str, ...] = ()) -> str:
    try:
        fn()
    except exc as e:
        text = str(e)
        for word in must_mention:
            _expect(word in text, f"{what}: the error message {text!r} does not mention {word!r}")
        return text
    except Exception as e:  # noqa: BLE001 - report the wrong exception type
        raise ConformanceError(f"{what}: expected {exc.__name__}, got {type(e).__name__}: {e}") from e
    raise ConformanceError(f"{what}: expected {exc.__name__}, nothing was raised")


def _travel_time(robot: StretchDriver, joint: str, distance: float, speed: float | None = None) -> float:
    spec = robot.spec(joint)
    v = speed or spec.default_speed
    a = spec.default_accel
    return abs(distance) / v + v / a + 1.0


def _small_target(robot: StretchDriver, joint: str, step: float) -> float:
    """A position ``step`` away from the present one that stays inside the limits."""
    spec = robot.spec(joint)
    p = robot.get_status().position(joint)
    return p + step if p + step <= spec.upper else p - step


# ---------------------------------------------------------------------------------- checks
def check_status_record(robot: StretchDriver) -> None:
    """get_status() has every joint, the six efforts, the run-stop and the driver's time."""
    s = robot.get_status()
    _expect(isinstance(s, RobotStatus), f"get_status() returned {type(s).__name__}, not RobotStatus")
    _expect(tuple(s.joints) == JOINTS, f"status joints {tuple(s.joints)} != {JOINTS}")
    _expect(tuple(s.efforts) == EFFORT_NAMES, f"status efforts {tuple(s.efforts)} != {EFFORT_NAMES}")
    for name, js in s.joints.items():
        _expect(math.isfinite(js.position) and math.isfinite(js.velocity), f"{name}: non-finite state {js}")
        spec = robot.spec(name)
        _expect(spec.lower - 1e-6 <= js.position <= spec.upper + 1e-6, f"{name}: position {js.position} outside limits")
    for name, e in s.efforts.items():
        _expect(math.isfinite(e) and -100.0 <= e <= 100.0, f"{name}: effort {e} not a finite % in [-100, 100]")
    _expect(isinstance(s.runstop, bool), "runstop must be a bool")
    _expect(abs(s.time - robot.now()) < 0.5, f"status time {s.time} is far from now() {robot.now()}")
    _expect(set(robot.joint_specs) == set(JOINTS), "joint_specs must cover every joint")


def check_clock(robot: StretchDriver) -> None:
    """now() never goes back and sleep(dt) waits at least dt (within one physics step)."""
    t0 = robot.now()
    robot.sleep(0.1)
    t1 = robot.now()
    _expect(t1 >= t0 + 0.1 - 0.011, f"sleep(0.1) advanced the clock by only {t1 - t0:.4f} s")
    robot.sleep(0.0)
    _expect(robot.now() >= t1, "now() went backwards")
    _raises(InvalidCommandError, lambda: robot.sleep(-1.0), "sleep(-1)")
    _raises(InvalidCommandError, lambda: robot.sleep(float("nan")), "sleep(nan)")


def check_move_to_reaches_target(robot: StretchDriver) -> None:
    """move_to starts motion at once, reports moving, and settles on the target."""
    for joint, step in (("lift", 0.03), ("arm", 0.03), ("wrist_pitch", 0.2), ("base_x", 0.03)):
        target = _small_target(robot, joint, step)
        robot.move_to(joint, target)
        robot.sleep(0.05)
        _expect(robot.get_status().is_moving(joint), f"{joint}: not moving 50 ms after move_to")
        done = robot.wait_until_stopped(timeout=_travel_time(robot, joint, step))
        _expect(done, f"{joint}: still moving after the expected travel time")
        p = robot.get_status().position(joint)
        _expect(abs(p - target) < 1e-3 * max(1.0, abs(target)), f"{joint}: stopped at {p}, target {target}")


def check_move_by_is_relative(robot: StretchDriver) -> None:
    """move_by(joint, d) ends at the start position plus d."""
    for joint, step in (("lift", 0.02), ("wrist_yaw", 0.1)):
        p0 = robot.get_status().position(joint)
        d = step if p0 + step <= robot.spec(joint).upper else -step
        robot.move_by(joint, d)
        robot.wait_until_stopped(timeout=_travel_time(robot, joint, d))
        p1 = robot.get_status().position(joint)
        _expect(abs(p1 - (p0 + d)) < 1e-3, f"{joint}: move_by({d}) from {p0} ended at {p1}")


def check_speed_and_acceleration_limits(robot: StretchDriver) -> None:
    """During a move the joint never exceeds the commanded speed nor its acceleration limit."""
    joint = "lift"
    spec = robot.spec(joint)
    speed = 0.5 * spec.max_speed
    target = _small_target(robot, joint, 0.06)
    robot.move_to(joint, target, speed=speed)
    prev_v, prev_t, peak = 0.0, robot.now(), 0.0
    deadline = prev_t + _travel_time(robot, joint, 0.06, speed)
    while robot.get_status().is_moving(joint) and robot.now() < deadline:
        robot.sleep(0.02)
        s = robot.get_status()
        v, t = s.velocity(joint), s.time
        peak = max(peak, abs(v))
        _expect(abs(v) <= speed * 1.02 + 1e-9, f"{joint}: velocity {v} above the commanded {speed}")
        if t > prev_t:
            acc = abs(v - prev_v) / (t - prev_t)
            _expect(acc <= spec.max_accel * 1.05 + 1e-6, f"{joint}: acceleration {acc:.3f} above {spec.max_accel}")
        prev_v, prev_t = v, t
    _expect(peak > 0.5 * speed, f"{joint}: never came near the commanded speed (peak {peak})")


def check_limits_and_bad_input(robot: StretchDriver) -> None:
    """Commands beyond limits, NaN, inf, unknown joints and bad speeds raise clear errors and do not move."""
    before = robot.get_status().positions()
    for joint in ("lift", "arm", "wrist_pitch", "gripper"):
        spec = robot.spec(joint)
        over = spec.upper + 0.5
        _raises(JointLimitError, lambda: robot.move_to(joint, over), f"move_to({joint}, {over})", (joint, "upper limit"))
        under = spec.lower - 0.5
        _raises(JointLimitError, lambda: robot.move_to(joint, under), f"move_to({joint}, {under})", (joint, "lower limit"))
        _raises(InvalidCommandError, lambda: robot.move_to(joint, float("nan")), f"move_to({joint}, nan)", (joint,))
        _raises(InvalidCommandError, lambda: robot.move_to(joint, float("inf")), f"move_to({joint}, inf)", (joint,))
    _raises(JointLimitError, lambda: robot.move_by("lift", 5.0), "move_by(lift, 5.0)", ("lift",))
    _raises(UnknownJointError, lambda: robot.move_to("elbow", 0.1), "move_to(elbow)", ("elbow",))
    _raises(UnknownJointError, lambda: robot.get_status().position("elbow"), "status.position(elbow)")
    _raises(InvalidCommandError, lambda: robot.move_to("lift", "high"), "move_to(lift, 'high')")  # type: ignore[arg-type]
    lift = robot.get_status().position("lift")
    fast = robot.spec("lift").max_speed * 2
    _raises(JointLimitError, lambda: robot.move_to("lift", lift, speed=fast), "move_to(lift, speed too high)", ("lift",))
    _raises(InvalidCommandError, lambda: robot.move_to("lift", lift, speed=-0.1), "move_to(lift, negative speed)")
    big_a = robot.spec("lift").max_accel * 2
    _raises(JointLimitError, lambda: robot.move_to("lift", lift, accel=big_a), "move_to(lift, accel too high)", ("lift",))
    _raises(InvalidCommandError, lambda: robot.set_velocity("lift", 0.01, accel=0.0), "set_velocity(lift, accel 0)")
    _raises(UnknownJointError, lambda: robot.set_velocity("gripper", 1.0), "set_velocity(gripper)")
    _raises(JointLimitError, lambda: robot.set_velocity("arm", 10.0), "set_velocity(arm, 10)", ("arm",))
    for poll in (0.0, -0.01, float("nan")):  # a poll of 0 would never let the clock advance
        _raises(InvalidCommandError, lambda: robot.wait_until_stopped(timeout=0.1, poll=poll),
                f"wait_until_stopped(poll={poll})", ("poll",))
    robot.sleep(0.1)
    after = robot.get_status()
    for joint, p in before.items():
        _expect(abs(after.position(joint) - p) < 1e-9, f"{joint}: moved after rejected commands")
    _expect(not after.is_moving(), "a rejected command started motion")


def check_velocity_command(robot: StretchDriver) -> None:
    """set_velocity moves a joint in the commanded direction; stop() ends it."""
    joint = "arm"
    p0 = robot.get_status().position(joint)
    v = 0.05 if p0 < robot.spec(joint).upper - 0.05 else -0.05
    robot.set_velocity(joint, v)
    robot.sleep(0.5)
    p1 = robot.get_status().position(joint)
    _expect((p1 - p0) * v > 0, f"{joint}: set_velocity({v}) moved from {p0} to {p1}")
    robot.stop()
    robot.wait_until_stopped(timeout=2.0)
    _expect(not robot.get_status().is_moving(joint), f"{joint}: still moving after stop()")


def check_stop_halts_everything(robot: StretchDriver) -> None:
    """stop() halts every joint within its braking time."""
    moves = {"lift": 0.05, "arm": 0.05, "wrist_yaw": 0.3, "base_x": 0.05}
    for joint, step in moves.items():
        robot.move_to(joint, _small_target(robot, joint, step))
    robot.sleep(0.2)
    _expect(robot.get_status().is_moving(), "nothing moving before stop()")
    robot.stop()
    brake = max(robot.spec(j).max_speed / robot.spec(j).max_accel for j in moves) + 0.1
    robot.sleep(brake)
    s = robot.get_status()
    _expect(not s.is_moving(), f"still moving {brake:.2f} s after stop(): {[j for j in JOINTS if s.is_moving(j)]}")
    p = s.positions()
    robot.sleep(0.2)
    p2 = robot.get_status().positions()
    _expect(all(abs(p2[j] - p[j]) < 1e-9 for j in JOINTS), "joints drifted after stop()")


def check_runstop(robot: StretchDriver) -> None:
    """runstop() stops motion and refuses commands until reset_runstop()."""
    robot.move_to("lift", _small_target(robot, "lift", 0.05))
    robot.sleep(0.1)
    robot.runstop()
    _expect(robot.runstopped and robot.get_status().runstop, "runstop not reported")
    robot.sleep(robot.spec("lift").max_speed / robot.spec("lift").max_accel + 0.1)
    _expect(not robot.get_status().is_moving(), "still moving under run-stop")
    _raises(RunstopError, lambda: robot.move_by("lift", 0.01), "move_by while run-stopped", ("run-stop",))
    _raises(RunstopError, lambda: robot.set_velocity("arm", 0.01), "set_velocity while run-stopped")
    robot.reset_runstop()
    _expect(not robot.runstopped, "runstop still engaged after reset_runstop()")
    robot.move_by("wrist_yaw", 0.05 if robot.get_status().position("wrist_yaw") < 0 else -0.05)
    robot.wait_until_stopped(timeout=3.0)


def check_context_manager_stops(robot: StretchDriver) -> None:
    """Leaving a with-block stops the robot, also when the block raised. (The block is entered
    on a :class:`~robot_io.forwarding.ForwardingDriver` around ``robot``: its end stops
    ``robot`` and closes only the wrapper, so that ``robot`` can then be watched.)"""
    from robot_io.forwarding import ForwardingDriver

    try:
        with ForwardingDriver(robot):
            robot.set_velocity("arm", 0.05 if robot.get_status().position("arm") < 0.3 else -0.05)
            robot.sleep(0.1)
            raise KeyboardInterrupt("operator abort")
    except KeyboardInterrupt:
        pass
    else:  # pragma: no cover - the block always raises
        raise ConformanceError("the exception did not propagate out of the with-block")
    robot.sleep(robot.spec("arm").max_speed / robot.spec("arm").max_accel + 0.1)
    _expect(not robot.get_status().is_moving(), "still moving after the with-block exited on an exception")


def check_gripper(robot: StretchDriver) -> None:
    """open_gripper/close_gripper move the gripper to its limits; the aperture follows."""
    robot.open_gripper()
    robot.wait_until_stopped(timeout=5.0)
    s = robot.get_status()
    _expect(abs(s.position("gripper") - robot.spec("gripper").upper) < 1e-3, "gripper did not open fully")
    open_gap = s.gripper_aperture_m
    robot.close_gripper()
    robot.wait_until_stopped(timeout=5.0)
    s = robot.get_status()
    _expect(abs(s.position("gripper") - robot.spec("gripper").lower) < 1e-3, "gripper did not close fully")
    _expect(s.gripper_aperture_m < open_gap, "aperture did not shrink on closing")


def check_camera_frame(robot: StretchDriver) -> None:
    """get_frame() gives a BGR uint8 H x W x 3 image with a capture time no later than now()."""
    f = robot.get_frame()
    _expect(isinstance(f, CameraFrame), f"get_frame() returned {type(f).__name__}")
    img = f.image
    _expect(isinstance(img, np.ndarray) and img.dtype == np.uint8, "frame image must be a uint8 array")
    _expect(img.ndim == 3 and img.shape[2] == 3, f"frame image must be H x W x 3, got {img.shape}")
    _expect(f.t <= robot.now() + 1e-9 and robot.now() - f.t < 1.0, f"frame time {f.t} vs now {robot.now()}")


def check_closed_refuses_every_command(robot: StretchDriver) -> None:
    """After close() every command raises DriverClosedError naming it; close() again and the
    end of a with-block on the closed driver raise nothing. (Closes ``robot``: run it last.)"""
    robot.close()
    _expect(robot.closed, "closed is False after close()")
    commands: dict[str, Callable[[], object]] = {
        "get_status": robot.get_status,
        "move_to": lambda: robot.move_to("lift", robot.spec("lift").lower),
        "move_by": lambda: robot.move_by("lift", 0.01),
        "set_velocity": lambda: robot.set_velocity("arm", 0.01),
        "open_gripper": robot.open_gripper,
        "close_gripper": robot.close_gripper,
        "stop": robot.stop,
        "sleep": lambda: robot.sleep(0.01),
        "wait_until_stopped": lambda: robot.wait_until_stopped(timeout=0.1),
        "get_frame": robot.get_frame,
        "runstop": robot.runstop,
        "reset_runstop": robot.reset_runstop,
    }
    for name, command in commands.items():
        _raises(DriverClosedError, command, f"{name} after close()", (name, "closed"))
    robot.close()
    with robot:
        pass


#: Every check, in a safe order for a real robot (the last one closes the driver).
CHECKS: tuple[Callable[[StretchDriver], None], ...] = (
    check_status_record,
    check_clock,
    check_camera_frame,
    check_limits_and_bad_input,
    check_move_to_reaches_target,
    check_move_by_is_relative,
    check_speed_and_acceleration_limits,
    check_velocity_command,
    check_stop_halts_everything,
    check_runstop,
    check_gripper,
    check_context_manager_stops,
    check_closed_refuses_every_command,
)


@dataclass(frozen=True)
class ConformanceResult:
    """Outcome of one check: its name, whether it passed, and the failure message."""

    name: str
    passed: bool
    message: str = ""


def run_conformance(make_driver: Callable[[], StretchDriver]) -> list[ConformanceResult]:
    """Run every check on a fresh driver from ``make_driver``; the driver is stopped after each."""
    results = []
    for check in CHECKS:
        robot = make_driver()
        try:
            check(robot)
            results.append(ConformanceResult(check.__name__, True))
        except ConformanceError as e:
            results.append(ConformanceResult(check.__name__, False, str(e)))
        finally:
            if not robot.closed:
                robot.stop()
            robot.close()
    return results
