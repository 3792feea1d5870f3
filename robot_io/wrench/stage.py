"""The filter-stage interface of the estimate pipeline, and the chain that runs stages on a source.

Every step between a wrench source and what judges its estimates (tare, gravity compensation,
the frame change, the Kalman filter, a low-pass) is a :class:`WrenchStage`: ``update(estimate)``
takes one estimate and returns what the next stage, or the consumer, sees; ``reset()`` forgets
what earlier estimates built up. This is the shape of ros2_control's ``control_toolbox`` filter
chain, so a pipeline is an ordered list of small stages rather than one class per combination.

:class:`StageChain` is the wrench source made of a source and its stages: each NEW estimate
(:class:`~robot_io.wrench.NewEstimates`) runs through the stages once, and a re-read returns the
stored result again, so a stateful stage never takes the same measurement twice and an old value
is never passed off as new.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Protocol, Sequence, runtime_checkable

from .estimate import WrenchEstimate, WrenchSource
from .tracker import NewEstimates


@runtime_checkable
class WrenchStage(Protocol):
    """One stage of the estimate pipeline."""

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        """Take in ``estimate``; return the estimate the next stage sees (same ``t`` and ``seq``)."""
        ...

    def reset(self) -> None:
        """Forget the state earlier estimates built up (a stateless stage has none)."""
        ...


def check_stage(stage: object, name: str = "stage") -> WrenchStage:
    """``stage`` when it has ``update(estimate)`` and ``reset()``; TypeError naming ``name`` else."""
    for method in ("update", "reset"):
        if not callable(getattr(stage, method, None)):
            raise TypeError(f"{name} must have update(estimate) and reset() methods; "
                            f"a {type(stage).__name__} has no {method}()")
    return stage  # type: ignore[return-value]


def run_stages(stages: Sequence[WrenchStage], estimate: WrenchEstimate) -> WrenchEstimate:
    """``estimate`` through ``stages`` in order."""
    for stage in stages:
        estimate = stage.update(estimate)
    return estimate


class StageChain:
    """A wrench source (the ``read()`` contract): ``source``'s estimates through ``stages``.

    Each :meth:`read` reads ``source``. An estimate not taken yet runs through the stages once
    and the result is kept; one read before returns the kept result again (same ``t`` and
    ``seq``). ``age``, ``stale`` and ``arrived`` are always those of the estimate just read, so
    a stalled source shows as stale through the chain. A ``seq`` below the last one (the
    source restarted its numbering) resets every stage first: their state belongs to the old run.

    Args:
        source: any wrench source.
        stages: the stages, in the order an estimate passes them (at least one).
    """

    def __init__(self, source: WrenchSource, stages: Sequence[WrenchStage]) -> None:
        if not callable(getattr(source, "read", None)):
            raise TypeError(f"source must have a read() method, got {type(source).__name__}")
        stages = tuple(stages)
        if not stages:
            raise ValueError("a StageChain needs at least one stage")
        for i, stage in enumerate(stages):
            check_stage(stage, f"stage {i}")
        self.source = source
        self.stages: tuple[WrenchStage, ...] = stages
        self._new = NewEstimates()
        self._last: WrenchEstimate | None = None

    def reset(self) -> None:
        """Reset every stage and forget the last estimate."""
        for stage in self.stages:
            stage.reset()
        self._new.reset()
        self._last = None

    def read(self) -> WrenchEstimate | None:
        """The newest estimate through the stages, with its own age and staleness; None before
        the first."""
        raw = self.source.read()
        if raw is None:
            return None
        if self._new.is_new(raw):
            if self._new.went_back(raw):
                for stage in self.stages:
                    stage.reset()
            self._last = run_stages(self.stages, raw)
            self._new.take(raw)
        return replace(self._last, age=raw.age, stale=raw.stale, arrived=raw.arrived)  # type: ignore[type-var]


__all__ = ["StageChain", "WrenchStage", "check_stage", "run_stages"]
