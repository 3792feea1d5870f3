"""robot_io.rig.Rig: the real rig's devices opened as asked and closed together, the last opened
first, on exit and when one of them fails to open; the devices here are stand-ins that log what
is done to them (the devices themselves: test_usb_camera.py, test_netft.py, test_stretch_driver.py;
the whole rig on the fakes: test_run_on_robot.py, test_recording.py)."""

from __future__ import annotations

import subprocess
import sys

import pytest

import robot_io.netft
import robot_io.stretch
import robot_io.usb_camera
from robot_io.netft import NetFTError
from robot_io.rig import Rig
from robot_io.types import RobotConnectionError
from robot_io.usb_camera import CameraError


class Events(list):
    """What the stand-ins were asked to do, in order; :attr:`fails`: the devices whose opening raises."""

    def __init__(self) -> None:
        super().__init__()
        self.fails: set[str] = set()


@pytest.fixture
def events(monkeypatch) -> Events:
    log = Events()
    fails = log.fails

    class Camera:
        def __init__(self, config) -> None:
            self.config = config

        def start(self):
            log.append(("camera start", self.config.device))
            if "camera" in fails:
                raise CameraError(f"camera {self.config.device}: could not be opened")
            return self

        def get_frame(self):
            return "frame"

        def close(self) -> None:
            log.append("camera close")

    class Client:
        def __init__(self, config) -> None:
            self.config = config

        def start(self):
            log.append(("netft start", self.config.host))
            if "netft" in fails:
                raise NetFTError(f"cannot reach the Net F/T at {self.config.address}")
            return self

        def wait_first(self, timeout=None):
            log.append(("netft first", timeout))

        def close(self) -> None:
            log.append("netft close")

    class Driver:
        @classmethod
        def open(cls, *, camera=None, wrench_sensor=None):
            log.append(("driver open", camera() if camera else None, wrench_sensor))
            if "driver" in fails:
                raise RobotConnectionError("stretch_body's Robot.startup() failed")
            return cls()

        def __enter__(self):
            return self

        def __exit__(self, *exc) -> None:
            log.append("driver exit")  # the driver's own exit stops the robot and ends the session

    monkeypatch.setattr(robot_io.usb_camera, "UsbCamera", Camera)
    monkeypatch.setattr(robot_io.netft, "NetFTClient", Client)
    monkeypatch.setattr(robot_io.stretch, "StretchBodyDriver", Driver)
    return log


def test_the_devices_open_as_asked_and_close_last_first(events) -> None:
    with Rig() as rig:
        camera = rig.open_camera(3)
        ft = rig.open_netft(first_timeout=2.0)
        rig.callback(lambda: events.append("sensor stop"))
        driver = rig.open_driver(wrench_sensor=ft)
        assert (rig.camera, rig.netft, rig.driver) == (camera, ft, driver)
        assert events == [("camera start", 3), ("netft start", "192.168.1.1"), ("netft first", 2.0),
                          ("driver open", "frame", ft)]  # the camera's frames are the driver's
        events.clear()
    assert events == ["driver exit", "sensor stop", "netft close", "camera close"]
    rig.close()  # again: nothing more
    assert events == ["driver exit", "sensor stop", "netft close", "camera close"]


def test_without_a_camera_the_driver_has_none(events) -> None:
    with Rig() as rig:
        rig.open_netft("10.0.0.2")
        rig.open_driver()
    assert events == [("netft start", "10.0.0.2"), ("netft first", None), ("driver open", None, None),
                      "driver exit", "netft close"]


@pytest.mark.parametrize("device, error, closed", [
    ("camera", CameraError, ["camera close"]),  # a camera that fails while starting is released too
    ("netft", NetFTError, ["netft close", "camera close"]),
    ("driver", RobotConnectionError, ["netft close", "camera close"]),
])
def test_a_device_that_fails_to_open_closes_those_before_it(events, device, error, closed) -> None:
    events.fails.add(device)
    rig = Rig()
    with pytest.raises(error):
        rig.open_camera("/dev/v4l/by-id/gripper")
        rig.open_netft()
        rig.open_driver()
    assert events[-len(closed):] == closed and "driver exit" not in events
    done = len(events)
    rig.close()  # the caller's own close (a with block's exit) closes nothing twice
    assert len(events) == done


def test_importing_the_rig_imports_neither_opencv_nor_stretch_body() -> None:
    code = "import sys, robot_io.rig; print(sorted({'cv2', 'stretch_body'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
