"""Stretch kinematics from Hello Robot's URDF (``hello-robot-stretch-urdf``) through pinocchio.

The shipped URDFs have no mobile-base joints and drive the telescoping arm with four prismatic
joints. :class:`StretchKinematics` adds a planar root joint (odometry x, y, θ), locks the wheels,
head and fingers, and maps the library's eight joints onto the model:

==============  =====================================================================
``base_x``       translation of the base along its heading (m)
``base_theta``   rotation of the base about z (rad)
``lift``         ``joint_lift`` (m)
``arm``          total extension; each of ``joint_arm_l3..l0`` moves ``arm / 4`` (m)
``wrist_*``      ``joint_wrist_yaw``, ``joint_wrist_pitch``, ``joint_wrist_roll`` (rad)
``gripper``      not part of the rigid chain (the fingers are locked at the URDF's zero)
==============  =====================================================================

Named frames (``frames``): ``base`` (``base_link``: x forward, y left, z up), ``wrist``
(``link_wrist_roll``), ``sensor`` (the ATI Mini45 frame, added here), ``fingertip_left``,
``fingertip_right``, ``grasp_center`` and ``camera`` (eye-in-hand camera, optical frame:
z along the view, x right, y down).

The sensor frame sits at the tool face between the wrist and the gripper, fixed to the roll
link, and is oriented so that at zero wrist yaw, pitch and roll the authors' fixed mapping
holds: base Fx = sensor Fy, base Fy = -sensor Fz, base Fz = -sensor Fx. So sensor x points
down, y forward, and z out along the gripper (the arm extends toward base -y).
"""

from __future__ import annotations

import importlib.resources
import math
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np
import pinocchio as pin

from .types import JOINTS, RobotStatus, check_joint

_JOINT_SET = frozenset(JOINTS)
#: How many joint configurations :class:`StretchKinematics` keeps the frames of: more than one
#: is in use at a time (a controller's status of now and the one at an estimate's capture time,
#: which the safety monitor and the frame change read; in the simulator also the physics' own).
FK_CACHE_SIZE = 4

#: Rotation taking sensor-frame vectors to base-frame vectors at zero wrist yaw, pitch, roll
#: (the authors' mapping: base = (Fy_s, -Fz_s, -Fx_s)).
R_BASE_SENSOR_LEVEL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])

GRAVITY = 9.80665  # m/s²

_MODELS = {
    "SE3": ("SE3", "eoa_wrist_dw3_tool_sg3"),
    "RE2": ("RE2V0", "tool_stretch_dex_wrist"),
    "RE2V0": ("RE2V0", "tool_stretch_dex_wrist"),
    "RE1": ("RE1V0", "tool_stretch_dex_wrist"),
    "RE1V0": ("RE1V0", "tool_stretch_dex_wrist"),
}

# URDF links where the gripper mounts on the roll link (the sensor's tool face).
_MOUNT_LINKS = ("link_gripper_s3_body", "link_straight_gripper")
_ARM_JOINTS = ("joint_arm_l3", "joint_arm_l2", "joint_arm_l1", "joint_arm_l0")
_LOCKED_PREFIXES = ("joint_left_wheel", "joint_right_wheel", "joint_head_pan", "joint_head_tilt", "joint_gripper_finger")

# Eye-in-hand camera pose in the sensor frame for URDFs that carry none (RE1/RE2 dex wrist).
# Taken from the SE3 URDF's gripper_camera_color_optical_frame relative to its sensor frame:
# about 6 cm above and 6 cm out along the gripper, looking along the gripper and tilted 10°
# down at the fingers, as the Stretch Teleop Kit camera sits. Image right is sensor -y and
# image down is about sensor +x, which is the authors' arrow convention.
_CAMERA_IN_SENSOR_P = np.array([-0.0629, 0.0090, 0.0564])
_C10, _S10 = np.cos(np.radians(10.0)), np.sin(np.radians(10.0))
_CAMERA_IN_SENSOR_R = np.array([[0.0, _C10, _S10], [-1.0, 0.0, 0.0], [0.0, -_S10, _C10]])


class KinematicsError(ValueError):
    """A bad model name, a missing URDF, or a frame that does not exist."""


