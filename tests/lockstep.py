"""The real robot's command lines on the fakes, in lockstep with the simulated clock.

:class:`Lockstep` points what a ``--robot stretch`` command line opens at one MockStretch (the one
the fake stretch_body moves): the driver's clock is the simulation's, and each sleep of it
advances the simulation, sends one record from the fake Net F/T (:mod:`fake_netft`, if given) and,
at each of the simulated camera's 30 Hz ticks, hands the USB camera one frame (the simulated
gripper's image, BGR 640x480) through a fake capture device, returning once the client, the
camera and the live visual sensor (if one was started) have it. Nothing runs ahead of the
simulation, so a run is the same every time.

``patch(monkeypatch)`` replaces, at the names the command lines look up when they open the robot,
:class:`robot_io.stretch.driver.MonotonicClock`, :class:`robot_io.netft.NetFTClient` (to the fake
box on 127.0.0.1), :class:`robot_io.usb_camera.UsbCamera` (on the fake device, its capture times
on the simulated clock) and :class:`estimator.deployment.live.VisualWrenchSensor` (only to know it).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import replace

import cv2

import robot_io
import robot_io.netft
import robot_io.stretch.driver
import robot_io.usb_camera
from robot_io.specs import CAMERA_RATE_HZ

WAIT = 5.0  # s: the longest one lockstep record or frame may take to arrive (well under 1 ms)


def _until(done, what: str) -> None:
    deadline = time.monotonic() + WAIT
    while not done():
        assert time.monotonic() < deadline, what
        time.sleep(0.0002)


class LockstepCapture:
    """The ``cv2.VideoCapture`` methods the USB camera uses: each read returns the next frame
    given to :meth:`push` (waiting for it); 640x480 whatever it is asked."""

    def __init__(self) -> None:
        self._frames: list = []
        self._cond = threading.Condition()
        self._released = False

    def isOpened(self) -> bool:
        return not self._released

    def set(self, prop: int, value: float) -> bool:
        return True

    def get(self, prop: int) -> float:
        return {cv2.CAP_PROP_FRAME_WIDTH: 640.0, cv2.CAP_PROP_FRAME_HEIGHT: 480.0,
                cv2.CAP_PROP_FPS: CAMERA_RATE_HZ}.get(prop, 0.0)

    def read(self):
        with self._cond:
            self._cond.wait_for(lambda: self._frames or self._released)
            if self._released:
                return False, None
            return True, self._frames.pop(0)

    def release(self) -> None:
        with self._cond:
            self._released = True
            self._cond.notify_all()

    def wake(self) -> None:
        """End a read waiting for a frame (as a real device's next frame period would): the
        camera is closing."""
        self.release()

    def push(self, image) -> None:
        with self._cond:
            self._frames.append(image)
            self._cond.notify_all()


class Lockstep:
    """See the module docstring. ``server``: the fake Net F/T (None: no Net F/T is opened)."""

    def __init__(self, sim, server=None) -> None:
        self.sim, self.server = sim, server
        self.client: robot_io.netft.NetFTClient | None = None
        self.camera: robot_io.usb_camera.UsbCamera | None = None
        self.sensor = None  # the started VisualWrenchSensor
        self.capture = LockstepCapture()
        self.frames = 0  # pushed to the camera
        self._next_frame_t = -math.inf

    # ------------------------------------------------------------------ one step
    def publish(self) -> None:
        """One Net F/T record (what the box reads now), waited for until the client has it."""
        client = self.client
        assert client is not None
        before = client.stats.packets
        self.server.push(1)

        def arrived() -> bool:
            try:
                client.wait_new(0, timeout=0.001)
            except TimeoutError:
                pass
            return client.stats.packets > before

        _until(arrived, "the Net F/T record did not arrive")

    def frame(self) -> None:
        """The simulated camera's image now, to the camera and (if started) the live sensor."""
        camera = self.camera
        assert camera is not None
        self.capture.push(self.sim.get_frame().image)
        self.frames += 1
        _until(lambda: camera.frames_read >= self.frames, "the camera did not read the frame")
        sensor = self.sensor
        if sensor is not None:
            _until(lambda: sensor.frames_processed >= self.frames - sensor.first_frame + 1
                   or sensor.error is not None, "the live sensor did not process the frame")
        self._next_frame_t = (math.floor(self.sim.now() * CAMERA_RATE_HZ + 1e-9) + 1) / CAMERA_RATE_HZ

    def step(self) -> None:
        if self.client is not None:
            self.publish()
        if self.camera is not None and self.sim.now() >= self._next_frame_t - 1e-9:
            self.frame()

    # ------------------------------------------------------------------ the patches
    def patch(self, monkeypatch) -> None:
        lock = self
        real_client = robot_io.netft.NetFTClient
        real_camera = robot_io.usb_camera.UsbCamera
        import estimator.deployment.live

        real_sensor = estimator.deployment.live.VisualWrenchSensor

        class Clock:
            def now(self) -> float:
                return lock.sim.now()

            def sleep(self, seconds: float) -> None:
                lock.sim.sleep(seconds)
                lock.step()

        class Client(real_client):  # type: ignore[misc, valid-type]
            def __init__(self, config, clock=time.monotonic) -> None:
                super().__init__(replace(config, host="127.0.0.1", port=lock.server.port,
                                         http_port=lock.server.http_port), clock=lock.sim.now)
                lock.client = self

            def start(self):
                super().start()
                lock.server.wait_command(1, WAIT)
                lock.publish()
                return self

            def bias(self) -> None:  # the box has biased before the next record (as on the wire, in order)
                count = len(lock.server.commands)
                super().bias()
                lock.server.wait_command(count + 1, WAIT)

        class Camera(real_camera):  # type: ignore[misc, valid-type]
            def __init__(self, config=robot_io.usb_camera.UsbCameraConfig(), clock=time.monotonic,
                         capture_factory=robot_io.usb_camera.open_capture) -> None:
                super().__init__(config, clock=lock.sim.now, capture_factory=lambda cfg: lock.capture)
                lock.camera = self

            def start(self):
                if self.frames_read == 0 and not self.running:
                    lock.capture.push(lock.sim.get_frame().image)  # the first frame, which start waits for
                    lock.frames += 1
                return super().start()

            def close(self) -> None:
                lock.capture.wake()
                super().close()

        class Sensor(real_sensor):  # type: ignore[misc, valid-type]
            def start(self) -> None:
                self.first_frame = lock.frames  # the newest frame is its first
                super().start()
                lock.sensor = self
                _until(lambda: self.frames_processed >= 1 or self.error is not None,
                       "the live sensor did not process its first frame")

        monkeypatch.setattr(robot_io.stretch.driver, "MonotonicClock", Clock)
        if self.server is not None:
            monkeypatch.setattr(robot_io.netft, "NetFTClient", Client)
            monkeypatch.setattr(robot_io, "NetFTClient", Client)
        monkeypatch.setattr(robot_io.usb_camera, "UsbCamera", Camera)
        monkeypatch.setattr(estimator.deployment.live, "VisualWrenchSensor", Sensor)
