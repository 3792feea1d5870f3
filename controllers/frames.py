"""Wrench frames: re-express estimates in any kinematic frame, remove the gripper's weight change.

Small separate pieces, as in the ROS 2 force stack:

- :func:`wrench_transform` / :func:`express`: the 6x6 map that re-expresses a wrench (and its
  covariance) in another frame from the robot's joint state and the URDF model, for any wrist
  yaw, pitch and roll.
- :class:`GravityCompensation`: removes the change of the gripper's weight relative to the
  pose in which the sensor was tared.
- :class:`AtCapture`: a pose-dependent correction (gravity compensation, the frame change) as a
  pipeline stage (:class:`robot_io.wrench.WrenchStage`), fed the joint state at each
  estimate's capture time.
- :class:`CompensatedWrench`: a wrench source that passes another source's estimates through
  its stages on every ``read()``: the tare, gravity compensation, the frame change.

The authors re-expressed wrenches with a fixed matrix and the wrist pitch and roll only
(:func:`authors_sensor_to_robot`); at zero pitch and roll the kinematic chain gives the same.
"""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from robot_io import RobotStatus, StretchDriver, StretchKinematics, Tare, WrenchEstimate, WrenchSource
from robot_io.kinematics import GripperLoad, gravity_wrench_from_rotation
from robot_io.polling import collect_estimates
from robot_io.wrench import WrenchStage, replace_unchecked, run_stages

from .status_history import StatusHistory

Joints = Mapping[str, float] | RobotStatus


def _skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def wrench_transform(rotation: np.ndarray, translation: np.ndarray | None = None) -> np.ndarray:
    """The 6x6 matrix A with ``w_new = A @ w_old`` for ``[F, T]``.

    ``rotation`` takes old-frame vectors to new-frame vectors. With ``translation`` (m, the old
    frame's origin in the new frame) the torque is moved to the new frame's origin:
    T_new = R T_old + p x (R F_old); without it the torque stays about the old origin.
    """
    r = np.asarray(rotation, dtype=float)
    a = np.zeros((6, 6))
    a[:3, :3] = r
    a[3:, 3:] = r
    if translation is not None:
        a[3:, :3] = _skew(np.asarray(translation, dtype=float)) @ r
    return a


def express(
    estimate: WrenchEstimate,
    kinematics: StretchKinematics,
    joints: Joints,
    frame: str = "base",
    about: str = "sensor",
) -> WrenchEstimate:
    """Re-express a sensor-frame ``estimate`` in ``frame`` (``"base"`` or any kinematic frame).

    ``about="sensor"`` keeps the torque about the sensor's origin (only the axes change, as the
    authors' mapping does); ``about="frame"`` moves it to ``frame``'s origin. The covariance is
    transformed with the same matrix (A C Aᵀ). The defaults, the base frame about the sensor,
    are what the controllers judge: forces along the robot's axes, torques about the sensor
    as the authors' mapping gives them.
    """
    if estimate.frame != "sensor":
        raise ValueError(f"express() takes a sensor-frame estimate, got frame {estimate.frame!r}")
    if about not in ("sensor", "frame"):
        raise ValueError(f"about must be 'sensor' or 'frame', got {about!r}")
    pose = kinematics.fk(joints, "sensor", frame)
    a = wrench_transform(pose.rotation, pose.translation if about == "frame" else None)
    raw = None if estimate.raw is None else a @ estimate.raw
    return replace_unchecked(estimate, wrench=a @ estimate.wrench, covariance=a @ estimate.covariance @ a.T, frame=frame,
                             raw=raw)


def authors_sensor_to_robot(wrench: np.ndarray, pitch: float, roll: float) -> np.ndarray:
    """The authors' fixed mapping (their demos' ``f_sensor @ (F Rx(pitch) Rz(roll))``), force and torque.

    Kept for comparison with their code and data; wrist yaw is ignored there. At zero pitch and
    roll it equals :func:`express` into ``base``.
    """
    f = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    c, s = np.cos(pitch), np.sin(pitch)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    c, s = np.cos(roll), np.sin(roll)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    r = f @ rx @ rz
    w = np.asarray(wrench, dtype=float)
    return np.concatenate([w[:3] @ r, w[3:] @ r])


