"""robot_io.wrench.NewEstimates: one action per estimate."""

from __future__ import annotations

import numpy as np

from robot_io.wrench import NewEstimates, WrenchEstimate


def _est(seq: int) -> WrenchEstimate:
    return WrenchEstimate(t=seq / 30, wrench=np.zeros(6), covariance=np.eye(6), seq=seq)


def test_each_estimate_is_taken_once() -> None:
    new = NewEstimates()
    assert not new.is_new(None) and not new.take(None)
    assert new.take(_est(1)) and not new.take(_est(1)) and not new.is_new(_est(1))
    assert new.is_new(_est(2)) and new.last_seq == 1
    assert new.take(_est(2)) and new.last_seq == 2
    new.reset()
    assert new.take(_est(2))


def test_a_restarted_numbering_is_new_and_told_apart() -> None:
    new = NewEstimates()
    assert not new.went_back(_est(5)) and not new.went_back(None)  # nothing taken yet
    assert new.take(_est(5))
    assert not new.went_back(_est(5)) and not new.went_back(_est(6))
    assert new.is_new(_est(1)) and new.went_back(_est(1))  # the source restarted at 1
    assert new.take(_est(1)) and not new.went_back(_est(2))
