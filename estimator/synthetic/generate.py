"""Synthetic VFTS datasets: the simulated Stretch driven through the paper's data protocol.

The authors recorded their data by teleoperating the Stretch: pressing the gripper down on the
bed and on objects, sliding it, grasping and pulling a blanket, twisting and tilting the wrist
in contact, while an ATI sensor under the gripper gave the ground truth. :func:`generate_dataset`
does the same on :class:`~robot_io.sim.MockStretch`: scripted episodes with seeded random targets,
every 30 Hz camera frame written with the true sensor-frame wrench and the robot state through
:func:`estimator.data.layout.write_sample`, in the authors' layout::

    <root>/train/<environment>_<gripper>_<k>/{cam,ft,robot_state}/<stem>.{jpg,npy,txt}
    <root>/test/<held-out environment>_<gripper>_<k>/...

so the same reader, trainer and evaluator serve synthetic and real data. Whole camera
environments (backgrounds) are held out for the test split, as the paper held out tasks.

Episodes (each picked at random, with random targets, while the session lasts):

- ``press_bed``: set a random wrist (pitch, yaw, roll) in free air, lower the lift onto the bed
  until the true force reaches a random target up to ``max_force``, hold, and in contact
  optionally slide (base or arm), twist (yaw, roll) or tilt (pitch) the wrist, or open or close
  the gripper; lift off.
- ``press_limb``: the same on the manikin's forearm or thigh.
- ``pull_blanket``: lower onto the blanket's edge, close, lift, drive the base forward until the
  blanket pulls back with a random target; then, holding it taut as the cover skill does, mostly
  lower it 3-9 cm and sometimes turn the wrist a little (roll or yaw); release.
- ``wipe_limb``: as the cleaning skill does: take a cloth, point it straight down (wrist pitch
  -1.5 to -1.25 rad), press it on the forearm or thigh to a random 2-9 N of contact force and
  make 1-3 strokes of 8-25 cm along the limb at 1-4 cm/s while the lift follows its curve
  (strokes stay within 10-90 % of the limb's length and stop when the cloth catches), then lift
  off and give the cloth back if the session did not start with one.
- ``cover_pull``: the cover skill's pull as its trials begin: the blanket's corner handed to the
  gripper at the start pose a little short of where it goes taut, the base driven forward until
  it pulls back with a random 2-15 N, then held taut, lowered, twisted and let go as above. The
  whole ``pull_blanket`` episode (approach, grasp, 0.6 m of slack) outlasts a short session, so
  without this one a dataset of 18 s sessions holds few taut pulls.

Data collection uses the true force to keep every sample under ``max_force`` (as the operator
watched the ATI's readings): the targets stay 8 N below it, and whenever the true force passes
6 N below it the robot stops, raises the lift 4 cm and starts the next episode. Approaches to a
surface run at 5 cm/s and stop on an unexpected touch.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from robot_io import JOINTS
from robot_io.sim import MockConfig, MockStretch, SceneConfig
from robot_io.sim.efforts import REALISTIC_EFFORT_DRIFT, REALISTIC_EFFORT_PLAY
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_known_keys, check_number, check_output_dir

from estimator.data.layout import state_record, write_sample

#: Episodes of the protocol.
EPISODES: tuple[str, ...] = ("press_bed", "press_limb", "pull_blanket", "wipe_limb", "cover_pull")
#: Epoch (s) of the first session's clock: stems look like a recorder's (``1700000000_000``).
EPOCH0 = 1_700_000_000.0
PERIOD = 1 / 30


def _camera_module():  # noqa: ANN202 - the simulated camera's config types, imported when used
    from robot_io.sim import camera as sim_camera

    return sim_camera


def _backgrounds_module():  # noqa: ANN202 - the simulated camera's background names, imported when used
    from robot_io.sim import backgrounds

    return backgrounds


@dataclass(frozen=True)
class SynthConfig(ConfigBase):
    """What :func:`generate_dataset` writes.

    Attributes:
        gripper: the simulated gripper, ``"tendon"`` or ``"pneumatic"``.
        train_environments: camera environments of the train split (None: the rooms of
            :data:`~robot_io.sim.backgrounds.ENVIRONMENTS` but the test ones; a randomized
            background such as ``"patterned"`` only when named).
        test_environments: environments held out for the test split.
        sessions_per_environment: sessions recorded in each training environment.
        test_sessions: sessions recorded in each held-out environment (None: as many as
            ``sessions_per_environment``); more of them make the test split's wrench
            distribution less a matter of which episodes a few sessions happened to draw.
        session_seconds: simulated time per session (s); 30 samples per second.
        max_force: no sample's true force magnitude exceeds this (N); the skills' safety limit.
        episode_weights: relative frequency of each episode of :data:`EPISODES`.
        seed: seeds every session (scene, episodes, camera nuisance).
        jpeg_quality: quality of the written JPEGs (the authors' recorder: OpenCV's default 95).
        vary_rooms: give every session its own instance of its environment (another pattern
            scale, angle and colours: :attr:`~robot_io.sim.camera.SimCameraConfig.variant`), as a
            lab records in several rooms; False: every session shows the canonical look.
        rooms_per_session: with ``vary_rooms``, how many instances of its environment a session
            shows, each for an equal span of its time (domain randomization: the background
            switches between two frames, whatever the arm is doing). More backgrounds per sample
            keep a network from reading the pattern behind the fingers as force; an episode
            lasts several seconds, so switching per episode would add few. Session ``index``
            sees variants ``index * rooms_per_session + 1`` onward, so no two sessions share a room.
        effort_play: the simulated joints' friction as the efforts see it
            (:attr:`~robot_io.sim.MockConfig.effort_play`; default a real Stretch's size), so that the
            Effort Baseline meets friction as on a real robot.
        effort_drift: the efforts' slow offsets (:attr:`~robot_io.sim.MockConfig.effort_drift`;
            default :data:`~robot_io.sim.efforts.REALISTIC_EFFORT_DRIFT`).
    """

    gripper: str = "tendon"
    train_environments: tuple[str, ...] | None = None
    test_environments: tuple[str, ...] = ("living_room",)
    sessions_per_environment: int = 2
    test_sessions: int | None = None
    session_seconds: float = 60.0
    max_force: float = 25.0
    episode_weights: Mapping[str, float] = field(default_factory=lambda: {"press_bed": 0.3, "press_limb": 0.2,
                                                                         "pull_blanket": 0.15, "wipe_limb": 0.2,
                                                                         "cover_pull": 0.15})
    seed: int = 0
    jpeg_quality: int = 95
    vary_rooms: bool = True
    rooms_per_session: int = 1
    effort_play: Mapping[str, float] = field(default_factory=lambda: dict(REALISTIC_EFFORT_PLAY))
    effort_drift: Mapping[str, float] = field(default_factory=lambda: dict(REALISTIC_EFFORT_DRIFT))

    def __post_init__(self) -> None:
        check_fields(self)
        cam, bgs = _camera_module(), _backgrounds_module()
        grippers = getattr(cam, "CAMERA_GRIPPERS", ("tendon", "pneumatic"))
        if self.gripper not in grippers:
            raise ValueError(f"SynthConfig.gripper must be one of {', '.join(grippers)}, got {self.gripper!r}")
        rooms = tuple(getattr(bgs, "ENVIRONMENTS", ()))
        envs = tuple(getattr(bgs, "ALL_ENVIRONMENTS", rooms))
        test = tuple(self.test_environments)
        train = tuple(self.train_environments) if self.train_environments is not None else tuple(e for e in rooms if e not in test)
        for name, group in (("test_environments", test), ("train_environments", train)):
            if not group:
                raise ValueError(f"SynthConfig.{name} must name at least one environment")
            for e in group:
                if e not in envs:
                    raise ValueError(f"SynthConfig.{name}: unknown environment {e!r}; expected some of {', '.join(envs)}")
        both = sorted(set(train) & set(test))
        if both:
            raise ValueError(f"SynthConfig: environments {', '.join(both)} are in both train and test; hold them out whole")
        object.__setattr__(self, "train_environments", train)
        object.__setattr__(self, "test_environments", test)
        if self.test_sessions is None:
            object.__setattr__(self, "test_sessions", self.sessions_per_environment)
        for name in ("sessions_per_environment", "test_sessions", "rooms_per_session", "seed", "jpeg_quality"):
            v = getattr(self, name)
            if v < (1 if name != "seed" else 0):
                raise ValueError(f"SynthConfig.{name} must be an int >= {1 if name != 'seed' else 0}, got {v!r}")
        MockConfig(effort_play=self.effort_play, effort_drift=self.effort_drift)  # validates them
        object.__setattr__(self, "effort_play", dict(self.effort_play))
        object.__setattr__(self, "effort_drift", dict(self.effort_drift))
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"SynthConfig.jpeg_quality must be in [1, 100], got {self.jpeg_quality}")
        check_number("SynthConfig.session_seconds", self.session_seconds, positive=True)
        check_number("SynthConfig.max_force", self.max_force, positive=True)
        weights = dict(self.episode_weights)
        check_known_keys("SynthConfig.episode_weights", weights, EPISODES)
        for k, v in weights.items():
            if v < 0:
                raise ValueError(f"SynthConfig.episode_weights[{k!r}] must be non-negative, got {float(v)}")
        if sum(weights.values()) <= 0:
            raise ValueError("SynthConfig.episode_weights must give some episode a positive weight")
        object.__setattr__(self, "episode_weights", weights)


@dataclass
class SplitReport:
    """The wrench distribution of one split: samples, sessions and per-axis statistics."""

    split: str
    sessions: int = 0
    samples: int = 0
    wrenches: list[np.ndarray] = field(default_factory=list, repr=False)

    def stats(self) -> dict[str, object]:
        """Per axis (Fx..Tz): mean, std, min, 5th and 95th percentile, max; and force bands."""
        w = np.array(self.wrenches) if self.wrenches else np.zeros((0, 6))
        out: dict[str, object] = {"split": self.split, "sessions": self.sessions, "samples": self.samples}
        if len(w):
            f = np.linalg.norm(w[:, :3], axis=1)
            out["axes"] = {axis: {"mean": float(w[:, i].mean()), "std": float(w[:, i].std()), "min": float(w[:, i].min()),
                                  "p5": float(np.percentile(w[:, i], 5)), "p95": float(np.percentile(w[:, i], 95)),
                                  "max": float(w[:, i].max())}
                           for i, axis in enumerate(("Fx", "Fy", "Fz", "Tx", "Ty", "Tz"))}
            out["force_bands"] = {"<1 N": float(np.mean(f < 1)), "1-5 N": float(np.mean((f >= 1) & (f < 5))),
                                  "5-15 N": float(np.mean((f >= 5) & (f < 15))), ">=15 N": float(np.mean(f >= 15)),
                                  "max N": float(f.max())}
        return out

    def format(self) -> str:
        """A small text table of :meth:`stats`."""
        s = self.stats()
        lines = [f"{self.split}: {self.samples} samples in {self.sessions} sessions"]
        if "axes" in s:
            lines.append("axis |    mean |     std |     min |      p5 |     p95 |     max")
            for axis, a in s["axes"].items():  # type: ignore[union-attr]
                lines.append(f"{axis:>4} | {a['mean']:7.2f} | {a['std']:7.2f} | {a['min']:7.2f} | {a['p5']:7.2f} | "
                             f"{a['p95']:7.2f} | {a['max']:7.2f}")
            bands = s["force_bands"]
            lines.append("|F|: " + ", ".join(f"{k} {100 * v:.0f} %" if k != "max N" else f"max {v:.1f} N"
                                            for k, v in bands.items()))  # type: ignore[union-attr]
        return "\n".join(lines)


# --------------------------------------------------------------------------------------- recording
class _TooHard(Exception):
    """Internal: the true force passed the guard; the episode is abandoned after backing off."""


class _Session:
    """One recorded session: a simulated Stretch, a clock offset, and the writer."""

    def __init__(self, out: Path, robot: MockStretch, t0: float, seconds: float, max_force: float,
                 jpeg_quality: int, report: SplitReport, tick: Callable[[], None] | None) -> None:
        self.out, self.robot, self.t0, self.end = out, robot, t0, robot.now() + seconds
        self.max_force = max_force
        self.report = report
        self.tick = tick
        self.samples = 0
        self.jpeg = int(jpeg_quality)
        self.last_index = -1
        # stop a motion this far below the limit: braking (a few mm) adds a few newtons
        self.guard = max_force - 6.0
        #: camera looks shown in turn over equal spans of the session (SynthConfig.rooms_per_session)
        self.rooms: list = []
        self._start, self._seconds = robot.now(), float(seconds)
        self._relieving = False

    @property
    def over(self) -> bool:
        return self.robot.now() >= self.end

    def force(self) -> float:
        """The true force magnitude the sensor reads (N), the gripper's weight change included."""
        return float(np.linalg.norm(self.robot.true_wrench("sensor")[:3]))

    def contact_force(self) -> float:
        """The magnitude of the force from contacts alone (N): what a press target means."""
        return float(np.linalg.norm(self.robot.true_contact_wrench()[:3]))

    def step(self) -> None:
        """Advance one camera period and write the new frame with its true wrench and state."""
        robot = self.robot
        # sleep just past the next camera tick (the simulator's clock moves in physics steps)
        target = (self.last_index + 1) * PERIOD if self.last_index >= 0 else robot.now() + PERIOD
        robot.sleep(max(target - robot.now(), 0.0) + 0.006)
        if len(self.rooms) > 1:
            j = min(int(len(self.rooms) * (robot.now() - self._start) / self._seconds), len(self.rooms) - 1)
            if robot.config.camera != self.rooms[j]:
                robot.config = replace(robot.config, camera=self.rooms[j])
        frame = robot.get_frame()
        if frame.seq == self.last_index:
            return
        self.last_index = frame.seq
        wrench = robot.true_wrench("sensor")
        image = frame.image
        if self.jpeg != 95:  # write_sample uses OpenCV's default quality 95
            import cv2

            ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg])
            image = cv2.imdecode(buf, cv2.IMREAD_COLOR) if ok else image
        t_img = self.t0 + frame.t
        write_sample(self.out, t_img, image, t_img + 0.002, wrench,
                     state_record(robot.get_status(), robot.effort_constants))
        self.samples += 1
        self.report.samples += 1
        self.report.wrenches.append(np.asarray(wrench, float))
        if self.tick is not None:
            self.tick()
        if not self._relieving and float(np.linalg.norm(wrench[:3])) > self.guard:
            self._relieve()
            raise _TooHard()

    def _relieve(self) -> None:
        """Stop and raise the lift 4 cm (slowly, recording), as an operator would on a hard press."""
        robot = self.robot
        self._relieving = True
        try:
            robot.stop()
            spec = robot.spec("lift")
            robot.move_to("lift", min(robot.get_status().position("lift") + 0.04, spec.upper), speed=0.05)
            end = robot.now() + 3.0
            while robot.now() < end and not self.over:
                self.step()
                if not robot.get_status().is_moving():
                    break
        finally:
            self._relieving = False

    def wait(self, seconds: float) -> None:
        end = self.robot.now() + seconds
        while self.robot.now() < end - 1e-9 and not self.over:
            self.step()

    def until_still(self, timeout: float = 8.0) -> None:
        """Record until no joint moves (or the force limit is near: then stop)."""
        end = self.robot.now() + timeout
        while not self.over and self.robot.now() < end:
            self.step()
            if self.force() > self.guard:
                self.robot.stop()
            if not self.robot.get_status().is_moving():
                return

    def press(self, target: float, speed: float) -> bool:
        """Lower the lift until the contact force reaches ``target`` (N), or the true force the
        guard; False if nothing was met."""
        robot = self.robot
        if self.contact_force() >= target or self.force() >= self.guard:
            return True
        robot.set_velocity("lift", -speed)
        start = robot.get_status().position("lift")
        while not self.over:
            self.step()
            if self.contact_force() >= target or self.force() >= self.guard:
                robot.stop()
                self.until_still(2.0)
                return True
            if start - robot.get_status().position("lift") > 0.35:
                break
        robot.stop()
        self.until_still(2.0)
        return False

    def guarded(self, joint: str, delta: float, speed: float) -> None:
        """Move ``joint`` by ``delta`` in contact, stopping before the force limit."""
        robot = self.robot
        spec = robot.spec(joint)
        target = min(max(robot.get_status().position(joint) + delta, spec.lower), spec.upper)
        speed = min(speed, spec.max_speed)
        robot.move_to(joint, target, speed=speed)
        self.until_still(max(4.0, abs(delta) / speed + 2.0))

    def slide(self, joint: str, delta: float, speed: float, force: float) -> None:
        """Move ``joint`` by ``delta`` at ``speed`` while the lift holds the contact force near
        ``force`` (N), as the wiping controller follows a limb's curvature."""
        robot = self.robot
        spec = robot.spec(joint)
        target = min(max(robot.get_status().position(joint) + delta, spec.lower), spec.upper)
        speed = min(speed, spec.max_speed)
        robot.move_to(joint, target, speed=speed)
        end = robot.now() + abs(delta) / speed + 2.0
        while not self.over and robot.now() < end:
            self.step()
            contact = self.contact_force()
            if contact > force + 6.0:  # caught on something: stop and let the next stroke go
                break
            robot.set_velocity("lift", float(np.clip(-0.006 * (force - contact), -0.04, 0.04)))
            if abs(robot.get_status().position(joint) - target) < 1e-3:
                break
        robot.stop()
        self.until_still(1.0)

    def lift_to(self, height: float) -> None:
        spec = self.robot.spec("lift")
        self.robot.move_to("lift", min(max(height, spec.lower), spec.upper), speed=0.1)
        self.until_still(8.0)


