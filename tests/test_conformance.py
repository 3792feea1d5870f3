"""MockStretch through the driver conformance suite, and the suite catching a broken driver."""

from __future__ import annotations

import pytest

from robot_io.sim import MockStretch
from conformance import CHECKS, ConformanceError, check_limits_and_bad_input, run_conformance


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
def test_mock_stretch_conforms(check) -> None:
    with MockStretch(seed=0, lift=0.95) as robot:
        check(robot)


def test_run_conformance_reports_every_check() -> None:
    results = run_conformance(lambda: MockStretch(seed=1, lift=0.95))
    assert [r.name for r in results] == [c.__name__ for c in CHECKS]
    assert all(r.passed for r in results), [r for r in results if not r.passed]


class _NoLimitsStretch(MockStretch):
    """A driver that forgets to check limits: the suite must catch it."""

    def move_to(self, joint, position, speed=None):  # type: ignore[override]
        spec = self.spec(joint)
        self._move_to(joint, float(position), speed or spec.default_speed, spec.default_accel)


def test_suite_catches_a_driver_without_limit_checks() -> None:
    with pytest.raises(ConformanceError, match="expected JointLimitError, nothing was raised"):
        check_limits_and_bad_input(_NoLimitsStretch(seed=0, lift=0.95))


def _forwarding():
    from robot_io.forwarding import ForwardingDriver

    return ForwardingDriver(MockStretch(seed=0, lift=0.95))


def _faulty():
    from skills.harness.faults import FaultyDriver

    return FaultyDriver(MockStretch(seed=0, lift=0.95), "driver_error", at=1e9)  # a fault that never comes


@pytest.mark.parametrize("make", [_forwarding, _faulty], ids=["forwarding", "faulty"])
@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
def test_the_forwarding_and_faulty_drivers_conform(make, check) -> None:
    with make() as robot:
        check(robot)


def test_a_closed_driver_refuses_every_command_by_name() -> None:
    """After close() (or its with-block) a skill must not run on a driver: every command raises
    DriverClosedError (a DriverError) naming itself; a driver class that defines a command or
    close() itself is covered too."""
    from robot_io import DriverClosedError, DriverError

    with MockStretch(seed=0) as robot:
        robot.move_to("lift", 0.6)
    assert robot.closed
    with pytest.raises(DriverClosedError, match=r"^move_to: this MockStretch is closed") as info:
        robot.move_to("lift", 0.7)
    assert isinstance(info.value, DriverError)
    with pytest.raises(DriverClosedError, match="^get_status: "):
        robot.get_status()
    # a subclass's own move_to (the broken driver above) is refused too
    broken = _NoLimitsStretch(seed=0, lift=0.95)
    broken.close()
    with pytest.raises(DriverClosedError, match="^move_to: this _NoLimitsStretch is closed"):
        broken.move_to("lift", 0.7)


def test_a_zero_poll_is_refused_not_spun_on_forever() -> None:
    from robot_io import InvalidCommandError

    robot = MockStretch(seed=0)
    robot.move_to("lift", robot.get_status().position("lift") + 0.1)
    with pytest.raises(InvalidCommandError, match=r"poll must be > 0 s"):
        robot.wait_until_stopped(poll=0)
    assert robot.wait_until_stopped(poll=0.05)
