"""Settings of the simulated robot (:class:`MockConfig`) and the start pose it begins in
(:data:`DEFAULT_START`), apart from the scene (:mod:`robot_io.sim.scene`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from robot_io.util.config import ConfigBase, check_fields

from ..kinematics import GripperLoad
from ..types import check_joint
from .camera import SimCameraConfig
from .efforts import EFFORT_PLAY_JOINTS

__all__ = ["DEFAULT_START", "DEFAULT_START_BED_HEIGHT", "MockConfig"]


@dataclass(frozen=True)
class MockConfig(ConfigBase):
    """Settings of the simulated robot (not of the scene).

    Attributes:
        model: Stretch model whose URDF gives the kinematics (SE3, RE2, RE1).
        physics_dt: physics step (s).
        effort_noise_pct: standard deviation of the noise on each reported effort (%); the
            default 0.5 is a simulator figure, not a measurement of a Stretch.
        holding_cloth: whether the gripper starts holding a wiping cloth.
        start: joint positions at construction (m, rad, pct); missing joints use
            :data:`DEFAULT_START`, with ``base_x`` placed so the grasp centre is over the
            blanket's edge and ``lift`` moved with the bed (:data:`DEFAULT_START` is for the
            default 0.60 m bed: a bed 10 cm higher starts the lift 10 cm higher, so the
            fingertips hang about 12 cm over the blanket on any bed) when not given.
        gripper_load: mass and COM beyond the sensor; None takes the URDF's.
        camera: the look of the simulated eye-in-hand camera (gripper, environment, nuisance,
            JPEG, motion blur); see :class:`~robot_io.sim.camera.SimCameraConfig`.
        effort_play: joint friction as the efforts see it, per joint of
            :data:`~robot_io.sim.efforts.EFFORT_PLAY_JOINTS` (N for lift and arm, N·m for the
            wrist joints; missing joints 0): a joint held by its controller does not move, so
            its motor current does not change, until the load has changed by more than the
            friction band; the reported load lags the true one by up to that width (a backlash
            or "play" operator, rate-independent). 0 everywhere (the default): the efforts
            follow the load exactly, up to the noise.
            :data:`~robot_io.sim.efforts.REALISTIC_EFFORT_PLAY` approximates a real Stretch's
            friction.
        effort_drift: slow offsets of the efforts, per joint of
            :data:`~robot_io.sim.efforts.EFFORT_PLAY_JOINTS` (the standard deviation, N or N·m;
            missing joints 0): each reported load is off by a constant of the session plus a
            slow wander (three sinusoids of periods 10-60 s), drawn from the seed, as a real
            Stretch's motor currents drift with temperature, cable drag and the pose of the
            arm. :data:`~robot_io.sim.efforts.REALISTIC_EFFORT_DRIFT` is sized with the friction
            bands to the paper's Effort Baseline.
    """

    model: str = "SE3"
    physics_dt: float = 0.01
    effort_noise_pct: float = 0.5
    holding_cloth: bool = False
    start: Mapping[str, float] = field(default_factory=dict)
    gripper_load: GripperLoad | None = None
    camera: SimCameraConfig = field(default_factory=SimCameraConfig)
    effort_play: Mapping[str, float] = field(default_factory=dict)
    effort_drift: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_fields(self)
        for field_name, what in (("effort_play", "friction band"), ("effort_drift", "drift")):
            for name, width in getattr(self, field_name).items():
                if name not in EFFORT_PLAY_JOINTS:
                    raise ValueError(f"{field_name}: unknown joint {name!r}; expected some of "
                                     f"{', '.join(EFFORT_PLAY_JOINTS)}")
                if width < 0:
                    raise ValueError(f"{field_name}[{name!r}] must be a finite {what} >= 0, got {width!r}")
        if not 1e-4 <= self.physics_dt <= 0.02:
            raise ValueError(f"physics_dt must be within [0.0001, 0.02] s, got {self.physics_dt!r}")
        if not self.effort_noise_pct >= 0:
            raise ValueError(f"effort_noise_pct must be >= 0, got {self.effort_noise_pct!r}")
        for name in self.start:
            check_joint(name)


#: The paper's blanket-grasp start (the authors' make_bed HOME: lift 0.95 m, arm 0.4 m, pitch
#: -45°, gripper open), with the lift lowered so the fingertips hang about 12 cm over the blanket.
DEFAULT_START: dict[str, float] = {
    "base_x": 0.0,
    "base_theta": 0.0,
    "lift": 0.80,
    "arm": 0.30,
    "wrist_yaw": 0.0,
    "wrist_pitch": -math.pi / 4,
    "wrist_roll": 0.0,
    "gripper": 50.0,
}
#: The bed height (m) :data:`DEFAULT_START`'s lift is for; the default start moves with the bed.
DEFAULT_START_BED_HEIGHT = 0.60