# --------------------------------------------------------------------------------------- episodes
#: Lift height (m) at which the gripper clears the bed, the blanket and the manikin, for wrist
#: changes and horizontal moves.
CLEAR_LIFT = 1.0


def _clear(s: _Session) -> None:
    s.lift_to(max(s.robot.get_status().position("lift"), CLEAR_LIFT))


def _recover(s: _Session) -> None:
    """After a press too hard (already backed off): rise to the clear height, then open the
    gripper (a held blanket is let go in free air). Each new near-limit reading backs off again."""
    for _ in range(5):
        try:
            _clear(s)
            s.robot.open_gripper()
            s.until_still(3.0)
            return
        except _TooHard:
            continue


def _set_wrist(s: _Session, rng: np.random.Generator) -> None:
    _clear(s)
    robot = s.robot
    robot.move_to("wrist_pitch", float(rng.uniform(-1.3, -0.4)))
    robot.move_to("wrist_yaw", float(rng.uniform(-0.4, 0.4)))
    robot.move_to("wrist_roll", float(rng.uniform(-0.4, 0.4)))
    s.until_still()


def _approach(s: _Session, surface_z: float, gap: float = 0.03) -> None:
    """Lower the lift at 5 cm/s until the grasp centre is ``gap`` (m) above ``surface_z`` (the
    simulation knows where the surfaces are, as an operator sees them), or until something
    unexpected is touched (the true force rises 2 N)."""
    robot = s.robot
    z = robot.true_grasp_position("odom")[2]
    drop = z - (surface_z + gap + 0.04)  # the grasp centre sits a few cm above the fingertips' lowest point
    if drop <= 0:
        return
    f0 = s.force()
    spec = robot.spec("lift")
    robot.move_to("lift", max(robot.get_status().position("lift") - drop, spec.lower), speed=0.05)
    while not s.over:
        s.step()
        if s.force() > f0 + 2.0:
            robot.stop()
            s.until_still(1.0)
            return
        if not robot.get_status().is_moving():
            return


