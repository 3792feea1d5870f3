"""A wrench source through one filter: :class:`FilteredSource`."""

from __future__ import annotations

from robot_io.wrench import StageChain, WrenchSource, WrenchStage, check_stage

__all__ = ["FilteredSource"]


class FilteredSource(StageChain):
    """A wrench source (the ``read()`` contract) that filters another one: the
    :class:`~robot_io.wrench.StageChain` of ``source`` and the one stage ``filter``.

    Each :meth:`read` reads ``source``; an estimate with a new ``seq`` goes through
    ``filter.update`` once; an estimate already seen returns the stored filtered value again
    (same ``t`` and ``seq``), so an old value is never passed off as new. ``age``, ``stale`` and
    ``arrived`` are always those of the newest raw estimate as just read. A ``seq`` lower than
    the last one (the source was reset) resets the filter first.

    Args:
        source: any wrench source.
        filter: a :class:`~robot_io.wrench.WrenchStage`, e.g. a
            :class:`~estimator.deployment.filtering.WrenchKalmanFilter`.
    """

    def __init__(self, source: WrenchSource, filter: WrenchStage) -> None:  # noqa: A002
        super().__init__(source, [check_stage(filter, "filter")])

    @property
    def filter(self) -> WrenchStage:
        """The filter stage."""
        return self.stages[0]