@dataclass(frozen=True)
class Pose:
    """A rigid transform: ``p_parent = rotation @ p_child + translation`` (m)."""

    rotation: np.ndarray
    translation: np.ndarray

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.translation
        return m


@dataclass(frozen=True)
class GripperLoad:
    """Mass (kg) and centre of mass (m, in the sensor frame) of everything beyond the sensor."""

    mass: float
    com_sensor: np.ndarray


def urdf_path(model: str = "SE3", tool: str | None = None) -> Path:
    """Path of the hello-robot-stretch-urdf file for ``model`` (SE3, RE2, RE1) and ``tool``.

    The default tool has the dexterous wrist (yaw, pitch, roll), which the VFTS skills need.
    """
    try:
        folder, default_tool = _MODELS[model]
    except KeyError:
        raise KinematicsError(f"unknown Stretch model {model!r}; expected one of {', '.join(_MODELS)}") from None
    tool = tool or default_tool
    try:
        root = importlib.resources.files("stretch_urdf")
    except ModuleNotFoundError as exc:  # pragma: no cover - dependency is declared
        raise KinematicsError("hello-robot-stretch-urdf is not installed (pip install hello-robot-stretch-urdf)") from exc
    path = Path(str(root / folder / f"stretch_description_{folder}_{tool}.urdf"))
    if not path.is_file():
        raise KinematicsError(f"no URDF for model {model!r} with tool {tool!r}: {path} does not exist")
    return path