def _in_contact(s: _Session, rng: np.random.Generator) -> None:
    """Slide, twist, tilt or open/close the gripper while pressing, or hold."""
    for _ in range(int(rng.integers(2, 6))):
        kind = rng.choice(["slide_base", "slide_arm", "twist_yaw", "twist_roll", "tilt", "grip", "hold"])
        if kind == "slide_base":
            s.guarded("base_x", float(rng.uniform(-0.04, 0.04)), 0.03)
        elif kind == "slide_arm":
            s.guarded("arm", float(rng.uniform(-0.03, 0.03)), 0.03)
        elif kind == "twist_yaw":
            s.guarded("wrist_yaw", float(rng.uniform(-0.3, 0.3)), 0.5)
        elif kind == "twist_roll":
            s.guarded("wrist_roll", float(rng.uniform(-0.3, 0.3)), 0.5)
        elif kind == "tilt":
            s.guarded("wrist_pitch", float(rng.uniform(-0.15, 0.15)), 0.3)
        elif kind == "grip":  # open or close the fingers on the surface: their tips slide on it
            s.robot.move_to("gripper", float(rng.uniform(-100.0, 100.0)))
            s.until_still(3.0)
        else:
            s.wait(float(rng.uniform(0.2, 0.8)))
        if s.over:
            return