class GravityCompensation:
    """Removes the change of the gripper's weight relative to the tare pose.

    A biased F/T sensor reads zero in the pose where it was tared; elsewhere it also reads the
    difference of the gripper's weight between the two poses. This subtracts
    ``g(q) - g(q_tare)`` in the sensor frame, with ``g`` the weight wrench of ``load``.

    Args:
        kinematics: the robot's model.
        load: mass (kg) and centre of mass (m, sensor frame) beyond the sensor; default the
            URDF's roll link, gripper and fingers (0.49 kg on an SE3, 0.29 kg on RE1/RE2).
        tare_joints: the joint state at the tare; default the level wrist (pitch = roll = 0),
            where the authors biased their sensor.
    """

    def __init__(self, kinematics: StretchKinematics, load: GripperLoad | None = None, tare_joints: Joints | None = None):
        self.kinematics = kinematics
        self.load = load or kinematics.gripper_load
        if self.load.mass < 0:
            raise ValueError(f"gripper mass must be >= 0 kg, got {self.load.mass}")
        self.set_tare_pose(tare_joints if tare_joints is not None else {})

    def set_tare_pose(self, joints: Joints) -> None:
        """Record the pose the sensor was tared in."""
        self._g_tare = self.kinematics.gravity_wrench(joints, self.load)

    def change(self, joints: Joints) -> np.ndarray:
        """The weight change ``g(q) - g(q_tare)`` (sensor frame, N and N·m) at ``joints``."""
        r = self.kinematics.sensor_to_base(joints)
        return gravity_wrench_from_rotation(r, self.load) - self._g_tare

    def apply(self, estimate: WrenchEstimate, joints: Joints) -> WrenchEstimate:
        """``estimate`` (sensor frame) with the weight change removed."""
        if estimate.frame != "sensor":
            raise ValueError(f"gravity compensation takes a sensor-frame estimate, got {estimate.frame!r}")
        return replace_unchecked(estimate, wrench=estimate.wrench - self.change(joints))

    def stage(self, joints_at: Callable[[float], Joints]) -> "AtCapture":
        """This compensation as a pipeline stage that takes the joint state at each estimate's
        capture time (s) from ``joints_at``; it shares this object's tare pose."""
        return AtCapture(self.apply, joints_at)


class AtCapture:
    """A pose-dependent correction as a pipeline stage (:class:`robot_io.wrench.WrenchStage`).

    ``update(estimate)`` is ``correct(estimate, joints_at(estimate.t))``: the correction meets
    the joint state the estimate was captured in, not the newer one of its arrival (the joints
    move on during the camera's delay). It keeps no state of its own; ``reset()`` does nothing.

    Args:
        correct: ``(estimate, joints) -> estimate``, e.g. :meth:`GravityCompensation.apply`.
        joints_at: the joint state at a capture time (s), e.g.
            :meth:`~controllers.status_history.StatusHistory.at` of the statuses read.
    """

    def __init__(self, correct: Callable[[WrenchEstimate, Joints], WrenchEstimate],
                 joints_at: Callable[[float], Joints]) -> None:
        if not callable(correct) or not callable(joints_at):
            raise TypeError("AtCapture needs a correct(estimate, joints) and a joints_at(t) callable")
        self.correct = correct
        self.joints_at = joints_at

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """``estimate`` corrected with the joint state at its capture time."""
        return self.correct(estimate, self.joints_at(estimate.t))

    def reset(self) -> None:
        """Nothing to forget: the correction is a function of the pose alone."""


