"""A scripted operator for recording (``vfts-record --operator press``): presses the gripper onto
the surface below it and lifts it off again, watching the reference F/T sensor the way an
operator watches the ATI's reading, so a session holds contact and free-air samples. It uses the
driver interface only, so it runs on the simulated and the real Stretch; it lifts off on a
missing, stale or invalid reading and after ``max_press`` of travel below the presses' height."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

from robot_io import RobotStatus, StretchDriver, WrenchEstimate


@dataclass(frozen=True)
class PressConfig(ConfigBase):
    """How the scripted operator presses.

    Attributes:
        press_force: lift off once the reference force exceeds this (N, > 0).
        down_speed: lowering speed (m/s, > 0); up at twice it.
        drop: the height the presses start from, below the lift's start (m, >= 0). The
            default 0.10 m is a simulator figure: on the simulated Stretch's default start the
            fingertips hang about 12 cm over the blanket, so each press starts about 2 cm above
            it; on a real robot set it from the start's height over the surface.
        hold: time the press is held before lifting off (s, >= 0).
        max_press: the deepest a press goes below the presses' height (m, > 0): a surface farther
            down, or a sensor that reads nothing, ends the press there.
    """

    press_force: float = 8.0
    down_speed: float = 0.02
    drop: float = 0.10
    hold: float = 1.0
    max_press: float = 0.05

    def __post_init__(self) -> None:
        check_fields(self)
        check_number("PressConfig.press_force", self.press_force, positive=True)
        check_number("PressConfig.down_speed", self.down_speed, positive=True)
        check_number("PressConfig.drop", self.drop, nonneg=True)
        check_number("PressConfig.hold", self.hold, nonneg=True)
        check_number("PressConfig.max_press", self.max_press, positive=True)


class PressCycle:
    """Call :meth:`step` once per recorded sample: it brings the wrist to its pose at
    construction and the lift to the presses' height (``drop`` below its start), lowers it until the reference force passes ``press_force``,
    holds it there ``hold`` s, returns it to the presses' height, and again."""

    def __init__(self, robot: StretchDriver, config: PressConfig | None = None) -> None:
        self.robot = robot
        self.config = config or PressConfig()
        status = robot.get_status()
        self.top = status.position("lift") - self.config.drop
        #: the wrist pose the presses are made in: the robot's at construction (a recorder levels
        #: the wrist for its bias; the operator then returns to this pose)
        self.pose = {j: status.position(j) for j in ("wrist_yaw", "wrist_pitch", "wrist_roll")}
        self.down = False
        self.held_since: float | None = None
        self.presses = 0

    def lift_off(self, timeout: float = 15.0) -> None:
        """Return the lift to its start height and wait until it is there (before a bias)."""
        self.down, self.held_since = False, None
        self.robot.move_to("lift", self.top, speed=2 * self.config.down_speed)
        self.robot.wait_until_stopped(timeout=timeout)

    def step(self, status: RobotStatus, label: WrenchEstimate | None) -> None:
        """Command the next motion from the status and the newest reference reading."""
        cfg, robot = self.config, self.robot
        usable = label is not None and not label.stale and label.invalid is None
        force = float(np.linalg.norm(label.force)) if usable else 0.0  # type: ignore[union-attr]
        now = robot.now()
        too_deep = status.position("lift") < self.top - cfg.max_press
        if self.down and (not usable or too_deep):  # fail safe: no trusted reading, or nothing there
            self.down, self.held_since = False, None
            robot.move_to("lift", self.top, speed=2 * cfg.down_speed)
        elif self.down and self.held_since is None and force > cfg.press_force:
            robot.set_velocity("lift", 0.0)
            self.held_since = now
        elif self.down and self.held_since is not None and now - self.held_since >= cfg.hold:
            self.down, self.held_since = False, None
            self.presses += 1
            robot.move_to("lift", self.top, speed=2 * cfg.down_speed)
        elif not self.down and not status.is_moving() and usable:
            off_pose = [j for j, v in self.pose.items() if abs(status.position(j) - v) > 1e-3]
            if off_pose or abs(status.position("lift") - self.top) > 1e-3:
                for j in off_pose:
                    robot.move_to(j, self.pose[j])
                robot.move_to("lift", self.top, speed=2 * cfg.down_speed)
            else:
                self.down = True
                robot.set_velocity("lift", -cfg.down_speed)


__all__ = ["PressConfig", "PressCycle"]
