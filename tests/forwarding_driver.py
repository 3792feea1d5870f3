"""A driver that is not the simulated Stretch's class: it forwards every call to a MockStretch
through its public API only, as the stretch_body adapter forwards to a real robot. A skill run
on it must do exactly what it does on the MockStretch itself."""

from __future__ import annotations

from robot_io import CameraFrame, MockStretch, RobotStatus, StretchDriver


class ForwardingDriver(StretchDriver):
    """Forwards to ``inner`` (public methods only); shares its kinematics."""

    def __init__(self, inner: MockStretch) -> None:
        self.inner = inner
        self.joint_specs = inner.joint_specs
        self.model_name = inner.model_name
        self._kinematics = inner.kinematics

    def _get_status(self) -> RobotStatus:
        return self.inner.get_status()

    def _move_to(self, joint: str, position: float, speed: float, accel: float) -> None:
        self.inner.move_to(joint, position, speed, accel)

    def _set_velocity(self, joint: str, velocity: float, accel: float) -> None:
        self.inner.set_velocity(joint, velocity, accel)

    def _stop(self) -> None:
        self.inner.stop()

    def now(self) -> float:
        return self.inner.now()

    def _sleep(self, seconds: float) -> None:
        self.inner.sleep(seconds)

    def get_frame(self) -> CameraFrame:
        return self.inner.get_frame()

    @property
    def runstopped(self) -> bool:
        return self.inner.runstopped

    def runstop(self) -> None:
        self.inner.runstop()

    def reset_runstop(self) -> None:
        self.inner.reset_runstop()

    @property
    def wrench_sensor(self):  # type: ignore[no-untyped-def]
        return self.inner.wrench_sensor
