"""The paper's behaviours over any :class:`robot_io.StretchDriver`, and their results.

- :func:`grasp_blanket`: descend onto a blanket's edge until the vertical force exceeds a
  threshold (paper: 3 N), grasp and lift; its settings are a :class:`GraspConfig`.
- :func:`cover_manikin`: with the blanket's corner in the gripper, drive toward the head of the
  bed until the pull exceeds a threshold over the blanket's sliding drag (paper: 2.5 N),
  lower and release; its settings are a :class:`CoverConfig`.
- :func:`clean_limb`: lower a cloth onto a limb until the force exceeds the contact force
  (paper: 5 N) and wipe along it with the paper's law, line by line, as a
  :class:`WipePlan` lays them out (measured by hand: :meth:`WipePlan.across`,
  :func:`plan_from_pose`; in simulation :func:`robot_io.sim.plan_wipe`), tuned by one
  :class:`CleaningConfig`.
- :func:`cleaned_fraction`: the paper's colour-filter measure of cleaned marker area.

Each skill returns a JSON-serializable :class:`SkillResult` and fails safe: on a failed
estimate (none, lost, stale, invalid, frozen, contradicted by the motor efforts), a force over
the limit, a driver error, the run-stop or no contact within its travel bound, the robot is
stopped, a gripper that may be pressing is backed off, ``success`` is False and ``reason``
says which (:class:`SkillReason` for the skill's own, :class:`controllers.StopReason` for the
monitor's). Bad arguments raise
``ValueError``/``TypeError`` naming the value before the robot moves, in every skill. A
skill's ``success`` is what the robot's own sensing can know, the same code on every driver;
in simulation :mod:`robot_io.sim.judges` says what really happened.
:mod:`skills.harness.fault_trials` injects faults and measures how a skill stops.
"""

from .blanket import cover_manikin, grasp_blanket
from .blanket_config import CoverConfig, GraspConfig
from .limb import clean_limb, plan_from_pose
from .limb_config import CleaningConfig
from .marker import MarkerColour, cleaned_fraction, marker_mask
from .reasons import SkillReason
from .result import SkillResult, TracePoint
from .wipe_plan import WipeLine, WipePlan

__all__ = [
    "CleaningConfig",
    "CoverConfig",
    "GraspConfig",
    "MarkerColour",
    "SkillReason",
    "SkillResult",
    "TracePoint",
    "WipeLine",
    "WipePlan",
    "clean_limb",
    "cleaned_fraction",
    "cover_manikin",
    "grasp_blanket",
    "marker_mask",
    "plan_from_pose",
]