def _press_bed(s: _Session, rng: np.random.Generator) -> None:
    _set_wrist(s, rng)
    s.guarded("base_x", float(rng.uniform(-0.05, 0.05)), 0.05)
    scene = s.robot.scene
    _approach(s, scene.bed_height + scene.blanket_thickness)
    if s.press(float(rng.uniform(1.5, s.max_force - 8.0)), float(rng.uniform(0.015, 0.04))):
        _in_contact(s, rng)
    _clear(s)


def _lower_over_limb(s: _Session, limb: object, point: np.ndarray) -> None:
    """Move the grasp centre over ``point`` (odom x, y; m) at the clear height (base_x along x,
    the arm along -y), then lower it toward the limb's top."""
    robot = s.robot
    here = robot.true_grasp_position("odom")
    s.guarded("base_x", float(point[0] - here[0]), 0.05)
    s.guarded("arm", float(here[1] - point[1]), 0.05)
    _approach(s, robot.scene.bed_height + 2 * max(limb.radius_start, limb.radius_end))  # type: ignore[attr-defined]


def _press_limb(s: _Session, rng: np.random.Generator) -> None:
    robot = s.robot
    limb = robot.scene.limbs[int(rng.integers(len(robot.scene.limbs)))]
    a, b = np.array(limb.start), np.array(limb.end)
    point = a + rng.uniform(0.25, 0.75) * (b - a)
    _set_wrist(s, rng)
    _lower_over_limb(s, limb, point)
    if s.press(float(rng.uniform(1.5, min(15.0, s.max_force - 8.0))), float(rng.uniform(0.01, 0.03))):
        _in_contact(s, rng)
    _clear(s)


