"""What a synthetic dataset holds (:class:`SynthConfig`): the gripper, the camera environments
of each split, how many sessions of how long, the force limit and the episodes' mix."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from robot_io.sim import MockConfig
from robot_io.sim.backgrounds import ALL_ENVIRONMENTS, ENVIRONMENTS
from robot_io.sim.camera import CAMERA_GRIPPERS
from robot_io.sim.efforts import REALISTIC_EFFORT_DRIFT, REALISTIC_EFFORT_PLAY
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_known_keys, check_number

__all__ = ["EPISODES", "SynthConfig"]

#: Episodes of the protocol.
EPISODES: tuple[str, ...] = ("press_bed", "press_limb", "pull_blanket", "wipe_limb", "cover_pull")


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
        session_seconds: simulated time per session (s); one sample per camera frame
            (:data:`robot_io.specs.CAMERA_RATE_HZ`, 30 per second).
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
        if self.gripper not in CAMERA_GRIPPERS:
            raise ValueError(f"SynthConfig.gripper must be one of {', '.join(CAMERA_GRIPPERS)}, got {self.gripper!r}")
        rooms = ENVIRONMENTS
        envs = ALL_ENVIRONMENTS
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
