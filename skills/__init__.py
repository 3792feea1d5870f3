"""The paper's behaviours over any :class:`robot_io.StretchDriver`, and their results.

- :func:`grasp_blanket`: descend onto a blanket's edge until the vertical force exceeds a
  threshold (paper: 3 N), grasp and lift.
- :func:`cover_manikin`: with the blanket's corner in the gripper, drive toward the head of the
  bed until the pull exceeds a threshold over the blanket's sliding drag (paper: 2.5 N),
  lower and release.
- :func:`clean_limb`: lower a cloth onto a limb until the force exceeds the contact force
  (paper: 5 N) and wipe along it with the paper's law, line by line across the marker.
- :func:`cleaned_fraction`: the paper's colour-filter measure of cleaned marker area.

Each skill returns a JSON-serializable :class:`SkillResult` and fails safe: on a failed
estimate (none, lost, stale, invalid, frozen, contradicted by the motor efforts), a force over
the limit, a driver error, the run-stop or no contact within its travel bound, the robot is
stopped, a gripper that may be pressing is backed off, ``success`` is False and ``reason``
says which (:class:`controllers.StopReason` for the monitor's reasons). Bad arguments raise
``ValueError``/``TypeError`` naming the value before the robot moves, in every skill.
:mod:`skills.fault_trials` injects faults and measures how a skill stops.
"""

from .blanket import cover_manikin, grasp_blanket
from .limb import clean_limb
from .marker import MarkerColour, cleaned_fraction, marker_mask
from .result import SkillResult, TracePoint

__all__ = [
    "MarkerColour",
    "SkillResult",
    "TracePoint",
    "clean_limb",
    "cleaned_fraction",
    "cover_manikin",
    "grasp_blanket",
    "marker_mask",
]