def _wipe_limb(s: _Session, rng: np.random.Generator) -> None:
    robot = s.robot
    had_cloth = robot.holding_cloth
    robot.grasp_cloth()
    robot.close_gripper()
    limb = robot.scene.limbs[int(rng.integers(len(robot.scene.limbs)))]
    a, b = np.array(limb.start), np.array(limb.end)
    u = float(rng.uniform(0.2, 0.5))
    point = a + u * (b - a)
    _clear(s)
    robot.move_to("wrist_pitch", float(rng.uniform(-1.5, -1.25)))
    robot.move_to("wrist_yaw", float(rng.uniform(-0.15, 0.15)))
    robot.move_to("wrist_roll", float(rng.uniform(-0.15, 0.15)))
    s.until_still()
    _lower_over_limb(s, limb, point)
    try:
        _wipe_strokes(s, rng, a, b)
    finally:
        if not had_cloth:
            robot.grasp_cloth(False)


def _wipe_strokes(s: _Session, rng: np.random.Generator, a: np.ndarray, b: np.ndarray) -> None:
    target = float(rng.uniform(2.0, 9.0))
    if s.press(target, float(rng.uniform(0.01, 0.025))):
        length = float(np.linalg.norm(b - a))
        along = (b - a) / max(length, 1e-9)
        # base_x moves along odom x, the arm along odom -y
        joint, sign = ("base_x", float(np.sign(along[0]) or 1.0)) if abs(along[0]) >= abs(along[1]) else \
            ("arm", -float(np.sign(along[1]) or 1.0))
        for _ in range(int(rng.integers(1, 4))):
            # stay on the limb, 10-90 % of its length: its ends are steps a cloth catches on
            u = float(np.dot(s.robot.true_grasp_position("odom")[:2] - a, along)) / max(length, 1e-9)
            dist = float(rng.uniform(0.08, 0.25)) / max(length, 1e-9)
            du = float(np.clip(dist if rng.random() < 0.5 else -dist, 0.1 - u, 0.9 - u))
            s.slide(joint, sign * du * length, float(rng.uniform(0.01, 0.04)), target)
            if s.over:
                break
    _clear(s)


