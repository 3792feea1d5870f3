"""The simulation's side of a trial: what a person or a camera would do and see around the
robot. The skills never import it; the trial harness (:mod:`skills.trials`) and the benchmarks
do.

- :mod:`.plans`: a wipe plan built from the simulated scene (a user measures one by hand).
- :mod:`.judges`: ground truth after a skill (blanket held and lifted, blanket over the manikin,
  cleaned fraction, the true contact force), to compare with the skill's own verdict.
"""

from .judges import ForceWatch, Verdict, judge, judge_clean, judge_cover, judge_grasp
from .plans import plan_wipe

__all__ = ["ForceWatch", "Verdict", "judge", "judge_clean", "judge_cover", "judge_grasp", "plan_wipe"]
