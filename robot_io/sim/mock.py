"""A simulated Stretch in a bed-and-manikin world, running in simulated time.

``MockStretch`` implements :class:`~robot_io.StretchDriver` without hardware. Its joints follow
speed- and acceleration-limited profiles; :meth:`~MockStretch.sleep` advances the world in fixed physics
steps (10 ms by default); contacts between the gripper and the bed, blanket and manikin come from
:mod:`robot_io.sim.world`; the true wrench at the F/T sensor frame feeds a simulated wrench sensor
with VFTS-like error (:mod:`robot_io.sim.sensor`) that has the same ``read()`` contract as the
visual estimator. Everything is deterministic from ``seed``.

The sensor reads like the real ATI after a bias in the level pose: the contact wrench plus the
change of the gripper's weight away from that pose (wrist pitch and roll at zero).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Callable, Mapping

import numpy as np
import pinocchio as pin

from ..driver import CameraFrame, StretchDriver
from ..kinematics import StretchKinematics, gravity_wrench_from_rotation
from ..specs import (CAMERA_RATE_HZ, EffortConstants, gripper_aperture_m, gripper_pct_for_aperture, model_effort_constants,
                     stretch_joint_specs)
from ..types import JOINTS, InvalidCommandError, JointState, RobotStatus
from robot_io.util.validation import check_seed
from skills.wipe_plan import CLOTH_RADIUS_M
from .camera import render_gripper_image
from .contact import ContactSphere, GripperState, wrench_about
from .efforts import SimEfforts
from .joint_motion import JointMotion
from .mock_config import DEFAULT_START, DEFAULT_START_BED_HEIGHT, MockConfig
from .scene import PINCHED_LAYERS, SceneConfig
from .sensor import SimSensorConfig, SimulatedWrenchSensor
from .world import World

FINGERTIP_RADIUS_M = 0.012
# PINCHED_LAYERS (from .scene): layers of blanket the fingertips pinch when they grasp its edge:
# a closing gripper stops at this many blanket thicknesses (1 cm for the default 5 mm blanket),
# as fingers do on cloth, so the aperture after closing tells a held blanket from an empty grasp.


class MockStretch(StretchDriver):
    """A simulated Stretch with a simulated wrench sensor and eye-in-hand camera.

    Args:
        seed: seeds every random process (sensor error, effort noise, camera noise).
        scene: the world (bed, blanket, manikin); default :class:`~robot_io.sim.scene.SceneConfig`.
        sensor: error model of the simulated wrench sensor; default: the paper's test-set error.
        config: robot settings (model, physics step, start pose, ...).
        **start: joint positions overriding ``config.start`` (e.g. ``lift=0.9``).
    """

    def __init__(
        self,
        seed: int = 0,
        scene: SceneConfig | None = None,
        sensor: SimSensorConfig | None = None,
        config: MockConfig | None = None,
        **start: float,
    ) -> None:
        self.seed = check_seed("seed", seed)
        self.config = config or MockConfig()
        if start:
            self.config = replace(self.config, start={**dict(self.config.start), **start})
        self.scene = scene or SceneConfig()
        self.world = World(self.scene)
        self.model_name = self.config.model
        self._kinematics = StretchKinematics(self.config.model)
        self.joint_specs = stretch_joint_specs(self.config.model)
        #: the simulated model's stepper constants (stretch_body's nominal ones), as the real
        #: driver's ``effort_constants``: the efforts are computed with them
        self.effort_constants: EffortConstants = model_effort_constants(self.config.model)
        self._load = self.config.gripper_load or self.kinematics.gripper_load
        self._effort_model = SimEfforts(self._kinematics, self.effort_constants, self.seed)
        self._step_count = 0
        self._wake_at = 0.0
        self._dt = float(self.config.physics_dt)
        self._runstop = False
        self._holding_cloth = bool(self.config.holding_cloth)
        self._gripper_cmd_closing = False

        pose = dict(DEFAULT_START)
        # the start is a height over the bed, as a lab sets it: a fixed lift height starts a high
        # bed's trial with the fingertips in the mattress
        pose["lift"] += self.scene.bed_height - DEFAULT_START_BED_HEIGHT
        pose.update(self.config.start)
        for name, value in self.config.start.items():  # before base_x is derived from them
            self.joint_specs[name].check_position(value)
        if "base_x" not in self.config.start:
            pose["base_x"] = self._base_x_over_blanket(pose)
        self._joints = {n: JointMotion(self.joint_specs[n]) for n in JOINTS}
        for name, value in pose.items():
            self._joints[name].position = self.joint_specs[name].check_position(value)
            self._joints[name].target = self._joints[name].position
        self._odom = [self._joints["base_x"].position, 0.0]  # odometry x, y (m)

        fk_names = ("sensor", "fingertip_left", "fingertip_right", "grasp_center")
        self._fids = [self.kinematics._fid(n) for n in fk_names]
        self._q = self._configuration()
        self._prev_points: np.ndarray | None = None  # last contact-sphere centres (3 x 3, m)
        self._true_wrench = np.zeros(6)
        self._contact_wrench = np.zeros(6)
        self._contacts: list = []
        self._tare_gravity = self._gravity_at_level()
        # height above which no contact sphere can touch anything (m): the tallest limb on the bed
        tallest = max((2 * max(l.radius_start, l.radius_end) for l in self.scene.limbs), default=0.0)
        self._pinched_pct = gripper_pct_for_aperture(PINCHED_LAYERS * self.scene.blanket_thickness)
        self._clear_z = self.scene.bed_height + self.scene.blanket_thickness + tallest + 2 * CLOTH_RADIUS_M + 0.01
        self._static = False

        #: called with this robot after every physics step (simulation-only instrumentation,
        #: e.g. a benchmark recording the true force); add with :meth:`add_observer`
        self._observers: list[Callable[["MockStretch"], None]] = []
        self._sensor = SimulatedWrenchSensor(self.now, sensor or SimSensorConfig(), seed=self.seed)
        self._frame_seq = -1
        self._states: dict[str, JointState] = {}  # the last status's joint states (_get_status)
        self._physics_step(self._dt)  # contacts and a first sensor capture at t = 0

    # ------------------------------------------------------------------ setup helpers
    def _base_x_over_blanket(self, pose: Mapping[str, float]) -> float:
        """Base x (m) that puts the grasp centre 4 cm inside the blanket's top edge."""
        q = self.kinematics.configuration({k: v for k, v in pose.items() if k != "base_x"})
        gx = self.kinematics.fk(q, "grasp_center", "odom").translation[0]
        return float(self.scene.blanket_top_x - 0.04 - gx)

    def _positions(self) -> dict[str, float]:
        return {n: j.position for n, j in self._joints.items()}

    def _gravity_at_level(self) -> np.ndarray:
        level = self._positions()
        level.update(wrist_pitch=0.0, wrist_roll=0.0)
        return self.kinematics.gravity_wrench(level, self._load)

    # ------------------------------------------------------------------ StretchDriver hooks
    def now(self) -> float:
        """Simulated time (s) since construction."""
        return self._step_count * self._dt

    def _sleep(self, seconds: float) -> None:
        # Sleep to a target time kept in full precision, so that repeated sleep(1/30) calls
        # average 1/30 s although each advances a whole number of physics steps; now() is the
        # nearest step to the target (within half a step).
        self._wake_at += seconds  # only sleep() advances the clock, so the target never lags it
        while (self._step_count + 0.5) * self._dt <= self._wake_at + 1e-12:
            self._step()

    def _move_to(self, joint: str, position: float, speed: float, accel: float) -> None:
        self._static = False
        if joint == "gripper":
            self._gripper_cmd_closing = position < self._joints["gripper"].position
        self._joints[joint].command_position(position, speed, accel)

    def _set_velocity(self, joint: str, velocity: float, accel: float) -> None:
        self._static = False
        self._joints[joint].command_velocity(velocity, accel)

    def _stop(self) -> None:
        for j in self._joints.values():
            j.brake()

    @property
    def runstopped(self) -> bool:
        """Whether the simulated run-stop is engaged."""
        return self._runstop

    def runstop(self) -> None:
        """Engage the simulated run-stop: every joint stops and motion commands are refused until
        :meth:`reset_runstop`."""
        self._runstop = True
        self._stop()

    def reset_runstop(self) -> None:
        """Release the simulated run-stop."""
        self._runstop = False

    @property
    def wrench_sensor(self) -> SimulatedWrenchSensor:
        """The simulated wrench sensor carried by this robot (frame ``"sensor"``)."""
        return self._sensor

    def get_frame(self) -> CameraFrame:
        """A synthetic 640x480 eye-in-hand image of the gripper at the last camera tick
        (:data:`~robot_io.specs.CAMERA_RATE_HZ`).

        Drawn with ``config.camera`` and the camera's speed (for motion blur), taken as the speed
        of the grasp centre from the lift, arm and base travel velocities (the wrist joints'
        contribution is left out: the camera rides on the wrist).
        """
        t = self.now()
        index = int(math.floor(t * CAMERA_RATE_HZ + 1e-9))
        j = self._joints
        speed = math.sqrt(j["lift"].velocity ** 2 + j["arm"].velocity ** 2 + j["base_x"].velocity ** 2)
        image = render_gripper_image(
            self._true_wrench,
            gripper_aperture_m(j["gripper"].position),
            holding=self._holding_name(),
            seed=self.seed,
            frame_index=index,
            config=self.config.camera,
            wrist_speed=speed,
        )
        return CameraFrame(image=image, t=index / CAMERA_RATE_HZ, seq=index)

    def _get_status(self) -> RobotStatus:
        # a joint's state object is kept while its values are the very same (a held joint's)
        states = self._states
        joints = {}
        for n, j in self._joints.items():
            s = states.get(n)
            p, v, m = j.position, j.velocity, j.moving
            if s is None or s.position is not p or s.velocity is not v or s.moving is not m:
                s = states[n] = JointState(p, v, m)
            joints[n] = s
        grip = self._joints["gripper"].position
        return RobotStatus(
            time=self.now(),
            joints=joints,
            efforts=self._efforts(),
            runstop=self._runstop,
            gripper_aperture_m=gripper_aperture_m(grip),
            extra={"odom_x": self._odom[0], "odom_y": self._odom[1]},
        )

    # ------------------------------------------------------------------ simulation
    def _holding_name(self) -> str | None:
        if self.world.blanket_grasped:
            return "blanket"
        return "cloth" if self._holding_cloth else None

    def _step(self) -> None:
        dt = self._dt
        moving = False
        for name, j in self._joints.items():
            if j.mode != "hold" or j.velocity != 0.0:
                moving = True
                old = j.position
                j.step(dt)
                if name == "base_x":  # base_x is travel along the heading; integrate odometry
                    th = self._joints["base_theta"].position
                    self._odom[0] += (j.position - old) * math.cos(th)
                    self._odom[1] += (j.position - old) * math.sin(th)
        if self.world.blanket_grasped:  # the fingertips close on the blanket between them
            g = self._joints["gripper"]
            floor = self._pinched_pct
            if g.position < floor:
                g.position, g.velocity, g.mode = floor, 0.0, "hold"
        self._step_count += 1
        if moving:
            self._static = False
            self._q = self._configuration()
        self._physics_step(dt)

    def _configuration(self) -> np.ndarray:
        j = self._joints
        return self.kinematics.configuration_unchecked(
            self._odom[0], self._odom[1], j["base_theta"].position, j["lift"].position, j["arm"].position,
            j["wrist_yaw"].position, j["wrist_pitch"].position, j["wrist_roll"].position,
        )

    def _physics_step(self, dt: float) -> None:
        t = self.now()
        if not self._static or self.world.blanket_grasped:
            self._update_contacts(t, dt)
        self._sensor.update(t, self._true_wrench)
        for observe in self._observers:
            observe(self)

    def _update_contacts(self, t: float, dt: float) -> None:
        kin = self.kinematics
        model, data = kin.model, kin.data
        pin.forwardKinematics(model, data, self._q)
        f_sensor, f_left, f_right, f_grasp = self._fids
        update = pin.updateFramePlacement
        o_sensor, o_left, o_right, o_grasp = (update(model, data, f_sensor), update(model, data, f_left),
                                              update(model, data, f_right), update(model, data, f_grasp))
        r = o_sensor.rotation
        gravity = gravity_wrench_from_rotation(r, self._load)
        left, right, grasp = o_left.translation, o_right.translation, o_grasp.translation
        lowest = min(left[2], right[2], grasp[2])
        if lowest > self._clear_z and not self.world.blanket_grasped:
            # far above everything in the world: no contact; only the weight change is felt
            self._prev_points = None
            self._contacts = []
            self._contact_wrench = np.zeros(6)
            self._true_wrench = gravity - self._tare_gravity
            self._static = not any(j.moving for j in self._joints.values())
            return
        aperture = gripper_aperture_m(self._joints["gripper"].position)
        axis = left - right
        axis *= (0.5 * aperture + FINGERTIP_RADIUS_M) / math.sqrt(axis @ axis)
        mid = 0.5 * (left + right)
        points = np.array([mid + axis, mid - axis, grasp])  # left tip, right tip, grasp centre
        prev = self._prev_points
        vel = (points - prev) / dt if prev is not None else np.zeros((3, 3))
        self._prev_points = points
        trusted = ContactSphere.trusted
        spheres = [
            trusted("fingertip_left", points[0], vel[0], FINGERTIP_RADIUS_M),
            trusted("fingertip_right", points[1], vel[1], FINGERTIP_RADIUS_M),
        ]
        if self._holding_cloth:
            spheres.append(trusted("cloth", points[2], vel[2], CLOTH_RADIUS_M))
        closing = self._gripper_cmd_closing and self._joints["gripper"].moving
        gripper = GripperState.trusted(aperture, closing, self._holding_cloth, points[2], vel[2])
        self._contacts = self.world.step(t, dt, spheres, gripper)
        w_odom = wrench_about(self._contacts, *o_sensor.translation.tolist())
        contact = (w_odom.reshape(2, 3) @ r).ravel()  # rows: F and T, each re-expressed as R.T @ v
        self._contact_wrench = contact
        self._true_wrench = contact + gravity - self._tare_gravity
        # at rest only once a step saw no motion at all (so no damping term is left in the forces)
        at_rest = prev is not None and not vel.any()
        self._static = at_rest and not any(j.moving for j in self._joints.values())

    def _efforts(self) -> dict[str, float]:
        """The six efforts in stretch_body's units and signs (docs/conventions.md), from the contact
        wrench and gravity, with noise (:class:`~robot_io.sim.efforts.SimEfforts`)."""
        holding = (self._joints["gripper"].position < 0 or self.world.blanket_grasped) and self._holding_name() is not None
        c = self.config
        return self._effort_model.read(c.effort_noise_pct, c.effort_play, c.effort_drift, self._q, self._contact_wrench,
                                       self._true_wrench, self._tare_gravity, holding, self.now())

    # ------------------------------------------------------------------ simulation-only accessors
    def add_observer(self, observer: Callable[["MockStretch"], None]) -> None:
        """Call ``observer(robot)`` after every physics step (simulated time advanced by one
        step), e.g. to record the true contact force or the gripper's path. It must not command
        the robot."""
        if not callable(observer):
            raise TypeError(f"observer must be callable, got {observer!r}")
        self._observers.append(observer)

    def true_wrench(self, frame: str = "sensor") -> np.ndarray:
        """The noiseless wrench the sensor would read (after its level-pose bias), in ``frame``.

        ``frame`` is ``"sensor"`` or ``"base"``.
        """
        if frame == "sensor":
            return self._true_wrench.copy()
        if frame == "base":
            r = self.kinematics.sensor_to_base(self._q)
            return np.concatenate([r @ self._true_wrench[:3], r @ self._true_wrench[3:]])
        raise InvalidCommandError(f"unknown frame {frame!r}; expected 'sensor' or 'base'")

    def true_contact_wrench(self) -> np.ndarray:
        """The wrench (N, N·m, sensor frame) that contacts alone exert on the gripper now: the
        true wrench without the gravity change since the level pose."""
        return self._contact_wrench.copy()

    def true_grasp_position(self, frame: str = "odom") -> np.ndarray:
        """Where the grasp centre is now (m), in ``"odom"`` (the world) or ``"base"``; read from
        the simulation's state, so it draws no noise and changes no random stream."""
        if frame not in ("odom", "base"):
            raise InvalidCommandError(f"unknown frame {frame!r}; expected 'odom' or 'base'")
        return self.kinematics.fk(self._q, "grasp_center", frame).translation

    def joint_velocities(self) -> dict[str, float]:
        """The joints' true velocities (units/s), without noise or random draws."""
        return {n: j.velocity for n, j in self._joints.items()}

    def contact_wrench(self) -> np.ndarray:
        """The contact wrench alone (sensor frame), without the gripper's weight change."""
        return self._contact_wrench.copy()

    @property
    def contacts(self) -> list:
        """Contacts of the last physics step (see :class:`robot_io.sim.contact.Contact`)."""
        return list(self._contacts)

    @property
    def holding_cloth(self) -> bool:
        """Whether the gripper holds a wiping cloth."""
        return self._holding_cloth

    def grasp_cloth(self, holding: bool = True) -> None:
        """Put a wiping cloth in the gripper (or take it away), as a person would hand it over."""
        self._holding_cloth = bool(holding)
        self._static = False

    def hand_blanket(self) -> None:
        """Close the gripper on the blanket's top edge where the grasp centre is now, as a person
        would hand it over (the paper's cover trials began with the blanket in the gripper)."""
        g = self._joints["gripper"]
        g.position = g.target = self._pinched_pct
        g.velocity, g.mode = 0.0, "hold"
        self._gripper_cmd_closing = False
        grasp = self.kinematics.fk(self._q, "grasp_center", "odom").translation
        self.world.attach_blanket(grasp)
        self._static = False
        self._physics_step(self._dt)

    def cleaned_fraction(self, limb: str) -> float:
        """Fraction (0..1) of ``limb``'s marker area cleaned so far."""
        return self.world.cleaned_fraction(limb)

