"""The real Stretch: :class:`StretchBodyDriver` implements :class:`~robot_io.StretchDriver` over
Hello Robot's ``stretch_body`` (the ``stretch`` extra).

stretch_body is imported only by :meth:`StretchBodyDriver.open`; the constructor takes an
already started ``stretch_body.robot.Robot`` (or anything shaped like one), so tests inject a
fake and a user can share one robot object with other code.

Commands: lift and arm ``move_to``/``move_by``/``set_velocity`` then ``robot.push_command()``;
the base ``translate_by``/``rotate_by``/``set_translate_velocity``/``set_rotational_velocity``
(both velocities at once: ``set_velocity``) then ``push_command()``; wrist and gripper
``robot.end_of_arm.move_to``/``move_by``/``set_velocity`` (written to the servos at once).
Run-stop through ``robot.pimu``.

What the real stretch_body does and the driver therefore does:

* ``stop()``: lift, arm and base get a zero increment (``move_by(0)``/``translate_by(0)``: the
  stepper's motion generator brakes where it is); the gripper ``move_by(0)`` (StretchGripper
  re-reads its position and moves there); the wrist servos ``quick_stop()`` (torque off and on:
  the servo holds where it is; DynamixelHelloXL430.move_by ignores steps of 2e-5 rad or less), and
  a servo left in velocity mode also gets its last position as target (``move_to``, which puts
  it back in position mode).
* ``base_theta``: ``status['base']['theta']`` is wrapped to [0, 2π); the driver unwraps it
  (continuous from the first status, which it maps into (-π, π]).
* The base's two wheels take one command: a translation and a rotation replace each other. Two
  base velocities are composed (``base.set_velocity(v, w)``); any other base command while the
  other base joint still moves under its own command raises :class:`~robot_io.DriverError`.
* ``reset_runstop()`` waits until the pimu, every stepper (``runstop_on``) and every servo
  (``was_runstopped``, cleared by stretch_body's sentry) accept commands again.
* A joint that is not homed (stepper ``pos_calibrated``, servo ``is_calibrated``) refuses commands
  (stretch_body would drop them silently).
* Ranges, effort constants and the gripper's range come from the robot's own parameters.
"""

from __future__ import annotations

import copy
import importlib
import math
import time
from dataclasses import dataclass, field, fields
from typing import Callable, Mapping, Protocol

from ..driver import CameraFrame, StretchDriver
from ..specs import ARM_FORCE_N_PER_A, LIFT_FORCE_N_PER_A, gripper_aperture_m
from ..types import JOINTS, DriverError, JointState, RobotConnectionError, RobotStatus, check_finite
from ..util.config import ConfigBase, check_fields
from ..wrench import WrenchSource
from .efforts import LegacyForceModel, authors_efforts, legacy_forces, status_efforts
from .fleet import fleet_directory
from .guard import StretchBodyError, call_stretch_body
from .status import (
    END_OF_ARM_JOINTS,
    STEPPER_DEVICES,
    check_end_of_arm,
    effort_constants,
    joint_specs,
    model_from_params,
    servo_ranges,
    stepper_moving,
)

_TWO_PI = 2.0 * math.pi
#: The steppers whose ``runstop_on`` must clear after a run-stop reset (robot attribute paths).
_STEPPERS: tuple[tuple[str, ...], ...] = (("lift", "motor"), ("arm", "motor"), ("base", "left_wheel"),
                                          ("base", "right_wheel"))