def _pull_blanket(s: _Session, rng: np.random.Generator, start: Mapping[str, float]) -> None:
    robot = s.robot
    _clear(s)
    for joint in ("wrist_pitch", "wrist_yaw", "wrist_roll", "arm", "base_x"):
        robot.move_to(joint, start[joint], speed=min(0.05, robot.spec(joint).max_speed))
    robot.open_gripper()
    s.until_still()
    scene = robot.scene
    _approach(s, scene.bed_height + scene.blanket_thickness)
    if not s.press(4.0, 0.03):
        _clear(s)
        return
    robot.close_gripper()
    s.until_still(3.0)
    s.lift_to(robot.get_status().position("lift") + 0.08)
    x0 = _pull_and_let_go(s, rng, (0.03, 0.05), 0.6)
    robot.move_to("base_x", x0, speed=0.05)
    s.until_still()


def _pull_and_let_go(s: _Session, rng: np.random.Generator, speeds: tuple[float, float], max_travel: float) -> float:
    """With the blanket in the gripper: drive the base forward at a random speed in ``speeds``
    (m/s) until the pull reaches a random 2-15 N (or ``max_travel`` m), hold it taut
    (:func:`_hold_taut`), open and clear. Returns the base x (m) where the drive began."""
    robot = s.robot
    target = float(rng.uniform(2.0, min(15.0, s.max_force - 8.0)))
    robot.set_velocity("base_x", float(rng.uniform(*speeds)))
    x0 = robot.get_status().position("base_x")
    while not s.over and robot.get_status().position("base_x") - x0 < max_travel:
        s.step()
        if s.contact_force() >= target or s.force() >= s.guard:
            break
    robot.stop()
    s.until_still(2.0)
    _hold_taut(s, rng)
    s.wait(float(rng.uniform(0.2, 0.6)))
    robot.open_gripper()
    s.until_still(3.0)
    _clear(s)
    return x0