class CompensatedWrench:
    """A wrench source: another source's estimates, tared, gravity-compensated and re-expressed.

    Each :meth:`read` takes the newest estimate of ``source`` (sensor frame) and passes it
    through :attr:`stages`: the :class:`~robot_io.Tare`, gravity compensation (if given), the
    change into ``frame`` (unless ``"sensor"``), the last two with the joint state at the
    estimate's capture time. Every read runs them, a re-read too: a new tare applies at once.

    Args:
        source: a sensor-frame wrench source (simulated sensor, VFTS estimator, ATI sensor).
        robot: the driver whose joint state and kinematics place the sensor.
        frame: the frame of the returned estimates; default ``"base"``, the frame the
            controllers and skills judge forces in (a surface's normal, gravity's direction).
        gravity: gravity compensation; None leaves the weight change in.
        tare: initial tare (sensor frame); default none, a zero bias until :meth:`tare`.
    """

    def __init__(
        self,
        source: WrenchSource,
        robot: StretchDriver,
        frame: str = "base",
        gravity: GravityCompensation | None = None,
        tare: Tare | None = None,
    ) -> None:
        self.source = source
        self.robot = robot
        self._frame = frame
        self._gravity = gravity
        self.tare_state = tare or Tare()
        #: the statuses read, to meet each estimate with the state it was captured in
        self.history = StatusHistory()
        pose_stages: list[WrenchStage] = []
        if gravity is not None:
            pose_stages.append(gravity.stage(self._status_at))
        if frame != "sensor":
            pose_stages.append(AtCapture(self._express, self._status_at))
        self._pose_stages = tuple(pose_stages)

    @property
    def frame(self) -> str:
        """The frame of the returned estimates."""
        return self._frame

    @property
    def gravity(self) -> GravityCompensation | None:
        """The gravity compensation, None for none."""
        return self._gravity

    @property
    def stages(self) -> tuple[WrenchStage, ...]:
        """What each estimate passes through, in order: the tare, then the pose-dependent stages."""
        return (self.tare_state,) + self._pose_stages

    def _status_at(self, t: float) -> RobotStatus:
        # read() records a status before any stage runs, so the history is never empty here
        return self.history.at(t)  # type: ignore[return-value]

    def _express(self, estimate: WrenchEstimate, joints: Joints) -> WrenchEstimate:
        return express(estimate, self.robot.kinematics, joints, self._frame)

    def read(self) -> WrenchEstimate | None:
        """The newest estimate, compensated, in :attr:`frame`; None before the first. The
        weight change and the frame transform use the joint state at the estimate's capture
        time (:class:`~controllers.status_history.StatusHistory` of the statuses read here),
        not the newer one of its arrival."""
        est = self.source.read()
        if est is None:
            return None
        self.history.add(self.robot.get_status())
        return run_stages(self.stages, est)

    def tare(self, n: int = 15, timeout: float = 2.0) -> Tare:
        """Average ``n`` fresh estimates at the present pose and use them as the zero.

        The robot should be at rest and out of contact. Gravity compensation (if any) is
        re-referenced to this pose. Raises TimeoutError if ``n`` fresh estimates do not arrive
        within ``timeout`` seconds of driver time. The default 15 (0.5 s at 30 Hz) is a quick
        zero; the skills and the wiper average :data:`TARE_SAMPLES`, whose residual is smaller.
        The default timeout, 2 s, is four times those 15 frames' time, room for dropped frames
        (the factor :func:`controllers.runtime.tare_timeout` allows).
        """
        samples = collect_fresh(self.source, self.robot, n, timeout)
        self.tare_state = Tare.from_estimates(samples)
        if self.gravity is not None:
            self.gravity.set_tare_pose(self.robot.get_status())
        return self.tare_state


def collect_fresh(source: WrenchSource, robot: StretchDriver, n: int, timeout: float, poll: float = 0.01) -> list[WrenchEstimate]:
    """``n`` fresh (not stale) estimates with distinct sequence numbers, waiting in driver time
    (s) up to ``timeout`` (:func:`robot_io.polling.collect_estimates`; TimeoutError after).
    ``poll`` 10 ms, a third of the 33 ms frame interval: a new estimate is taken within a
    third of a frame of its arrival."""
    return collect_estimates(source.read, n, now=robot.now, sleep=robot.sleep, poll=poll, timeout=timeout,
                             accept=lambda est: not est.stale)


#: Estimates a skill's or the wiping controller's tare averages (2 s at 30 Hz). Why: the tare's
#: own error stays in every later reading, and the estimate's error is correlated over 0.2 s;
#: 15 frames left about 1.3 N, 60 about 0.8 N (``docs/controllers.md``, ``vfts-tasks``).
TARE_SAMPLES = 60

__all__ = [
    "TARE_SAMPLES",
    "AtCapture",
    "CompensatedWrench",
    "GravityCompensation",
    "authors_sensor_to_robot",
    "collect_fresh",
    "express",
    "wrench_transform",
]
