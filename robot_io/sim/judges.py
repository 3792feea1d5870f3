"""Ground truth after a skill, from the simulated world: what a person watching would say.

A skill's own ``success`` is what its sensing can know (the trip, the aperture after closing,
the pull at the stop, the wiped path). The judges here read the simulated world instead, so a
trial can count how often a skill believed it succeeded when it did not (a false success) and
the reverse (a false failure).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .mock import MockStretch

#: What :func:`judge_clean` asks of a limb's marker by default (fraction cleaned).
MIN_CLEANED = 0.8


@dataclass(frozen=True)
class Verdict:
    """A judge's ground truth for one trial.

    Attributes:
        success: whether the task was done in the world.
        reason: ``"done"`` or what was not (e.g. ``"not_lifted"``, ``"not_covered"``).
        metrics: the world's figures behind it (e.g. ``cleaned_fraction``, ``peak_true_force_n``).
    """

    success: bool
    reason: str
    metrics: dict[str, object] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return {"success": bool(self.success), "reason": self.reason, "metrics": dict(self.metrics)}


class ForceWatch:
    """Records the largest true contact force (N, ‖F‖ of the contacts alone) over a run: attach
    with :meth:`attach` before the skill, read :attr:`peak_n` after."""

    def __init__(self) -> None:
        self.peak_n = 0.0

    def attach(self, robot: MockStretch) -> "ForceWatch":
        """Observe ``robot`` from now on (every physics step); returns self."""
        robot.add_observer(self._observe)
        return self

    def _observe(self, robot: MockStretch) -> None:
        w = robot.contact_wrench()
        f = math.sqrt(float(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]))
        if f > self.peak_n:
            self.peak_n = f


def judge_grasp(robot: MockStretch, lift_height: float = 0.10) -> Verdict:
    """The blanket is held and was lifted by at least half of ``lift_height`` (m)."""
    state = robot.world.blanket_state()
    metrics: dict[str, object] = {"blanket_held": bool(state.grasped), "blanket_lifted_m": float(state.lifted_height)}
    if not state.grasped:
        return Verdict(False, "not_grasped", metrics)
    if state.lifted_height < 0.5 * lift_height:
        return Verdict(False, "not_lifted", metrics)
    return Verdict(True, "done", metrics)


def judge_cover(robot: MockStretch) -> Verdict:
    """The blanket was let go and lies over the manikin up to the cover line."""
    state = robot.world.blanket_state()
    covers = bool(robot.world.blanket_covers_target())
    metrics: dict[str, object] = {"blanket_held": bool(state.grasped), "edge_x_m": float(state.edge_x),
                                  "covers_target": covers}
    if state.grasped:
        return Verdict(False, "still_held", metrics)
    return Verdict(covers, "done" if covers else "not_covered", metrics)


def judge_clean(robot: MockStretch, limb: str, min_cleaned: float = MIN_CLEANED) -> Verdict:
    """At least ``min_cleaned`` of ``limb``'s marker is clean."""
    cleaned = float(robot.cleaned_fraction(limb))
    ok = cleaned >= min_cleaned
    return Verdict(ok, "done" if ok else "not_clean", {"cleaned_fraction": cleaned})


def judge(task: str, robot: MockStretch, watch: ForceWatch | None = None) -> Verdict:
    """The judge of ``task`` (``"grasp"``, ``"cover"`` or a limb's name), with the watch's peak
    true force added to its metrics when one is given."""
    if task == "grasp":
        v = judge_grasp(robot)
    elif task == "cover":
        v = judge_cover(robot)
    else:
        v = judge_clean(robot, task)
    if watch is not None:
        v.metrics["peak_true_force_n"] = watch.peak_n
    return v
