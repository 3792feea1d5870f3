"""Confirming a contact at rest (controllers/hold_still.py) on a bare clock."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.hold_still import hold_still
from robot_io import WrenchEstimate


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += seconds


def _cycle(clock: Clock, force_z: list[float]):  # type: ignore[no-untyped-def]
    """One estimate per 0.1 s cycle, captured half a cycle before it is read, vertical force from ``force_z``."""
    reads = iter(force_z)

    def cycle() -> tuple[WrenchEstimate | None, bool]:
        clock.sleep(0.1)
        t = round(clock.t, 6) - 0.05
        est = WrenchEstimate(t=t, wrench=np.array([0.0, 0.0, next(reads), 0.0, 0.0, 0.0]), seq=int(round(t * 20)), covariance=np.eye(6))
        return est, True

    return cycle


def test_it_skips_the_settle_averages_the_rest_and_confirms() -> None:
    clock = Clock()
    # captures at 0.05 ... 0.85: the settle (0.3 s) drops the first three, the rest average 4 N
    cycle = _cycle(clock, [9.0, 9.0, 9.0, 3.0, 5.0, 4.0, 4.0, 2.0, 6.0])
    held = hold_still(clock, cycle, lambda est: est.wrench, settle=0.3, duration=0.6, minimum=4.0,  # type: ignore[arg-type]
                      measure=lambda w: float(w[2]))
    assert held.count == 6 and held.measure == pytest.approx(4.0) and held.confirmed
    assert held.mean is not None and held.mean.shape == (6,)


def test_a_mean_under_the_minimum_or_no_estimate_does_not_confirm() -> None:
    clock = Clock()
    held = hold_still(clock, _cycle(clock, [1.0] * 9), lambda est: float(est.wrench[2]), settle=0.0, duration=0.85,  # type: ignore[arg-type]
                      minimum=1.5)
    assert held.count == 9 and held.measure == pytest.approx(1.0) and not held.confirmed
    clock = Clock()

    def nothing() -> tuple[WrenchEstimate | None, bool]:
        clock.sleep(0.1)
        return None, False

    held = hold_still(clock, nothing, lambda est: 0.0, settle=0.2, duration=0.3, minimum=0.0)  # type: ignore[arg-type]
    assert held.count == 0 and held.mean is None and held.measure is None and not held.confirmed


def test_the_mean_is_summed_estimate_by_estimate() -> None:
    rng = np.random.default_rng(3)
    values = [rng.normal(size=6) for _ in range(40)]
    clock = Clock()
    it = iter(values)

    def cycle() -> tuple[WrenchEstimate | None, bool]:
        clock.sleep(0.1)
        return WrenchEstimate(t=clock.t, wrench=next(it), covariance=np.eye(6)), True

    held = hold_still(clock, cycle, lambda est: est.wrench, settle=0.0, duration=3.95, minimum=0.0,  # type: ignore[arg-type]
                      measure=lambda w: float(w[2]))
    total = np.zeros(6)
    for w in values[:held.count]:
        total += w
    assert held.mean is not None and np.array_equal(held.mean, total / held.count)


@pytest.mark.parametrize("name, kwargs", [("settle", {"settle": -0.1}), ("duration", {"duration": float("inf")}),
                                          ("minimum", {"minimum": float("nan")})])
def test_bad_times_are_named(name: str, kwargs: dict[str, float]) -> None:
    args = {"settle": 0.1, "duration": 0.5, "minimum": 1.0, **kwargs}
    with pytest.raises(ValueError, match=name):
        hold_still(Clock(), lambda: (None, False), lambda est: 0.0, **args)  # type: ignore[arg-type]
