"""The fixed-rate control tick (controllers/tick.py): both overrun policies, on a bare clock."""

from __future__ import annotations

import pytest

from bare_clock import Clock
from controllers.tick import ControlTick, Overrun


def test_on_time_cycles_sleep_to_each_tick() -> None:
    for overrun in Overrun:
        clock = Clock()
        tick = ControlTick(clock, 0.1, overrun=overrun)  # type: ignore[arg-type]
        for _ in range(3):
            clock.t += 0.02  # the cycle's work
            tick.wait()
        assert clock.t == pytest.approx(0.3) and clock.sleeps == pytest.approx([0.08, 0.08, 0.08])


def test_catch_up_keeps_the_schedule_after_an_overrun() -> None:
    clock = Clock()
    tick = ControlTick(clock, 0.1, overrun=Overrun.CATCH_UP, min_sleep=1e-9)  # type: ignore[arg-type]
    clock.t += 0.25  # a cycle 2.5 periods long
    tick.wait()  # tick 0.1: late, no sleep
    tick.wait()  # tick 0.2: late, no sleep
    assert clock.sleeps == [] and tick.last == pytest.approx(0.2)
    tick.wait()  # tick 0.3: back on the schedule
    assert clock.t == pytest.approx(0.3) and clock.sleeps == pytest.approx([0.05])


def test_skip_restarts_the_schedule_after_an_overrun() -> None:
    clock = Clock()
    tick = ControlTick(clock, 0.1, overrun=Overrun.SKIP)  # type: ignore[arg-type]
    clock.t += 0.25
    tick.wait()  # late: the schedule restarts at 0.25
    assert clock.sleeps == [] and tick.last == pytest.approx(0.25)
    tick.wait()
    assert clock.t == pytest.approx(0.35) and clock.sleeps == pytest.approx([0.1])


def test_a_wait_within_min_sleep_is_no_time_left() -> None:
    clock = Clock()
    tick = ControlTick(clock, 0.1, overrun=Overrun.CATCH_UP, min_sleep=1e-9, start=-0.1 + 5e-10)  # type: ignore[arg-type]
    tick.wait()
    assert clock.sleeps == []


def test_restart_and_start() -> None:
    clock = Clock()
    tick = ControlTick(clock, 0.1, overrun=Overrun.SKIP, start=1.0)  # type: ignore[arg-type]
    assert tick.last == 1.0
    clock.t = 3.0
    tick.restart()
    tick.wait()
    assert clock.t == pytest.approx(3.1)


@pytest.mark.parametrize("kwargs, match", [({"period": 0.0}, "period"), ({"period": float("nan")}, "period"),
                                           ({"min_sleep": -1.0}, "min_sleep"), ({"overrun": "skip"}, "Overrun")])
def test_bad_arguments_are_named(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {"period": 0.1, "overrun": Overrun.SKIP, **kwargs}
    period = args.pop("period")
    with pytest.raises((ValueError, TypeError), match=match):
        ControlTick(Clock(), period, **args)  # type: ignore[arg-type]
