"""The fake stretch_body (tests/fake_stretch_body) for the tests: the ``fake`` fixture that makes
it importable as ``stretch_body`` with a fleet directory, and helpers that start a fake robot
and wrap it in a :class:`~robot_io.stretch.StretchBodyDriver` on the simulated clock.

Import the fixture into a test module (``from fake_stretch import fake``) to use it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from robot_io.sim import MockStretch
from robot_io.stretch import StretchBodyDriver

FAKE = Path(__file__).parent / "fake_stretch_body"


def _purge_stretch_body() -> None:
    for name in [m for m in sys.modules if m == "stretch_body" or m.startswith("stretch_body.")]:
        del sys.modules[name]


@pytest.fixture
def fake(tmp_path, monkeypatch):
    """The fake stretch_body importable as ``stretch_body`` (ahead of a real one), with a fleet
    directory holding both parameter files; yields its test-only controls (``_fake``)."""
    fleet = tmp_path / "stretch_user" / "stretch-se3-0000"
    fleet.mkdir(parents=True)
    for name in ("stretch_configuration_params.yaml", "stretch_user_params.yaml"):
        (fleet / name).write_text("robot: {}\n")
    monkeypatch.setenv("HELLO_FLEET_PATH", str(fleet.parent))
    monkeypatch.setenv("HELLO_FLEET_ID", fleet.name)
    monkeypatch.syspath_prepend(str(FAKE))
    _purge_stretch_body()
    import stretch_body._fake as controls

    controls.reset()
    yield controls
    controls.reset()
    _purge_stretch_body()


class SimClock:
    """The fake robot's simulated time as the driver's clock (a real robot uses time.monotonic)."""

    def __init__(self, sim: MockStretch) -> None:
        self.sim = sim

    def now(self) -> float:
        return self.sim.now()

    def sleep(self, seconds: float) -> None:
        self.sim.sleep(seconds)


def started_robot(controls, **settings):
    """A fake stretch_body Robot, constructed and started as a user would."""
    controls.configure(**settings)
    import stretch_body.robot

    robot = stretch_body.robot.Robot()
    assert robot.startup() is True
    return robot


def driver_around(robot, **kwargs) -> StretchBodyDriver:
    sim = robot._fake.sim
    return StretchBodyDriver(robot, clock=SimClock(sim), camera=sim.get_frame, wrench_sensor=sim.wrench_sensor,
                             **kwargs)
