"""One recorded synthetic session (:class:`Session`): a simulated Stretch, its clock, and the
writer of every camera frame with its true wrench and robot state.

Data collection uses the true force to keep every sample under ``max_force`` (as the operator
watched the ATI's readings): the episodes' targets stay 8 N below it, and whenever the true
force passes 6 N below it (the session's ``guard``) the robot stops, raises the lift 4 cm and
the episode is abandoned (:class:`TooHard`).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from robot_io.sim import MockStretch
from robot_io.specs import CAMERA_RATE_HZ

from estimator.data.layout import state_record, write_sample
from estimator.synthetic.report import SplitReport

__all__ = ["PERIOD", "Session", "TooHard"]

#: The time between camera frames (s): a session writes every frame of the simulated camera.
PERIOD = 1 / CAMERA_RATE_HZ


class TooHard(Exception):
    """The true force passed the guard: the session has backed off, and the episode is abandoned."""


class Session:
    """One recorded session: a simulated Stretch, a clock offset, and the writer."""

    def __init__(self, out: Path, robot: MockStretch, t0: float, seconds: float, max_force: float,
                 jpeg_quality: int, report: SplitReport, tick: Callable[[], None] | None) -> None:
        self.out, self.robot, self.t0, self.end = out, robot, t0, robot.now() + seconds
        self.max_force = max_force
        self.report = report
        self.tick = tick
        self.samples = 0
        self.jpeg = int(jpeg_quality)
        self.last_index = -1
        # stop a motion this far below the limit: braking (a few mm) adds a few newtons
        self.guard = max_force - 6.0
        #: camera looks shown in turn over equal spans of the session (SynthConfig.rooms_per_session)
        self.rooms: list = []
        self._start, self._seconds = robot.now(), float(seconds)
        self._relieving = False

    @property
    def over(self) -> bool:
        """Whether the session's time is up (the robot's clock at or past its end)."""
        return self.robot.now() >= self.end

    def force(self) -> float:
        """The true force magnitude the sensor reads (N), the gripper's weight change included."""
        return float(np.linalg.norm(self.robot.true_wrench("sensor")[:3]))

    def contact_force(self) -> float:
        """The magnitude of the force from contacts alone (N): what a press target means."""
        return float(np.linalg.norm(self.robot.true_contact_wrench()[:3]))

    def step(self) -> None:
        """Advance one camera period and write the new frame with its true wrench and state."""
        robot = self.robot
        # sleep just past the next camera tick (the simulator's clock moves in physics steps)
        target = (self.last_index + 1) * PERIOD if self.last_index >= 0 else robot.now() + PERIOD
        robot.sleep(max(target - robot.now(), 0.0) + 0.006)
        if len(self.rooms) > 1:
            j = min(int(len(self.rooms) * (robot.now() - self._start) / self._seconds), len(self.rooms) - 1)
            if robot.config.camera != self.rooms[j]:
                robot.config = replace(robot.config, camera=self.rooms[j])
        frame = robot.get_frame()
        if frame.seq == self.last_index:
            return
        self.last_index = frame.seq
        wrench = robot.true_wrench("sensor")
        image = frame.image
        if self.jpeg != 95:  # write_sample uses OpenCV's default quality 95
            import cv2

            ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg])
            image = cv2.imdecode(buf, cv2.IMREAD_COLOR) if ok else image
        t_img = self.t0 + frame.t
        write_sample(self.out, t_img, image, t_img + 0.002, wrench,
                     state_record(robot.get_status(), robot.effort_constants))
        self.samples += 1
        self.report.samples += 1
        self.report.wrenches.append(np.asarray(wrench, float))
        if self.tick is not None:
            self.tick()
        if not self._relieving and float(np.linalg.norm(wrench[:3])) > self.guard:
            self._relieve()
            raise TooHard()

    def _relieve(self) -> None:
        """Stop and raise the lift 4 cm (slowly, recording), as an operator would on a hard press."""
        robot = self.robot
        self._relieving = True
        try:
            robot.stop()
            spec = robot.spec("lift")
            robot.move_to("lift", min(robot.get_status().position("lift") + 0.04, spec.upper), speed=0.05)
            end = robot.now() + 3.0
            while robot.now() < end and not self.over:
                self.step()
                if not robot.get_status().is_moving():
                    break
        finally:
            self._relieving = False

    def wait(self, seconds: float) -> None:
        """Record ``seconds`` (s, robot time) with no new command, or until the session is over."""
        end = self.robot.now() + seconds
        while self.robot.now() < end - 1e-9 and not self.over:
            self.step()

    def until_still(self, timeout: float = 8.0) -> None:
        """Record until no joint moves (or the force limit is near: then stop)."""
        end = self.robot.now() + timeout
        while not self.over and self.robot.now() < end:
            self.step()
            if self.force() > self.guard:
                self.robot.stop()
            if not self.robot.get_status().is_moving():
                return

    def press(self, target: float, speed: float) -> bool:
        """Lower the lift until the contact force reaches ``target`` (N), or the true force the
        guard; False if nothing was met."""
        robot = self.robot
        if self.contact_force() >= target or self.force() >= self.guard:
            return True
        robot.set_velocity("lift", -speed)
        start = robot.get_status().position("lift")
        while not self.over:
            self.step()
            if self.contact_force() >= target or self.force() >= self.guard:
                robot.stop()
                self.until_still(2.0)
                return True
            if start - robot.get_status().position("lift") > 0.35:
                break
        robot.stop()
        self.until_still(2.0)
        return False

    def guarded(self, joint: str, delta: float, speed: float) -> None:
        """Move ``joint`` by ``delta`` in contact, stopping before the force limit."""
        robot = self.robot
        spec = robot.spec(joint)
        target = min(max(robot.get_status().position(joint) + delta, spec.lower), spec.upper)
        speed = min(speed, spec.max_speed)
        robot.move_to(joint, target, speed=speed)
        self.until_still(max(4.0, abs(delta) / speed + 2.0))

    def slide(self, joint: str, delta: float, speed: float, force: float) -> None:
        """Move ``joint`` by ``delta`` at ``speed`` while the lift holds the contact force near
        ``force`` (N), as the wiping controller follows a limb's curvature."""
        robot = self.robot
        spec = robot.spec(joint)
        target = min(max(robot.get_status().position(joint) + delta, spec.lower), spec.upper)
        speed = min(speed, spec.max_speed)
        robot.move_to(joint, target, speed=speed)
        end = robot.now() + abs(delta) / speed + 2.0
        while not self.over and robot.now() < end:
            self.step()
            contact = self.contact_force()
            if contact > force + 6.0:  # caught on something: stop and let the next stroke go
                break
            robot.set_velocity("lift", float(np.clip(-0.006 * (force - contact), -0.04, 0.04)))
            if abs(robot.get_status().position(joint) - target) < 1e-3:
                break
        robot.stop()
        self.until_still(1.0)

    def lift_to(self, height: float) -> None:
        """Move the lift to ``height`` (m, clipped to its limits) at 0.1 m/s and record until no joint
        moves."""
        spec = self.robot.spec("lift")
        self.robot.move_to("lift", min(max(height, spec.lower), spec.upper), speed=0.1)
        self.until_still(8.0)
