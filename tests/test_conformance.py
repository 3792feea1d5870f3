"""MockStretch through the driver conformance suite, and the suite catching a broken driver."""

from __future__ import annotations

import pytest

from robot_io import MockStretch
from robot_io.conformance import CHECKS, ConformanceError, check_limits_and_bad_input, run_conformance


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
