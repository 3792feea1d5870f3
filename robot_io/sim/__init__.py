"""The simulated Stretch and its world, each piece in its own module, and the simulation's side
of a trial (what a person or a camera would do and see around the robot). The library never
imports it; the trial harness (:mod:`skills.harness`), the synthetic data
(:mod:`estimator.synthetic`), the command-line tools, the benchmarks and the tests do.

- :mod:`.mock`: :class:`~robot_io.sim.mock.MockStretch`, the driver over the simulated robot.
- :mod:`.mock_config`: its settings (:class:`~robot_io.sim.mock_config.MockConfig`) and start pose.
- :mod:`.joint_motion`: speed- and acceleration-limited joint motion.
- :mod:`.efforts`: the motor efforts (the loads on the joints, friction play, drift, noise).
- :mod:`.scene`: the scene's configuration (bed, blanket, limbs, physical parameters).
- :mod:`.contact`: contact spheres in, contacts and their wrench out.
- :mod:`.limbs`: a limb's geometry and its marker cells.
- :mod:`.world`: the world's physics step, the blanket and the markers' state.
- :mod:`.camera`: the synthetic eye-in-hand image (the gripper under a wrench).
- :mod:`.backgrounds`: the camera's procedural rooms.
- :mod:`.nuisance`: the camera's light, colour cast, occlusion and sensor noise.
- :mod:`.sensor`: the simulated VFTS-like wrench sensor (error, latency, dropped frames).
- :mod:`.plans`: a wipe plan built from the scene (a user measures one by hand).
- :mod:`.judges`: ground truth after a skill (blanket held and lifted, blanket over the manikin,
  cleaned fraction, the true contact force and a wipe's true force error), to compare with the
  skill's own verdict.

The model and its parameters: ``docs/simulation.md``.
"""

from .camera import SimCameraConfig
from .judges import (ForceWatch, TruthLog, Verdict, WipeTruth, judge, judge_clean, judge_clean_lines, judge_cover,
                     judge_grasp, judge_wipe)
from .mock import MockStretch
from .mock_config import DEFAULT_START, MockConfig
from .plans import plan_wipe
from .scene import SceneConfig
from .sensor import SimSensorConfig, SimulatedWrenchSensor
from .world import World

__all__ = ["DEFAULT_START", "ForceWatch", "MockConfig", "MockStretch", "SceneConfig", "SimCameraConfig", "SimSensorConfig",
           "SimulatedWrenchSensor", "TruthLog", "Verdict", "WipeTruth", "World", "judge", "judge_clean", "judge_clean_lines",
           "judge_cover", "judge_grasp", "judge_wipe", "plan_wipe"]