def _cover_pull(s: _Session, rng: np.random.Generator, start: Mapping[str, float]) -> None:
    """The cover skill's pull, as its trials begin: the blanket's corner handed to the gripper at
    the start pose, the base driven at its top speed to a random 2-10 cm short of where the
    blanket goes taut (the slack part is the hanging blanket the other pull records), then at
    3-6 cm/s until the pull reaches a random 2-15 N, held taut (:func:`_hold_taut`) and let go."""
    robot = s.robot
    world = robot.world
    world.reset()  # the operator lays the blanket back out
    robot.open_gripper()
    for joint in ("lift", "wrist_pitch", "wrist_yaw", "wrist_roll", "arm"):  # the start pose clears the bed
        robot.move_to(joint, start[joint], speed=min(0.5, robot.spec(joint).max_speed))
    s.until_still()
    if s.over:
        return
    robot.hand_blanket()
    # drive through the slack at the base's top speed, to where the anchor-to-grasp distance
    # is a few cm short of the tether length
    scene = robot.scene
    g = robot.true_grasp_position("odom")
    dz = float(g[2] - (scene.bed_height + scene.blanket_thickness))
    taut_x = scene.blanket_foot_x + math.sqrt(max(world.tether_length ** 2 - dz ** 2, 0.0))
    s.guarded("base_x", taut_x - float(g[0]) - float(rng.uniform(0.02, 0.1)), 0.12)
    if s.over or not world.blanket_state().grasped:
        return
    _pull_and_let_go(s, rng, (0.03, 0.06), 0.4)


def _hold_taut(s: _Session, rng: np.random.Generator) -> None:
    """With the pulled blanket still in the gripper, do what the cover skill does before it lets
    go: mostly lower it onto the mattress (5 cm/s to 1.5 cm above it, then 1-2 cm/s until the
    force has risen a random 3-9 N, as the skill's 8 cm drop from the start pose does), and
    sometimes turn the wrist a little (roll or yaw, up to 0.2 rad) against the pull. The caller
    then opens the gripper where it is: fingertips that spread on the mattress twist the wrist,
    which the cover skill's release does and no other episode showed."""
    robot = s.robot
    if s.over or not robot.world.blanket_state().grasped:
        return
    if rng.random() < 0.8:
        scene = robot.scene
        # pitched down as the skill holds it, the fingertips reach the mattress about when
        # the grasp centre does: 5 cm/s to 1.5 cm above it
        drop = float(robot.true_grasp_position("odom")[2]) - (scene.bed_height + scene.blanket_thickness + 0.015)
        if drop > 0:
            spec = robot.spec("lift")
            robot.move_to("lift", max(spec.lower, robot.get_status().position("lift") - drop), speed=0.05)
            s.until_still(4.0)
        # then slowly onto the mattress: the press adds to the pull, and a stiff contact overshoots
        limit = min(s.force() + float(rng.uniform(3.0, 9.0)), s.guard - 2.0)
        robot.set_velocity("lift", -float(rng.uniform(0.01, 0.02)))
        end = robot.now() + 4.0
        while not s.over and robot.now() < end and s.force() <= limit:
            s.step()
        robot.stop()
        s.until_still(2.0)
    if rng.random() < 0.5:
        s.guarded(str(rng.choice(["wrist_roll", "wrist_yaw"])), float(rng.uniform(-0.2, 0.2)), 0.3)