class StretchKinematics:
    """Forward kinematics, Jacobians and wrench-to-effort maps of a Stretch.

    Args:
        model: ``"SE3"`` (default), ``"RE2"`` or ``"RE1"``.
        tool: the URDF's end-of-arm tool name; the default has the dexterous wrist.
        urdf: an explicit URDF file (e.g. a robot's calibrated ``exported_urdf/stretch.urdf``).
    """

    FRAME_NAMES = ("base", "wrist", "sensor", "fingertip_left", "fingertip_right", "grasp_center", "camera")

    def __init__(self, model: str = "SE3", tool: str | None = None, urdf: str | Path | None = None) -> None:
        path = Path(urdf) if urdf is not None else urdf_path(model, tool)
        if not path.is_file():
            raise KinematicsError(f"URDF file not found: {path}")
        self.model_name = model
        self.urdf = path
        full = pin.buildModelFromUrdf(str(path), pin.JointModelPlanar())
        for needed in ("joint_lift", "joint_wrist_yaw", "joint_wrist_pitch", "joint_wrist_roll", *_ARM_JOINTS):
            if not full.existJointName(needed):
                raise KinematicsError(f"{path.name} has no {needed}; a dexterous wrist URDF is required")
        locked = [j for j in range(1, full.njoints) if full.names[j].startswith(_LOCKED_PREFIXES)]
        self.model = pin.buildReducedModel(full, locked, pin.neutral(full))
        m = self.model
        self._add_frames(full, locked)
        self.data = m.createData()
        self._q_shape = (int(m.nq),)
        # configuration bytes -> [data holding its frame placements, {(frame, relative_to): (R, p)},
        # {frame: Jacobian}]; least recently used first. Every query goes through it (see _entry).
        self._cache: OrderedDict[bytes, list] = OrderedDict()
        self._status_q: tuple[RobotStatus, tuple, np.ndarray] | None = None  # see _q

        self._iq = {n: m.joints[m.getJointId(n)].idx_q for n in ("joint_lift", *_ARM_JOINTS)}
        self._iq.update({n: m.joints[m.getJointId(f"joint_{n}")].idx_q for n in ("wrist_yaw", "wrist_pitch", "wrist_roll")})
        iq = self._iq
        self._q_order = np.array(
            [0, 1, 2, 3, iq["joint_lift"], *(iq[j] for j in _ARM_JOINTS), iq["wrist_yaw"], iq["wrist_pitch"], iq["wrist_roll"]]
        )
        if sorted(self._q_order.tolist()) != list(range(m.nq)):
            raise KinematicsError(f"{path.name}: unexpected joints after reduction: {list(m.names)}")
        iv = {n: m.joints[m.getJointId(n)].idx_v for n in m.names[1:]}
        root_v = iv["root_joint"]
        # selection matrix from the model's velocity space to the library's joints (nv x 8):
        # base_x is the planar vx (along the heading), base_theta the planar wz, and the arm
        # coordinate drives each telescoping joint by a quarter.
        sel = np.zeros((m.nv, len(JOINTS)))
        sel[root_v + 0, 0] = 1.0
        sel[root_v + 2, 1] = 1.0
        sel[iv["joint_lift"], 2] = 1.0
        for j in _ARM_JOINTS:
            sel[iv[j], 3] = 0.25
        for k, n in enumerate(("joint_wrist_yaw", "joint_wrist_pitch", "joint_wrist_roll"), start=4):
            sel[iv[n], k] = 1.0
        self._selection = sel
        self._frame_ids = {name: m.getFrameId(self.frames[name]) for name in self.FRAME_NAMES}
        self.lower = {n: float(m.lowerPositionLimit[self._iq[n]]) for n in ("wrist_yaw", "wrist_pitch", "wrist_roll")}
        self.upper = {n: float(m.upperPositionLimit[self._iq[n]]) for n in ("wrist_yaw", "wrist_pitch", "wrist_roll")}
        self.lower["lift"], self.upper["lift"] = float(m.lowerPositionLimit[self._iq["joint_lift"]]), float(
            m.upperPositionLimit[self._iq["joint_lift"]]
        )
        self.lower["arm"] = 4 * float(m.lowerPositionLimit[self._iq["joint_arm_l0"]])
        self.upper["arm"] = 4 * float(m.upperPositionLimit[self._iq["joint_arm_l0"]])
        self.gripper_load = self._distal_load(full)

    # ------------------------------------------------------------------ model building
    def _add_frames(self, full: pin.Model, locked: list[int]) -> None:
        m = self.model
        d = m.createData()
        q0 = pin.neutral(m)
        pin.framesForwardKinematics(m, d, q0)
        mount = next((f for f in _MOUNT_LINKS if m.existFrame(f)), None)
        if mount is None:
            raise KinematicsError(f"{self.urdf.name}: no gripper mount link ({', '.join(_MOUNT_LINKS)})")
        roll = m.getJointId("joint_wrist_roll")
        o_mount = d.oMf[m.getFrameId(mount)]
        o_sensor = pin.SE3(R_BASE_SENSOR_LEVEL, o_mount.translation.copy())
        j_sensor = d.oMi[roll].inverse() * o_sensor
        sensor_id = m.addFrame(pin.Frame("vfts_sensor", roll, m.getFrameId("link_wrist_roll"), j_sensor, pin.FrameType.OP_FRAME))
        frames = {
            "base": "base_link",
            "wrist": "link_wrist_roll",
            "sensor": "vfts_sensor",
            "fingertip_left": "link_gripper_fingertip_left",
            "fingertip_right": "link_gripper_fingertip_right",
            "grasp_center": "link_grasp_center",
        }
        if m.existFrame("gripper_camera_color_optical_frame"):
            frames["camera"] = "gripper_camera_color_optical_frame"
        else:
            s_cam = pin.SE3(_CAMERA_IN_SENSOR_R, _CAMERA_IN_SENSOR_P)
            placement = m.frames[sensor_id].placement * s_cam
            m.addFrame(pin.Frame("vfts_camera", roll, sensor_id, placement, pin.FrameType.OP_FRAME))
            frames["camera"] = "vfts_camera"
        for name, link in frames.items():
            if not m.existFrame(link):
                raise KinematicsError(f"{self.urdf.name}: frame {link!r} (for {name!r}) does not exist")
        self.frames: dict[str, str] = frames

    def _distal_load(self, full: pin.Model) -> GripperLoad:
        """Mass and COM of the roll link, gripper and fingers, in the sensor frame (from the URDF)."""
        d = full.createData()
        q = pin.neutral(full)
        pin.forwardKinematics(full, d, q)
        total = pin.Inertia.Zero()
        for j in range(1, full.njoints):
            name = full.names[j]
            if name == "joint_wrist_roll" or name.startswith("joint_gripper_finger"):
                total += d.oMi[j].act(full.inertias[j])
        # sensor pose in the full model at neutral equals the reduced model's at neutral
        dr = self.model.createData()
        pin.framesForwardKinematics(self.model, dr, pin.neutral(self.model))
        o_s = dr.oMf[self.model.getFrameId("vfts_sensor")]
        com = o_s.inverse().act(total.lever)
        return GripperLoad(mass=float(total.mass), com_sensor=np.array(com))

    # ------------------------------------------------------------------ configuration
    def configuration(self, joints: Mapping[str, float] | RobotStatus, base_y: float = 0.0) -> np.ndarray:
        """The pinocchio configuration for joint positions (m, rad); missing joints are 0.

        ``base_x``/``base_theta`` place the base in the odometry frame together with ``base_y``.
        """
        pos = joints.positions() if isinstance(joints, RobotStatus) else joints
        if not _JOINT_SET.issuperset(pos):
            for name in pos:
                check_joint(name)
        get = pos.get
        th = float(get("base_theta", 0.0))
        a = float(get("arm", 0.0)) / 4.0
        q = np.empty(self._q_shape)
        q[self._q_order] = (float(get("base_x", 0.0)), base_y, np.cos(th), np.sin(th), get("lift", 0.0), a, a, a, a,
                            get("wrist_yaw", 0.0), get("wrist_pitch", 0.0), get("wrist_roll", 0.0))
        return q

    def configuration_unchecked(
        self, x: float, y: float, theta: float, lift: float, arm: float, yaw: float, pitch: float, roll: float
    ) -> np.ndarray:
        """The configuration for already-validated values (m, rad); the simulator's hot path."""
        a = 0.25 * arm
        q = np.empty(self._q_shape)
        q[self._q_order] = (x, y, math.cos(theta), math.sin(theta), lift, a, a, a, a, yaw, pitch, roll)
        return q

    def _q(self, joints: Mapping[str, float] | RobotStatus | np.ndarray) -> np.ndarray:
        if isinstance(joints, np.ndarray):
            if joints.shape != self._q_shape:
                raise KinematicsError(f"configuration must have shape {self._q_shape}, got {joints.shape}")
            return joints
        if isinstance(joints, RobotStatus):
            # a controller asks several questions of one status: its configuration once, kept
            # while the status holds the same joint states (JointState is immutable)
            states = tuple(joints.joints.items())
            memo = self._status_q
            if memo is not None and memo[0] is joints and memo[1] == states:
                return memo[2]
            q = self.configuration(joints)
            self._status_q = (joints, states, q)
            return q
        return self.configuration(joints)

    def _fid(self, frame: str) -> int:
        try:
            return self._frame_ids[frame]
        except KeyError:
            if self.model.existFrame(frame):
                return self.model.getFrameId(frame)
            raise KinematicsError(
                f"unknown frame {frame!r}; expected one of {', '.join(self.FRAME_NAMES)} or a URDF frame name"
            ) from None

    # ------------------------------------------------------------------ queries
    def _entry(self, q: np.ndarray) -> list:
        """The cache entry of configuration ``q``, computing its frame placements when new.

        Keyed on ``q``'s bytes, so a changed (or mutated) configuration is a new entry; the
        results are those of a fresh computation, bit for bit.
        """
        key = q.tobytes()
        entry = self._cache.get(key)
        if entry is not None:
            self._cache.move_to_end(key)
            return entry
        if len(self._cache) >= FK_CACHE_SIZE:
            _, entry = self._cache.popitem(last=False)
            data = entry[0]
        else:
            data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        entry = [data, {}, {}]
        self._cache[key] = entry
        return entry

    def fk(self, joints: Mapping[str, float] | RobotStatus | np.ndarray, frame: str, relative_to: str = "base") -> Pose:
        """Pose of ``frame`` in ``relative_to`` (``"base"``, ``"odom"`` or any frame name).

        ``joints`` is a dict of positions, a :class:`RobotStatus`, or a configuration vector.
        Repeated queries at one configuration are served from a cache.
        """
        rotation, translation = self._pose(joints, frame, relative_to)
        return Pose(rotation=rotation.copy(), translation=translation.copy())

    def _pose(self, joints: Mapping[str, float] | RobotStatus | np.ndarray, frame: str,
              relative_to: str) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`fk`'s rotation and translation as the cache holds them (read-only arrays)."""
        data, poses, _ = self._entry(self._q(joints))
        cached = poses.get((frame, relative_to))
        if cached is None:
            o_f = data.oMf[self._fid(frame)]
            if relative_to == "odom":
                ref = pin.SE3.Identity()
            else:
                ref = data.oMf[self._fid(relative_to)]
            rel = ref.actInv(o_f)
            rotation, translation = rel.rotation.copy(), rel.translation.copy()
            rotation.setflags(write=False)
            translation.setflags(write=False)
            cached = poses[(frame, relative_to)] = (rotation, translation)
        return cached

    def sensor_jacobian(self, joints: Mapping[str, float] | RobotStatus | np.ndarray, frame: str = "sensor") -> np.ndarray:
        """Jacobian (6 x 8) of ``frame``'s twist [v; ω], expressed in that frame, over :data:`JOINTS`.

        Columns follow :data:`robot_io.JOINTS` (m/s and rad/s per unit joint rate); the gripper
        column is zero because the fingers are beyond the chain.
        """
        return self._jacobian(self._q(joints), frame).copy()

    def _jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        jacobians = self._entry(q)[2]
        jac = jacobians.get(frame)
        if jac is None:
            full = pin.computeFrameJacobian(self.model, self.data, q, self._fid(frame), pin.LOCAL)
            jac = jacobians[frame] = self._library_columns(full)
            jac.setflags(write=False)
        return jac

    def fk_and_jacobian(self, joints: Mapping[str, float] | RobotStatus | np.ndarray, frame: str = "sensor") -> tuple[Pose, np.ndarray]:
        """Pose of ``frame`` in the base frame and its local Jacobian (6 x 8), in one pass."""
        q = self._q(joints)
        return self.fk(q, frame, "base"), self._jacobian(q, frame).copy()

    def _library_columns(self, full: np.ndarray) -> np.ndarray:
        return full @ self._selection

    def joint_efforts(self, joints: Mapping[str, float] | RobotStatus | np.ndarray, wrench_sensor: np.ndarray) -> np.ndarray:
        """Generalized forces (8,) that a wrench at the sensor puts on each joint: Jᵀ w.

        ``wrench_sensor`` is ``[F, T]`` in the sensor frame (N, N·m), applied by the world on
        the gripper. Result per :data:`JOINTS`: N for base_x, lift, arm; N·m for the others.
        A motor must supply the opposite to hold still.
        """
        w = np.asarray(wrench_sensor, dtype=float)
        if w.shape != (6,):
            raise KinematicsError(f"wrench must have shape (6,), got {w.shape}")
        return self.sensor_jacobian(joints).T @ w

    def sensor_to_base(self, joints: Mapping[str, float] | RobotStatus | np.ndarray) -> np.ndarray:
        """Rotation (3x3) taking sensor-frame vectors into the base frame."""
        return self._pose(joints, "sensor", "base")[0].copy()

    def gravity_wrench(self, joints: Mapping[str, float] | RobotStatus | np.ndarray, load: GripperLoad | None = None) -> np.ndarray:
        """Wrench (sensor frame, N and N·m) that the weight of ``load`` puts on the sensor.

        The base is assumed level (base z is vertical). ``load`` defaults to the URDF's roll
        link, gripper and fingers (:attr:`gripper_load`).
        """
        return gravity_wrench_from_rotation(self.sensor_to_base(joints), load or self.gripper_load)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (several times faster than ``np.cross`` for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def gravity_wrench_from_rotation(r_up_sensor: np.ndarray, load: GripperLoad) -> np.ndarray:
    """Wrench (sensor frame) of ``load``'s weight, given the sensor's rotation in a z-up frame."""
    w = -load.mass * GRAVITY
    fx, fy, fz = r_up_sensor[2].tolist()  # the sensor axes' z components: R.T @ [0, 0, w] = w * R[2]
    fx, fy, fz = fx * w, fy * w, fz * w
    cx, cy, cz = load.com_sensor.tolist()
    return np.array([fx, fy, fz, cy * fz - cz * fy, cz * fx - cx * fz, cx * fy - cy * fx])