def wrap_to_pi(angle: float) -> float:
    """``angle`` (rad) mapped into (-π, π]."""
    a = math.fmod(float(angle) + math.pi, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - math.pi


class Clock(Protocol):
    """The driver's time source: ``now()`` in s and ``sleep(seconds)``."""

    def now(self) -> float:
        """The time (s, monotonic)."""

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` (s) of this clock's time."""


class MonotonicClock:
    """Wall time: :func:`time.monotonic` and :func:`time.sleep` (the real robot's clock)."""

    def now(self) -> float:
        """:func:`time.monotonic` (s)."""
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        """:func:`time.sleep`: ``seconds`` (s) of wall time."""
        time.sleep(seconds)


@dataclass(frozen=True)
class StretchBodyConfig(ConfigBase):
    """Settings of :class:`StretchBodyDriver` (YAML-loadable: :meth:`from_yaml`).

    Attributes:
        stale_after_s: a device's status (``timestamp_pc`` of lift, arm, base, each wrist and
            gripper servo) that has not changed for this long (s, driver clock) means the
            connection is lost: the robot is stopped and :class:`~robot_io.RobotConnectionError`
            raised. stretch_body refreshes steppers at 25 Hz and servos at 15 Hz.
        runstop_confirm_s: how long (s) ``runstop()``/``reset_runstop()`` wait for the pimu's
            status to confirm before raising.
        settle_s: for this long (s) after a command a joint short of its target counts as moving,
            so that a wait right after the command does not end before the status shows motion.
        target_tolerance: distance (m, rad or pct) within which a joint is at its target.
        still_speed: a servo (no moving flag in its status) moving slower than this (rad/s, pct/s)
            is still.

    Raises:
        ConfigError: a field that is not a finite number (named).
        ValueError: a field that is not > 0 (named).
    """

    stale_after_s: float = field(default=0.5, metadata={"unit": "s"})
    runstop_confirm_s: float = field(default=1.0, metadata={"unit": "s"})
    settle_s: float = field(default=0.3, metadata={"unit": "s"})
    target_tolerance: float = 0.01
    still_speed: float = 0.005

    def __post_init__(self) -> None:
        check_fields(self)
        for f in fields(self):
            value = getattr(self, f.name)
            if not value > 0:
                raise ValueError(f"StretchBodyConfig.{f.name} must be > 0, got {value!r}")


def _stepper_name(joint: str) -> str:
    return "base" if joint.startswith("base_") else joint


class StretchBodyDriver(StretchDriver):
    """A Stretch (RE1, RE2 or SE3 with a dexterous wrist) driven through stretch_body.

    Args:
        robot: a started ``stretch_body.robot.Robot`` (or an object with the same attributes:
            ``lift``, ``arm``, ``base``, ``end_of_arm``, ``pimu``, ``params``, ``get_status()``,
            ``push_command()``, ``is_homed()``). The driver never calls its ``stop()`` unless it
            opened it (:meth:`open`), so it can be shared with other code.
        config: timeouts and tolerances (:class:`StretchBodyConfig`).
        clock: the driver's time (default :class:`MonotonicClock`).
        camera: returns the newest eye-in-hand :class:`~robot_io.CameraFrame` (None: no camera;
            :meth:`get_frame` raises).
        wrench_sensor: the wrench source the robot carries (e.g. the visual estimator).
        owns_robot: whether :meth:`close` ends the robot's stretch_body session.

    Raises:
        DriverError: an unknown model, an end of arm without a dexterous wrist and gripper, a
            robot not started or not homed.
        RobotConnectionError: no status from the robot.
    """

    def __init__(
        self,
        robot: object,
        *,
        config: StretchBodyConfig | None = None,
        clock: Clock | None = None,
        camera: Callable[[], CameraFrame] | None = None,
        wrench_sensor: WrenchSource | None = None,
        owns_robot: bool = False,
    ) -> None:
        self.robot = robot
        self.config = config or StretchBodyConfig()
        self._clock = clock or MonotonicClock()
        self._camera = camera
        self._wrench = wrench_sensor
        self._owns = bool(owns_robot)
        self._closed = False
        params = robot.params  # type: ignore[attr-defined]
        self.model_name = model_from_params(params)
        self.tool = params.get("tool")
        self._stamps: dict[str, tuple[object, float]] = {}
        raw = self._read_status()
        check_end_of_arm(raw, self.tool)
        if not call_stretch_body("Robot.is_homed", robot.is_homed):  # type: ignore[attr-defined]
            raise DriverError("the robot is not homed: run stretch_robot_home.py (or robot.home()) first; "
                              "stretch_body ignores motion commands to joints that are not homed")
        self.joint_specs = joint_specs(self.model_name, robot.lift.params, robot.arm.params,  # type: ignore[attr-defined]
                                       servo_ranges(robot.end_of_arm))  # type: ignore[attr-defined]
        #: the robot's own stepper constants (:class:`~robot_io.specs.EffortConstants`)
        self.effort_constants = effort_constants(robot.lift, robot.arm)  # type: ignore[attr-defined]
        self._legacy = {
            "lift": LegacyForceModel.from_params(robot.lift.params, LIFT_FORCE_N_PER_A),  # type: ignore[attr-defined]
            "arm": LegacyForceModel.from_params(robot.arm.params, ARM_FORCE_N_PER_A),  # type: ignore[attr-defined]
        }
        gripper = robot.end_of_arm.get_joint("stretch_gripper")  # type: ignore[attr-defined]
        self._rad_per_pct = abs(float(gripper.pct_to_world_rad(1.0)) - float(gripper.pct_to_world_rad(0.0)))
        if not self._rad_per_pct > 0:
            raise DriverError("the gripper's pct_to_world_rad gives no slope; cannot convert its speeds")
        base = raw["base"]
        self._odom = (float(base["x"]), float(base["y"]))
        self._travel = float(base["x"])  # base_x: distance driven along the heading
        self._theta_raw = float(base["theta"])  # stretch_body's heading, wrapped to [0, 2π)
        self._theta = wrap_to_pi(self._theta_raw)  # the driver's continuous base_theta
        self._pending: dict[str, tuple[float | None, float]] = {}
        # The base's wheels run one command: which base joint holds it, and the velocities in
        # effect when it is a velocity command (base_x m/s, base_theta rad/s).
        self._base_owner: str | None = None
        self._base_velocity: dict[str, float] | None = None

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(
        cls,
        *,
        config: StretchBodyConfig | None = None,
        camera: Callable[[], CameraFrame] | None = None,
        wrench_sensor: WrenchSource | None = None,
    ) -> "StretchBodyDriver":
        """Import stretch_body, start the robot and wrap it (:meth:`close` stops it again).

        Checks ``HELLO_FLEET_PATH``, ``HELLO_FLEET_ID`` and the fleet directory's two parameter
        files first. Raises :class:`~robot_io.RobotConnectionError` naming what is missing,
        when stretch_body is not installed or exits while loading, and when ``startup()`` fails
        (another process holds the robot, the robot is off, a USB device is missing).
        """
        fleet = fleet_directory()
        try:
            module = importlib.import_module("stretch_body.robot")
        except SystemExit as exc:
            raise RobotConnectionError(
                f"stretch_body exited (sys.exit({exc.code!r})) while loading the robot's parameters from "
                f"{fleet}; its reason is printed above") from None
        except KeyError as exc:
            raise RobotConnectionError(f"stretch_body needs the environment variable {exc}") from None
        except ImportError as exc:
            raise RobotConnectionError(
                f"stretch_body cannot be imported ({exc}): install the stretch extra "
                "(pip install 'vfts-skills[stretch]'; it needs libusb and portaudio from the OS)") from exc
        try:
            robot = call_stretch_body("Robot()", module.Robot)
            started = call_stretch_body("Robot.startup", robot.startup)
        except StretchBodyError as exc:
            raise RobotConnectionError(str(exc)) from None
        if not started:
            try:
                robot.stop()
            except (Exception, SystemExit):  # noqa: BLE001 - the startup failure is the news
                pass
            raise RobotConnectionError(
                "stretch_body's Robot.startup() failed: another process may hold the robot "
                "(stretch_free_robot_process.py frees it), or the robot is off or a USB device is "
                "missing (stretch_body's log in $HELLO_FLEET_PATH/log names the device)")
        try:
            return cls(robot, config=config, camera=camera, wrench_sensor=wrench_sensor, owns_robot=True)
        except BaseException:
            robot.stop()
            raise

    def close(self) -> None:
        """End the stretch_body session if this driver opened it (idempotent)."""
        if self._owns and not self._closed:
            self._closed = True
            call_stretch_body("Robot.stop", self.robot.stop)  # type: ignore[attr-defined]

    def __repr__(self) -> str:
        return f"StretchBodyDriver(model={self.model_name!r}, tool={self.tool!r})"

    # ------------------------------------------------------------------ status
    def _lost(self, reason: str) -> RobotConnectionError:
        """Stop the robot as well as one can and return the error to raise."""
        try:
            self._send_stop()
        except (Exception, SystemExit):  # noqa: BLE001 - the connection is already gone
            pass
        return RobotConnectionError(f"lost the connection to the robot: {reason}; the driver told every joint to stop")

    def _read_status(self) -> dict:
        """A deep copy of stretch_body's status, checked to be fresh."""
        try:
            raw = copy.deepcopy(self.robot.get_status())  # type: ignore[attr-defined]
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - any failure to read is a lost robot
            raise self._lost(f"get_status() raised {type(exc).__name__}: {exc}") from exc
        now = self.now()
        devices = [(d, raw[d]) for d in STEPPER_DEVICES] + list(raw.get("end_of_arm", {}).items())
        for name, status in devices:
            stamp = status.get("timestamp_pc")
            seen = self._stamps.get(name)
            if seen is None or seen[0] != stamp:
                self._stamps[name] = (stamp, now)
            elif now - seen[1] > self.config.stale_after_s:
                raise self._lost(f"the {name} status has not changed for {now - seen[1]:.2f} s "
                                 f"(limit {self.config.stale_after_s} s)")
        self._unwrap_theta(raw["base"])
        return raw

    def _unwrap_theta(self, base: Mapping) -> None:
        """Follow stretch_body's wrapped heading continuously: the turns come from the wheels'
        encoders (continuous motor rad; heading change = ``motor_rad_to_rotate(dr - dl) / 2``, as
        Base computes its odometry), the angle within the turn from ``theta`` itself."""
        theta = float(base["theta"])
        wheels = (float(base["left_wheel"]["pos"]), float(base["right_wheel"]["pos"]))
        if hasattr(self, "_theta"):
            turned = float(self.robot.base.motor_rad_to_rotate(  # type: ignore[attr-defined]
                (wheels[1] - self._wheels[1]) - (wheels[0] - self._wheels[0]))) / 2.0
            estimate = self._theta + turned
            self._theta = theta + _TWO_PI * round((estimate - theta) / _TWO_PI)
        self._theta_raw, self._wheels = theta, wheels

    def _get_status(self) -> RobotStatus:
        raw = self._read_status()
        now = self.now()
        base, eoa = raw["base"], raw["end_of_arm"]
        x, y, theta = float(base["x"]), float(base["y"]), float(base["theta"])
        self._travel += (x - self._odom[0]) * math.cos(theta) + (y - self._odom[1]) * math.sin(theta)
        self._odom = (x, y)
        wheels_moving = stepper_moving(base["left_wheel"]) or stepper_moving(base["right_wheel"])
        values = {
            "base_x": (self._travel, float(base["x_vel"]), wheels_moving),
            "base_theta": (self._theta, float(base["theta_vel"]), wheels_moving),
            "lift": (float(raw["lift"]["pos"]), float(raw["lift"]["vel"]), stepper_moving(raw["lift"]["motor"])),
            "arm": (float(raw["arm"]["pos"]), float(raw["arm"]["vel"]), stepper_moving(raw["arm"]["motor"])),
        }
        for joint in ("wrist_yaw", "wrist_pitch", "wrist_roll"):
            s = eoa[END_OF_ARM_JOINTS[joint]]
            vel = float(s["vel"])
            values[joint] = (float(s["pos"]), vel, abs(vel) > self.config.still_speed)
        grip = eoa["stretch_gripper"]
        grip_vel = float(grip["vel"]) / self._rad_per_pct
        values["gripper"] = (float(grip["pos_pct"]), grip_vel, abs(grip_vel) > self.config.still_speed)
        joints = {}
        for joint in JOINTS:
            pos, vel, moving = values[joint]
            joints[joint] = JointState(pos, vel, moving or self._settling(joint, pos, now, raw))
        conversion = grip.get("gripper_conversion") or {}
        # GripperConversion.robotis_to_aperture is linear in pct and goes negative when squeezed
        aperture = max(0.0, float(conversion.get("aperture_m", gripper_aperture_m(float(grip["pos_pct"])))))
        forces = legacy_forces(raw, self._legacy)
        return RobotStatus(
            time=now,
            joints=joints,
            efforts=status_efforts(raw),
            runstop=bool(raw["pimu"]["runstop_event"]),
            gripper_aperture_m=aperture,
            extra={
                "odom_x": x,
                "odom_y": y,
                "lift_force_N": forces["lift"],
                "arm_force_N": forces["arm"],
                "lift_current_A": float(raw["lift"]["motor"]["current"]),
                "arm_current_A": float(raw["arm"]["motor"]["current"]),
                "authors_efforts": authors_efforts(raw, self._legacy),
            },
        )

    def _settling(self, joint: str, pos: float, now: float, raw: Mapping) -> bool:
        """Whether ``joint`` was commanded within ``settle_s`` and is not yet at its target."""
        pending = self._pending.get(joint)
        if pending is None:
            return False
        target, since = pending
        if now - since > self.config.settle_s:
            del self._pending[joint]
            return False
        if joint in ("lift", "arm") and raw[joint]["motor"].get("in_guarded_event"):
            return False  # stopped by a guarded contact: it will not get there
        return target is None or abs(pos - target) > self.config.target_tolerance

    # ------------------------------------------------------------------ commands
    def _push(self) -> None:
        call_stretch_body("Robot.push_command", self.robot.push_command)  # type: ignore[attr-defined]

    def _command(self, what: str, fn: Callable[..., object], *args: object, **kwargs: object) -> None:
        """A stretch_body command; when stretch_body refuses it, stop the robot and raise."""
        try:
            call_stretch_body(what, fn, *args, **kwargs)
        except StretchBodyError:
            try:
                self._send_stop()
            except (Exception, SystemExit):  # noqa: BLE001 - report the refusal
                pass
            raise

    def _refuse_if_runstopped(self, joint: str) -> None:
        """Refuse a command while run-stopped (the base class) or to a joint that is not homed:
        stretch_body drops a stepper command without ``pos_calibrated`` (PrismaticJoint.move_to/
        move_by/set_velocity) and a servo command without ``is_calibrated`` (DynamixelHelloXL430,
        when its ``req_calibration`` is set), silently, so the driver raises instead."""
        super()._refuse_if_runstopped(joint)
        if joint in ("lift", "arm"):
            homed = bool(self._read_status()[joint]["motor"].get("pos_calibrated"))
        elif joint in END_OF_ARM_JOINTS:
            servo = self.robot.end_of_arm.get_joint(END_OF_ARM_JOINTS[joint])  # type: ignore[attr-defined]
            homed = not (servo.params.get("req_calibration", 1) and not servo.is_calibrated)
        else:
            homed = True  # the base needs no homing
        if not homed:
            raise DriverError(f"{joint} is not homed (stretch_body would ignore the command): run "
                              "stretch_robot_home.py (or robot.home()) first")

    def _move_to(self, joint: str, position: float, speed: float, accel: float) -> None:
        r = self.robot
        if joint in ("lift", "arm"):
            dev = getattr(r, joint)
            self._command(f"{joint}.move_to", dev.move_to, x_m=position, v_m=speed, a_m=accel)
            self._push()
        elif joint in ("base_x", "base_theta"):
            current = self._get_status().position(joint)
            self._move_base_by(joint, position - current, speed, accel)
        else:
            self._eoa("move_to", joint, position, speed, accel)
        self._pending[joint] = (position, self.now())

    def move_by(self, joint: str, delta: float, speed: float | None = None, accel: float | None = None) -> None:
        """Move ``joint`` by ``delta`` with stretch_body's own ``move_by`` (lift, arm, wrist,
        gripper; the base's ``translate_by``/``rotate_by``); limits as in :meth:`move_to`."""
        spec = self.spec(joint)
        d = check_finite(joint, "delta", delta)
        target = self.get_status().position(joint) + d
        spec.check_position(target)
        v, a = spec.check_speed(speed), spec.check_accel(accel)
        self._refuse_if_runstopped(joint)
        if joint in ("lift", "arm"):
            dev = getattr(self.robot, joint)
            self._command(f"{joint}.move_by", dev.move_by, x_m=d, v_m=v, a_m=a)
            self._push()
        elif joint in ("base_x", "base_theta"):
            self._move_base_by(joint, d, v, a)
        else:
            self._eoa("move_by", joint, d, v, a)
        self._pending[joint] = (target, self.now())

    # ------------------------------------------------------------------ the base's one command
    def _base_busy(self, joint: str) -> bool:
        """Whether the other base joint than ``joint`` still moves under its own command."""
        other = "base_theta" if joint == "base_x" else "base_x"
        if self._base_velocity is not None and self._base_velocity[other] != 0.0:
            return True
        if self._base_owner != other:
            return False
        pending = self._pending.get(other)
        if pending is not None and self.now() - pending[1] <= self.config.settle_s:
            return True
        base = self._read_status()["base"]
        return stepper_moving(base["left_wheel"]) or stepper_moving(base["right_wheel"])

    def _refuse_base_mix(self, joint: str) -> None:
        other = "base_theta" if joint == "base_x" else "base_x"
        if self._base_busy(joint):
            raise DriverError(
                f"{joint}: {other} is still moving under its own command, and stretch_body drives both wheels "
                f"with one command (a {joint} command would replace the {other} one); wait_until_stopped() or "
                "stop() first (two base velocities are composed: set_velocity on both)")

    def _move_base_by(self, joint: str, delta: float, speed: float, accel: float) -> None:
        self._refuse_base_mix(joint)
        base = self.robot.base  # type: ignore[attr-defined]
        if joint == "base_x":
            self._command("base.translate_by", base.translate_by, x_m=delta, v_m=speed, a_m=accel)
        else:
            self._command("base.rotate_by", base.rotate_by, x_r=delta, v_r=speed, a_r=accel)
        self._push()
        self._base_owner, self._base_velocity = joint, None

    def _set_base_velocity(self, joint: str, velocity: float, accel: float) -> None:
        base = self.robot.base  # type: ignore[attr-defined]
        other = "base_theta" if joint == "base_x" else "base_x"
        if self._base_velocity is not None and self._base_busy(joint):
            # both base joints under velocity: Base.set_velocity turns (v, w) into the wheel speeds
            velocities = {**self._base_velocity, joint: velocity}
            self._command("base.set_velocity", base.set_velocity, velocities["base_x"], velocities["base_theta"],
                          a=accel)
            self._push()
            self._base_owner, self._base_velocity = joint, velocities
            return
        self._refuse_base_mix(joint)
        if joint == "base_x":
            self._command("base.set_translate_velocity", base.set_translate_velocity, v_m=velocity, a_m=accel)
        else:
            self._command("base.set_rotational_velocity", base.set_rotational_velocity, v_r=velocity, a_r=accel)
        self._push()
        self._base_owner, self._base_velocity = joint, {joint: velocity, other: 0.0}

    def _eoa(self, method: str, joint: str, value: float, speed: float, accel: float) -> None:
        """An end-of-arm command; the gripper's speeds go from pct/s to the servo's rad/s."""
        name = END_OF_ARM_JOINTS[joint]
        scale = self._rad_per_pct if joint == "gripper" else 1.0
        eoa = self.robot.end_of_arm  # type: ignore[attr-defined]
        self._command(f"end_of_arm.{method}({name!r})", getattr(eoa, method), name, value,
                      v_r=speed * scale, a_r=accel * scale)

    def _set_velocity(self, joint: str, velocity: float, accel: float) -> None:
        r = self.robot
        if joint in ("lift", "arm"):
            dev = getattr(r, joint)
            self._command(f"{joint}.set_velocity", dev.set_velocity, v_m=velocity, a_m=accel)
            self._push()
        elif joint in ("base_x", "base_theta"):
            self._set_base_velocity(joint, velocity, accel)
        else:  # the wrist (the library gives the gripper no velocity command)
            name = END_OF_ARM_JOINTS[joint]
            self._command(f"end_of_arm.set_velocity({name!r})", r.end_of_arm.set_velocity, name, velocity, a_r=accel)  # type: ignore[attr-defined]
        self._pending[joint] = (None, self.now())

    def _send_stop(self) -> None:
        """Halt every joint where it is, each the way its stretch_body class really halts."""
        self._pending.clear()
        self._base_owner, self._base_velocity = None, None
        r = self.robot
        # PrismaticJoint.move_by / Base.translate_by: MODE_POS_TRAJ_INCR with a zero increment; the
        # stepper firmware brakes where it is (one command drives both wheels)
        call_stretch_body("lift.move_by", r.lift.move_by, x_m=0.0)  # type: ignore[attr-defined]
        call_stretch_body("arm.move_by", r.arm.move_by, x_m=0.0)  # type: ignore[attr-defined]
        call_stretch_body("base.translate_by", r.base.translate_by, x_m=0.0)  # type: ignore[attr-defined]
        self._push()
        eoa = r.end_of_arm  # type: ignore[attr-defined]
        for joint, name in END_OF_ARM_JOINTS.items():
            if joint == "gripper":
                # StretchGripper.move_by pulls its status and moves to pos_pct + 0: where it is
                call_stretch_body("end_of_arm.move_by('stretch_gripper')", eoa.move_by, name, 0.0)
                continue
            servo = eoa.get_joint(name)
            # DynamixelHelloXL430.move_by ignores |step| <= 2e-5 rad; quick_stop (torque off, on) is
            # what stretch_body's own collision stop uses: the servo holds where it is
            call_stretch_body(f"{name}.quick_stop", servo.quick_stop)
            if getattr(servo, "in_vel_mode", False):
                # velocity mode keeps its goal velocity: move_to goes back to position mode
                # (enable_pos) and holds the last read position
                try:  # the status thread's newest position (the servo's own dict if that fails)
                    pos = float(r.get_status()["end_of_arm"][name]["pos"])  # type: ignore[attr-defined]
                except (Exception, SystemExit):  # noqa: BLE001 - stopping matters more
                    pos = float(servo.status["pos"])
                call_stretch_body(f"end_of_arm.move_to({name!r})", eoa.move_to, name, pos)

    def _stop(self) -> None:
        self._send_stop()

    # ------------------------------------------------------------------ run-stop
    @property
    def runstopped(self) -> bool:
        """The pimu's ``runstop_event`` (the button or :meth:`runstop`)."""
        return bool(self._read_status()["pimu"]["runstop_event"])

    def _await_runstop(self, engaged: bool, what: str) -> None:
        deadline = self.now() + self.config.runstop_confirm_s
        while self.runstopped != engaged:
            if self.now() >= deadline:
                raise RobotConnectionError(f"{what}: the pimu did not confirm within {self.config.runstop_confirm_s} s")
            self._clock.sleep(0.02)

    def runstop(self) -> None:
        """Engage the run-stop (``pimu.runstop_event_trigger()``) and wait for the pimu's status."""
        pimu = self.robot.pimu  # type: ignore[attr-defined]
        call_stretch_body("pimu.runstop_event_trigger", pimu.runstop_event_trigger)
        self._push()
        self._pending.clear()
        self._base_owner, self._base_velocity = None, None
        self._await_runstop(True, "runstop()")

    def _still_runstopped(self) -> list[str]:
        """The devices that do not accept commands yet after a run-stop reset: a stepper whose
        status still reads ``runstop_on`` (its firmware follows the pimu's line) and a servo
        whose ``was_runstopped`` stretch_body's sentry has not cleared yet (until then
        DynamixelHelloXL430.move_to/move_by/set_velocity return without a word)."""
        raw = self._read_status()
        waiting = []
        for device, motor in _STEPPERS:
            if raw[device][motor].get("runstop_on"):
                waiting.append(f"{device}.{motor}" if device == "base" else device)
        eoa = self.robot.end_of_arm  # type: ignore[attr-defined]
        for name in END_OF_ARM_JOINTS.values():
            if getattr(eoa.get_joint(name), "was_runstopped", False):
                waiting.append(name)
        return waiting

    def reset_runstop(self) -> None:
        """Release the run-stop (``pimu.runstop_event_reset()``) and wait, up to
        ``runstop_confirm_s``, until the pimu, every stepper and every servo accept commands."""
        pimu = self.robot.pimu  # type: ignore[attr-defined]
        call_stretch_body("pimu.runstop_event_reset", pimu.runstop_event_reset)
        self._push()
        self._await_runstop(False, "reset_runstop()")
        deadline = self.now() + self.config.runstop_confirm_s
        while True:
            waiting = self._still_runstopped()
            if not waiting:
                return
            if self.now() >= deadline:
                raise RobotConnectionError(
                    f"reset_runstop(): {', '.join(waiting)} still run-stopped {self.config.runstop_confirm_s} s after "
                    "the pimu released (stretch_body's sentry thread re-enables the servos: is use_sentry on?)")
            self._clock.sleep(0.02)

    # ------------------------------------------------------------------ time, camera, sensor
    def now(self) -> float:
        """The driver's clock (s; :func:`time.monotonic` unless a clock was given)."""
        return self._clock.now()

    def _sleep(self, seconds: float) -> None:
        self._clock.sleep(seconds)

    def get_frame(self) -> CameraFrame:
        """The newest frame of the camera given at construction."""
        if self._camera is None:
            raise DriverError("this StretchBodyDriver has no camera: pass camera= (a function returning a CameraFrame)")
        return self._camera()

    @property
    def wrench_sensor(self) -> WrenchSource | None:
        """The wrench source given at construction (None: none)."""
        return self._wrench