def record_session(out: Path, environment: str, config: SynthConfig, index: int, seed: int,
                   report: SplitReport, tick: Callable[[], None] | None = None, variant: int | None = None) -> int:
    """Record one session into ``out`` (its folder); return the number of samples written.

    ``index`` numbers the session (it seeds the scene and the episodes); ``variant`` is its first
    room (:attr:`~robot_io.sim.camera.SimCameraConfig.variant`): None takes
    ``index * config.rooms_per_session + 1`` when ``config.vary_rooms``, else 0. With
    ``vary_rooms``, the ``j``-th of ``config.rooms_per_session`` equal spans of the session sees
    room ``variant + j``.
    """
    cam = _camera_module()
    rng = np.random.default_rng([seed, index, 11])
    scene = SceneConfig.randomized(np.random.default_rng([seed, index, 12]))
    rooms = config.rooms_per_session if config.vary_rooms else 1
    first_room = (index * rooms + 1 if config.vary_rooms else 0) if variant is None else int(variant)
    camera = cam.SimCameraConfig(gripper=config.gripper, environment=environment, variant=first_room)
    robot = MockStretch(seed=int(np.random.SeedSequence([seed, index]).generate_state(1)[0] % (2**31)), scene=scene,
                        config=MockConfig(camera=camera, holding_cloth=bool(rng.random() < 0.3),
                                          effort_play=config.effort_play, effort_drift=config.effort_drift))
    start = robot.get_status().positions()
    s = _Session(out, robot, EPOCH0 + 1000.0 * index, config.session_seconds, config.max_force, config.jpeg_quality,
                 report, tick)
    s.rooms = [replace(camera, variant=first_room + j) for j in range(rooms)]
    names = list(config.episode_weights)
    p = np.array([config.episode_weights[n] for n in names], float)
    p /= p.sum()
    s.wait(0.5)  # a still start, in free air
    while not s.over:
        episode = str(rng.choice(names, p=p))
        try:
            if episode == "press_bed":
                _press_bed(s, rng)
            elif episode == "press_limb":
                _press_limb(s, rng)
            elif episode == "wipe_limb":
                _wipe_limb(s, rng)
            elif episode == "cover_pull":
                _cover_pull(s, rng, start)
            else:
                _pull_blanket(s, rng, start)
        except _TooHard:  # backed off already; start the next episode from the clear height
            _recover(s)
    report.sessions += 1
    return s.samples


def session_jobs(config: SynthConfig) -> list[tuple[str, str, int, int]]:
    """The sessions :func:`generate_dataset` records, in order: ``(split, environment, k, index)``,
    where ``index`` seeds the session; its folder is ``<split>/<environment>_<gripper>_<k>``."""
    jobs = [("train", e, k) for e in config.train_environments for k in range(config.sessions_per_environment)]  # type: ignore[union-attr]
    jobs += [("test", e, k) for e in config.test_environments for k in range(config.test_sessions)]  # type: ignore[union-attr,arg-type]
    return [(split, env, k, i) for i, (split, env, k) in enumerate(jobs)]


def generate_dataset(root: str | Path, config: SynthConfig = SynthConfig(),
                     progress: Callable[[int, int, str], None] | None = None) -> dict[str, SplitReport]:
    """Write a synthetic dataset under ``root`` (``train/`` and ``test/``); return per-split reports.

    ``progress(done_samples, expected_samples, label)`` is called after every sample.

    Raises:
        FileExistsError: ``root`` already holds a ``train/`` or ``test/`` folder (nothing is overwritten).
        ValueError: ``root`` is a file, or cannot be created or written (named).
    """
    root = Path(root)
    for split in ("train", "test"):
        if (root / split).exists():
            raise FileExistsError(f"{root / split} exists already; choose a new root (nothing is overwritten)")
    check_output_dir(root, "dataset root")
    jobs = session_jobs(config)
    expected = int(len(jobs) * config.session_seconds * 30)
    reports = {"train": SplitReport("train"), "test": SplitReport("test")}
    done = [0]
    for split, env, k, i in jobs:
        label = f"{split}/{env}_{config.gripper}_{k}"

        def tick(label: str = label) -> None:
            done[0] += 1
            if progress is not None:
                progress(done[0], expected, label)

        record_session(root / split / f"{env}_{config.gripper}_{k}", env, config, i, config.seed, reports[split], tick)
    return reports


__all__ = ["EPISODES", "SplitReport", "SynthConfig", "generate_dataset", "record_session", "session_jobs"]
