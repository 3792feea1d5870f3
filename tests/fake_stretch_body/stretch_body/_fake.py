"""Test-only controls of the fake stretch_body (not part of the real package).

``configure(...)`` sets what the next ``stretch_body.robot.Robot()`` simulates (model, tool,
whether startup fails or calls ``sys.exit``, the MockStretch's arguments); ``reset()`` goes back
to the defaults. Each Robot owns one :class:`Backend`: the MockStretch standing in for the
hardware, and the faults a test can inject (a status thread that stalls, a lost USB link).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import Any

from robot_io.sim import MockConfig, MockStretch

#: Per model (stretch_body 0.7.31's robot_params_SE3/RE2V0/RE1V0): model name, default tool, the
#: steppers' ``gains.iMax_pos`` (A; ``iMax_neg`` is its negative), the lift's ``i_feedforward`` (A)
#: and the gripper servo's ``range_t``/``zero_t`` (ticks; its pct range follows from them).
MODELS: dict[str, dict[str, Any]] = {
    "SE3": {"model_name": "SE3", "tool": "eoa_wrist_dw3_tool_sg3", "lift_i_ff": 1.2,
            "i_max": {"lift": 4.4, "arm": 4.4, "wheel": 4.4}, "gripper_range_t": (0, 9102), "gripper_zero_t": 3279},
    "RE2": {"model_name": "RE2V0", "tool": "tool_stretch_dex_wrist", "lift_i_ff": 1.2,
            "i_max": {"lift": 4.35, "arm": 4.35, "wheel": 4.35}, "gripper_range_t": (0, 8022), "gripper_zero_t": 5212},
    "RE1": {"model_name": "RE1V0", "tool": "tool_stretch_dex_wrist", "lift_i_ff": 0.54,
            "i_max": {"lift": 3.2, "arm": 3.2, "wheel": 2.8}, "gripper_range_t": (0, 8022), "gripper_zero_t": 5212},
}
#: After a run-stop reset: the steppers' status clears ``runstop_on`` at their next pull (25 Hz
#: thread), the servos' ``was_runstopped`` at the next sentry step (SystemMonitorThread, downrated).
STEPPER_RELEASE_S = 0.04
SENTRY_RELEASE_S = 0.2
#: Tools and the end-of-arm joints each one has (stretch_body's ``supported_eoa``).
TOOL_JOINTS: dict[str, list[str]] = {
    "tool_stretch_gripper": ["stretch_gripper", "wrist_yaw"],
    "tool_stretch_dex_wrist": ["wrist_pitch", "wrist_roll", "wrist_yaw", "stretch_gripper"],
    "eoa_wrist_dw3_tool_sg3": ["wrist_pitch", "wrist_roll", "wrist_yaw", "stretch_gripper"],
}


@dataclass
class FakeSettings:
    """What the next Robot() simulates."""

    model: str = "SE3"
    tool: str | None = None
    startup_result: bool = True
    startup_exit: bool = False
    import_exit: bool = False
    homed: bool = True
    mock_kwargs: dict[str, Any] = field(default_factory=lambda: {"seed": 0, "lift": 0.95})
    mock: MockStretch | None = None  # use this very MockStretch (e.g. a trial's prepared robot)


_settings = FakeSettings()
_current: "Backend | None" = None


def current() -> "Backend":
    """The backend of the Robot being built (its devices take it from here)."""
    if _current is None:
        raise RuntimeError("fake stretch_body: build devices through stretch_body.robot.Robot()")
    return _current


def configure(**kwargs: Any) -> FakeSettings:
    """Change the settings of the next Robot() (fields of :class:`FakeSettings`)."""
    for k, v in kwargs.items():
        if not hasattr(_settings, k):
            raise TypeError(f"unknown fake setting {k!r}")
        setattr(_settings, k, v)
    return _settings


def settings() -> FakeSettings:
    return _settings


def reset() -> None:
    global _settings, _current
    _settings = FakeSettings()
    _current = None
_current: "Backend | None" = None


def current() -> "Backend":
    """The backend of the Robot being built (its devices take it from here)."""
    if _current is None:
        raise RuntimeError("fake stretch_body: build devices through stretch_body.robot.Robot()")
    return _current


class Backend:
    """The simulated hardware behind one Robot."""

    def __init__(self, s: FakeSettings) -> None:
        self.model = MODELS[s.model]
        self.tool = s.tool or self.model["tool"]
        if s.mock is not None:
            self.sim = s.mock
        else:
            kwargs = dict(s.mock_kwargs)
            kwargs.setdefault("config", MockConfig(model=s.model))
            self.sim = MockStretch(**kwargs)
        self.runstop = False
        self.reset_at = -1.0  # sim time of the last run-stop reset
        self.stalled = False  # the status thread stopped: timestamps freeze
        self.disconnected: BaseException | None = None  # get_status raises this
        self.stamp = 0.0
        self.started = False

    def timestamp(self) -> float:
        """The ``timestamp_pc`` of a status pulled now (frozen once stalled)."""
        if not self.stalled:
            self.stamp = self.sim.now()
        return self.stamp

    def stepper_runstopped(self) -> bool:
        """A stepper's ``runstop_on``: the pimu's line, held until the next status after a reset."""
        return self.runstop or self.sim.now() < self.reset_at + STEPPER_RELEASE_S

    def servo_runstopped(self) -> bool:
        """A servo's ``was_runstopped`` (DynamixelHelloXL430.step_sentry follows the pimu late)."""
        return self.runstop or self.sim.now() < self.reset_at + SENTRY_RELEASE_S

    # test hooks
    def stall_status(self) -> None:
        self.stamp = self.sim.now()  # the last pull the status thread made
        self.stalled = True

    def disconnect(self, exc: BaseException | None = None) -> None:
        self.disconnected = exc or OSError(5, "Input/output error: /dev/hello-motor-lift")


def deprecated_contact_exit(device: str) -> None:
    """stretch_body's answer to a deprecated ``*_N`` contact argument: print and exit."""
    print(f"{device}: Robot is using out-of-date contact parameters")
    print("Please run tool RE1_migrate_contacts.py before continuing.")
    sys.exit(1)
