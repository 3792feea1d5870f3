"""A driver that forwards every call to another driver through its public API: the base of
drivers that add something around a robot (recording its commands, injecting faults:
:class:`skills.harness.faults.FaultyDriver`), and the proof that the skills run the same on any
driver class (the tests run each skill on one around the simulated Stretch)."""

from __future__ import annotations

from .driver import CameraFrame, StretchDriver
from .types import RobotStatus
from .wrench import WrenchSource


class ForwardingDriver(StretchDriver):
    """Forwards to ``inner`` (its public methods only); shares its joint specs and kinematics.
    Subclasses override a hook (``_get_status``, ``_move_to``, ``_set_velocity``, ``_stop``,
    ``_sleep``) to add to it."""

    def __init__(self, inner: StretchDriver) -> None:
        self.inner = inner
        self.joint_specs = inner.joint_specs
        self.model_name = inner.model_name
        self._kinematics = inner.kinematics

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.inner!r})"

    def _get_status(self) -> RobotStatus:
        return self.inner.get_status()

    def _move_to(self, joint: str, position: float, speed: float, accel: float) -> None:
        self.inner.move_to(joint, position, speed, accel)

    def _set_velocity(self, joint: str, velocity: float, accel: float) -> None:
        self.inner.set_velocity(joint, velocity, accel)

    def _stop(self) -> None:
        self.inner.stop()

    def now(self) -> float:
        """The inner driver's clock (s)."""
        return self.inner.now()

    def _sleep(self, seconds: float) -> None:
        self.inner.sleep(seconds)

    def get_frame(self) -> CameraFrame:
        """The inner driver's newest eye-in-hand image."""
        return self.inner.get_frame()

    @property
    def runstopped(self) -> bool:
        """Whether the inner driver's run-stop is engaged."""
        return self.inner.runstopped

    def runstop(self) -> None:
        """Engage the inner driver's run-stop."""
        self.inner.runstop()

    def reset_runstop(self) -> None:
        """Release the inner driver's run-stop."""
        self.inner.reset_runstop()

    @property
    def wrench_sensor(self) -> WrenchSource | None:
        """The inner driver's wrench source (None when it has none)."""
        return self.inner.wrench_sensor
