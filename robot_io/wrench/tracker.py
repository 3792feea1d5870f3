"""Telling a new estimate from one read before.

A wrench source returns its newest estimate on every ``read()``, the same one until another
arrives (same ``seq``, ``t`` and ``arrived``). A loop that acts once per estimate keeps one
:class:`NewEstimates` and asks it.
"""

from __future__ import annotations

from .estimate import WrenchEstimate


class NewEstimates:
    """Remembers the ``seq`` of the last estimate taken; an estimate is new when its ``seq`` differs.

    A source numbers its estimates in arrival order, so a different ``seq`` is a later estimate.
    A ``seq`` below the last one taken is new too: the source restarted its numbering (a reset,
    a reconnect); :meth:`went_back` tells that case, for a stage whose state belongs to the
    old run.
    """

    def __init__(self) -> None:
        self.last_seq: int | None = None

    def is_new(self, estimate: WrenchEstimate | None) -> bool:
        """Whether ``estimate`` is one not taken yet (``None``, no estimate, never is)."""
        return estimate is not None and estimate.seq != self.last_seq

    def went_back(self, estimate: WrenchEstimate | None) -> bool:
        """Whether ``estimate``'s ``seq`` is below the last one taken: its source restarted its
        numbering. False before anything was taken and for ``None``."""
        return estimate is not None and self.last_seq is not None and estimate.seq < self.last_seq

    def take(self, estimate: WrenchEstimate | None) -> bool:
        """:meth:`is_new`, and remember ``estimate`` as taken when it is."""
        if not self.is_new(estimate):
            return False
        assert estimate is not None
        self.last_seq = estimate.seq
        return True

    def reset(self) -> None:
        """Forget the last estimate: the next one read is new."""
        self.last_seq = None
