"""The USB camera on a fake capture device: newest frame only, BGR kept, capture times on the
given clock, a clear error after repeated failed reads, reconnect, the frame size required,
nothing left running after close; the live sensor on it; vfts-camera-check; the stable names
under /dev/v4l/by-id that the robot tools ask for."""

from __future__ import annotations

import itertools
import threading
import time
from collections import deque
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np
import pytest
import torch

from robot_io import CameraFrame
from robot_io.util.config import ConfigError
from robot_io.usb_camera import (CameraError, UsbCamera, UsbCameraConfig, missing_camera_message, parse_device,
                                 stable_camera_names)

H, W = 480, 640


def _image(index: int, size: tuple[int, int] = (W, H)) -> np.ndarray:
    """A BGR frame that carries ``index`` in its first eight pixels' blue bytes."""
    img = np.full((size[1], size[0], 3), (40, 90, 160), np.uint8)
    img[0, :8, 0] = np.frombuffer(np.int64(index).tobytes(), np.uint8)
    return img


def _index(img: np.ndarray) -> int:
    return int(np.frombuffer(img[0, :8, 0].tobytes(), np.int64)[0])


class FakeCapture:
    """The ``cv2.VideoCapture`` methods the camera uses, on a script.

    Each read takes the next script item: an image (returned), ``None`` (a failed read:
    ``(False, None)``) or an exception (raised). With the script empty, a read waits for
    :meth:`push` until :meth:`run_free` is called; from then on every read returns a new
    frame after ``period`` s, numbered 1, 2, ... (:func:`_index`), faster than anyone reads.
    ``size`` is what the device gives whatever it is asked (``(0, 0)``: it does not say).
    """

    def __init__(self, script=(), *, opened: bool = True, size: tuple[int, int] = (W, H),
                 frame_size: tuple[int, int] | None = None, period: float = 0.001, clock=None) -> None:
        self.script = deque(script)
        self.opened, self.size, self.period, self.clock = opened, size, period, clock
        self.frame_size = frame_size or (size if size != (0, 0) else (W, H))
        self.sets: dict[int, float] = {}
        self.cond = threading.Condition()
        self.free = False
        self.released = threading.Event()
        self.produced = 0  # free-running frames handed out
        self.read_end_times: list[float] = []

    # the cv2.VideoCapture interface
    def isOpened(self) -> bool:
        return self.opened and not self.released.is_set()

    def set(self, prop: int, value: float) -> bool:
        self.sets[prop] = value
        return True

    def get(self, prop: int) -> float:
        if prop == cv2.CAP_PROP_FRAME_WIDTH:
            return float(self.size[0])
        if prop == cv2.CAP_PROP_FRAME_HEIGHT:
            return float(self.size[1])
        return self.sets.get(prop, 0.0)

    def read(self):
        with self.cond:
            self.cond.wait_for(lambda: self.script or self.free or self.released.is_set())
            if self.released.is_set():
                return False, None
            if self.script:
                item = self.script.popleft()
            else:
                self.produced += 1
                item = _image(self.produced, self.frame_size)
        if self.free and self.period:
            time.sleep(self.period)
        if self.clock is not None:
            self.read_end_times.append(self.clock())
        if isinstance(item, BaseException):
            raise item
        return (False, None) if item is None else (True, item)

    def release(self) -> None:
        self.released.set()
        with self.cond:
            self.cond.notify_all()

    # test controls
    def push(self, *items) -> None:
        with self.cond:
            self.script.extend(items)
            self.cond.notify_all()

    def run_free(self) -> None:
        with self.cond:
            self.free = True
            self.cond.notify_all()


class Factory:
    """Hands out the given devices in turn, then unplugged ones (not opened) until
    :meth:`plug` adds another; counts the calls."""

    def __init__(self, *devices: FakeCapture) -> None:
        self.devices = deque(devices)
        self.calls = 0
        self.configs: list[UsbCameraConfig] = []
        self.cond = threading.Condition()

    def __call__(self, config: UsbCameraConfig) -> FakeCapture:
        with self.cond:
            self.calls += 1
            self.configs.append(config)
            self.cond.notify_all()
            return self.devices.popleft() if self.devices else FakeCapture(opened=False)

    def plug(self, device: FakeCapture) -> None:
        with self.cond:
            self.devices.append(device)

    def wait_calls(self, n: int, timeout: float = 5.0) -> None:
        with self.cond:
            assert self.cond.wait_for(lambda: self.calls >= n, timeout), f"{self.calls} opens, expected {n}"


class TickClock:
    """A monotonic clock far from time.monotonic's values: each call 1 ms later (thread-safe)."""

    def __init__(self, start: float = 1000.0) -> None:
        self._ticks = itertools.count()
        self.start = start

    def __call__(self) -> float:
        return self.start + next(self._ticks) * 1e-3


@contextmanager
def started(camera: UsbCamera, *fakes: FakeCapture) -> Iterator[UsbCamera]:
    """``camera`` started; at the end the fakes run free (a blocked read returns) and it closes."""
    camera.start()
    try:
        yield camera
    finally:
        for fake in fakes:
            fake.run_free()
        camera.close()
    assert not camera.running


def _wait_for(camera: UsbCamera, predicate, timeout: float = 5.0) -> None:
    """Wait on the camera's condition (notified on every frame and every failed read)."""
    with camera._cond:
        assert camera._cond.wait_for(predicate, timeout), "timed out"


def _config(**kw) -> UsbCameraConfig:
    return UsbCameraConfig(**{"reconnect_delay": 0.01, "first_frame_timeout": 5.0, "fps": 1000.0, **kw})


# ---------------------------------------------------------------------------------- frames
def test_get_frame_is_the_newest_frame_while_the_device_outruns_the_reader() -> None:
    fake = FakeCapture()
    fake.run_free()
    with started(UsbCamera(_config(), capture_factory=Factory(fake)), fake) as camera:
        seen = camera.wait_frame(after_seq=20)  # the device is well ahead of this reader
        for _ in range(5):
            before = fake.produced
            frame = camera.get_frame()
            after = fake.produced
            # never an old buffered frame: at least the last frame handed out before the call
            assert before - 1 <= _index(frame.image) <= after
            assert frame.seq == _index(frame.image)  # every frame read is counted, none dropped unseen
            assert frame.seq >= seen.seq
            seen = camera.wait_frame(after_seq=frame.seq + 3)
    assert frame.image.shape == (H, W, 3) and frame.image.dtype == np.uint8


def test_the_same_frame_keeps_its_seq_and_a_new_one_is_the_last_read() -> None:
    fake = FakeCapture([_image(101)])
    with started(UsbCamera(_config(), capture_factory=Factory(fake)), fake) as camera:
        first = camera.get_frame()
        again = camera.get_frame()
        assert (first.seq, again.seq) == (1, 1) and again is first  # nothing new: the same frame
        fake.push(_image(102), _image(103), _image(104))  # three frames while nobody reads
        newest = camera.wait_frame(after_seq=3)
        assert newest.seq == 4 and _index(newest.image) == 104
        assert camera.get_frame().seq == 4


def test_the_image_stays_bgr_as_opencv_gives_it() -> None:
    """CameraFrame's convention is BGR uint8 (robot_io.driver, estimator.model.preprocess): no swap."""
    img = np.zeros((H, W, 3), np.uint8)
    img[..., 0] = 200  # blue
    img[..., 2] = 10  # red
    fake = FakeCapture([img])
    with started(UsbCamera(_config(), capture_factory=Factory(fake)), fake) as camera:
        frame = camera.get_frame()
    assert isinstance(frame, CameraFrame)
    np.testing.assert_array_equal(frame.image, img)
    assert frame.image[0, 0].tolist() == [200, 0, 10]


def test_capture_times_are_on_the_given_clock_and_increase() -> None:
    clock = TickClock(start=1000.0)
    fake = FakeCapture([_image(i) for i in range(1, 6)], clock=clock)
    with started(UsbCamera(_config(), clock=clock, capture_factory=Factory(fake)), fake) as camera:
        frames = [camera.get_frame()]
        while frames[-1].seq < 5:
            frames.append(camera.wait_frame(after_seq=frames[-1].seq))
        now = clock()
    times = [f.t for f in frames]
    assert [f.seq for f in frames] == sorted({f.seq for f in frames})
    assert all(a < b for a, b in zip(times, times[1:]))
    assert 1000.0 <= times[0] and times[-1] < now  # the injected clock, not time.monotonic
    # each capture time is taken when read() returned: after the device's own stamp of that read
    for f in frames:
        assert f.t > fake.read_end_times[f.seq - 1]


def test_the_camera_asks_for_the_mode_and_one_buffer() -> None:
    fake = FakeCapture([_image(1)])
    factory = Factory(fake)
    with started(UsbCamera(UsbCameraConfig(device=3, first_frame_timeout=5.0), capture_factory=factory), fake):
        pass
    assert factory.configs[0].device == 3
    assert fake.sets[cv2.CAP_PROP_FRAME_WIDTH] == 640 and fake.sets[cv2.CAP_PROP_FRAME_HEIGHT] == 480
    assert fake.sets[cv2.CAP_PROP_FPS] == 30
    assert fake.sets[cv2.CAP_PROP_FOURCC] == cv2.VideoWriter_fourcc(*"MJPG")
    assert fake.sets[cv2.CAP_PROP_BUFFERSIZE] == 1


# ---------------------------------------------------------------------------------- failures
def test_a_few_failed_reads_keep_the_last_frame_and_go_on() -> None:
    fake = FakeCapture([_image(1), None, RuntimeError("glitch"), None])
    factory = Factory(fake)
    with started(UsbCamera(_config(max_failures=4), capture_factory=factory), fake) as camera:
        _wait_for(camera, lambda: camera.read_failures == 3)
        frame = camera.get_frame()  # fewer than max_failures: the last good frame, no error
        assert frame.seq == 1 and _index(frame.image) == 1 and not camera.failing
        fake.push(_image(2))
        frame = camera.wait_frame(after_seq=1)
        assert _index(frame.image) == 2 and frame.seq == 2
        assert camera.read_failures == 3 and camera.reconnects == 0 and factory.calls == 1


def test_repeated_failed_reads_raise_a_clear_error_then_a_replug_resumes() -> None:
    unplugged = FakeCapture([_image(1)] + [None] * 5)
    factory = Factory(unplugged)
    with started(UsbCamera(_config(device="/dev/video3", max_failures=5), capture_factory=factory),
                 unplugged) as camera:
        factory.wait_calls(3)  # the device failed and two attempts to reopen it found nothing
        assert unplugged.released.is_set() and camera.failing
        with pytest.raises(CameraError, match=r"^camera /dev/video3: 5 reads in a row failed "
                                              r"\(last: read returned no frame\); reopening it every 0.01 s") as err:
            camera.get_frame()
        assert "could not be opened" in str(err.value)  # why the reopening has not worked yet
        with pytest.raises(CameraError, match="5 reads in a row failed"):
            camera.wait_frame(after_seq=1, timeout=0.0)

        replugged = FakeCapture()
        replugged.run_free()
        factory.plug(replugged)
        frame = camera.wait_frame(after_seq=1, timeout=5.0)
        assert frame.seq >= 2 and camera.get_frame().seq >= frame.seq
        assert camera.reconnects == 1 and camera.read_failures == 5


def test_a_device_that_fails_from_the_start_is_refused_at_start() -> None:
    fake = FakeCapture([None, None, None])
    camera = UsbCamera(_config(max_failures=3), capture_factory=Factory(fake))
    with pytest.raises(CameraError, match=r"camera 0: 3 reads in a row failed \(last: read returned no frame\)"):
        camera.start()
    assert not camera.running and fake.released.is_set()


def test_no_device_is_refused_at_start() -> None:
    camera = UsbCamera(_config(device=7), capture_factory=Factory(FakeCapture(opened=False)))
    with pytest.raises(CameraError, match=r"^camera 7: could not be opened \(no such device"):
        camera.start()
    assert not camera.running


def test_another_frame_size_is_refused_naming_both_sizes() -> None:
    fake = FakeCapture(size=(1280, 720))
    camera = UsbCamera(_config(), capture_factory=Factory(fake))
    with pytest.raises(CameraError, match=r"camera 0: gives 1280x720 frames, not the 640x480 asked for"):
        camera.start()
    assert fake.released.is_set() and not camera.running


def test_frames_of_another_size_from_a_silent_device_are_failed_reads() -> None:
    """A backend that does not report the size (0x0) is caught on the frames themselves."""
    fake = FakeCapture([_image(1, (1280, 720))] * 3, size=(0, 0))
    camera = UsbCamera(_config(max_failures=3), capture_factory=Factory(fake))
    with pytest.raises(CameraError, match=r"a frame of uint8 \(720, 1280, 3\), expected uint8 \(480, 640, 3\)"):
        camera.start()


def test_a_device_with_no_first_frame_times_out_at_start() -> None:
    fake = FakeCapture()  # opens, then every read waits
    camera = UsbCamera(_config(first_frame_timeout=0.05, close_timeout=0.05), capture_factory=Factory(fake))
    with pytest.warns(RuntimeWarning, match="did not stop"):
        with pytest.raises(CameraError, match=r"camera 0: no frame within 0.05 s"):
            camera.start()
    assert camera.running  # still in the blocked read
    fake.run_free()  # the read returns, and the thread ends, releasing the device
    assert fake.released.wait(5.0)
    camera._thread.join(5.0)
    assert not camera.running


# ---------------------------------------------------------------------------------- lifecycle
def test_close_stops_the_thread_releases_the_device_and_is_final() -> None:
    fake = FakeCapture()
    fake.run_free()
    camera = UsbCamera(_config(), capture_factory=Factory(fake))
    with pytest.raises(CameraError, match="not started"):
        camera.get_frame()
    with camera:
        camera.wait_frame(after_seq=2)
        assert camera.running
        assert any(t.name == "usb-camera 0" for t in threading.enumerate())
    assert not camera.running and fake.released.is_set()
    assert not any(t.name == "usb-camera 0" for t in threading.enumerate())
    with pytest.raises(CameraError, match="closed"):
        camera.get_frame()
    with pytest.raises(CameraError, match="closed; make a new UsbCamera"):
        camera.start()


def test_close_during_reconnect_ends_promptly() -> None:
    fake = FakeCapture([_image(1), None])
    factory = Factory(fake)
    camera = UsbCamera(_config(max_failures=1, reconnect_delay=30.0), capture_factory=factory)
    camera.start()
    _wait_for(camera, lambda: camera._reconnecting)  # the camera gave the device up
    t0 = time.monotonic()
    camera.close()
    assert time.monotonic() - t0 < 2.0 and not camera.running and factory.calls == 1


def test_config_is_checked() -> None:
    with pytest.raises(ConfigError, match=r"UsbCameraConfig.width: expected an int in px, got 640.0"):
        UsbCameraConfig(width=640.0)
    with pytest.raises(ValueError, match="fourcc must be four characters"):
        UsbCameraConfig(fourcc="MJPEG")
    with pytest.raises(ValueError, match="device must be an index >= 0 or a path"):
        UsbCameraConfig(device=-1)
    with pytest.raises(ValueError, match="reconnect_delay must be positive"):
        UsbCameraConfig(reconnect_delay=0)
    with pytest.raises(ConfigError, match="api"):
        UsbCameraConfig(api="v4l")
    cfg = UsbCameraConfig.from_dict({"device": "/dev/v4l/by-id/usb-cam-video-index0", "max_failures": 3})
    assert cfg.device.endswith("index0") and cfg.max_failures == 3 and cfg.size == "640x480"


# ---------------------------------------------------------------------------------- the live sensor
def test_the_live_sensor_runs_on_the_usb_camera() -> None:
    from estimator import VFTSNet
    from estimator.deployment.backends import TorchBackend
    from estimator.deployment.live import VisualWrenchSensor

    rng = np.random.default_rng(0)
    images = [rng.integers(0, 255, (H, W, 3), dtype=np.uint8) for _ in range(2)]
    fake = FakeCapture([images[0]])
    clock = TickClock(start=50.0)
    torch.manual_seed(0)
    with started(UsbCamera(_config(max_failures=3), clock=clock, capture_factory=Factory(fake)), fake) as camera:
        sensor = VisualWrenchSensor(camera, TorchBackend(VFTSNet().eval(), threads=1), clock=clock)
        first = sensor.read()
        assert first is not None and first.seq == 1 and first.invalid is None
        assert first.t == camera.get_frame().t and 0 < first.age < 1.0
        assert sensor.read().seq == 1 and sensor.frames_processed == 1  # no new frame: not run again
        fake.push(images[1])
        assert camera.wait_frame(after_seq=1).seq == 2
        second = sensor.read()
        assert second.seq == 2 and second.t > first.t and second.t == camera.get_frame().t
        assert not np.allclose(second.raw, first.raw)  # another image, another wrench
        fake.push(None, None, None)  # the camera fails (max_failures 3)
        _wait_for(camera, lambda: camera._reconnecting)
        late = sensor.read()  # the camera's error: the old estimate, stale
        assert late.seq == 2 and late.stale and isinstance(sensor.error, CameraError)
        assert "3 reads in a row failed" in str(sensor.error)


# ---------------------------------------------------------------------------------- vfts-camera-check
def _camera_check():
    from estimator.cli.camera_check import main

    return main


def test_camera_check_reports_size_rate_latency_and_saves_a_jpeg(tmp_path, capsys) -> None:
    fake = FakeCapture()
    fake.run_free()
    out = tmp_path / "frame.jpg"
    main = _camera_check()
    assert main(["--device", "3", "--frames", "5", "--out", str(out)], capture_factory=Factory(fake)) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("camera 3: 640x480, MJPG")
    assert lines[1].startswith("measured ") and "frames/s over 5 frames" in lines[1]
    assert lines[2].startswith("capture-to-read latency: median ")
    assert lines[3] == f"saved {out}"
    assert cv2.imread(str(out)).shape == (H, W, 3)
    assert fake.released.is_set()


@pytest.mark.parametrize("argv, factory, says", [
    (["--device", "9"], lambda: Factory(FakeCapture(opened=False)), "vfts-camera-check: camera 9: could not be opened"),
    (["--device", "0"], lambda: Factory(FakeCapture(size=(320, 240))),
     "vfts-camera-check: camera 0: gives 320x240 frames, not the 640x480"),
    ([], lambda: Factory(), "vfts-camera-check: no --device given, and device 0 is a Stretch's head camera"),
    (["--device", "0", "--frames", "1"], lambda: Factory(), "vfts-camera-check: --frames must be at least 2, got 1"),
    (["--device", "0", "--fourcc", "MJPEG"], lambda: Factory(), "vfts-camera-check: UsbCameraConfig.fourcc must be four characters"),
    (["--fps", "x"], lambda: Factory(), "vfts-camera-check: argument --fps: invalid float value: 'x'"),
])
def test_camera_check_answers_a_mistake_in_one_line(argv, factory, says, capsys) -> None:
    main = _camera_check()
    with pytest.raises(SystemExit) as exit_:
        main(argv, capture_factory=factory())
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.startswith(says) and err.count("\n") == 1


def test_camera_check_help_is_the_usage(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        _camera_check()(["--help"])
    assert exit_.value.code == 0 and "--device" in capsys.readouterr().out


def test_camera_check_without_a_device_is_one_line_from_opencv_itself(tmp_path, capfd) -> None:
    """The real cv2.VideoCapture on a path that is no device: one line, OpenCV's warnings silenced."""
    missing = str(tmp_path / "video99")
    with pytest.raises(SystemExit) as exit_:
        _camera_check()(["--device", missing, "--api", "v4l2"])
    err = capfd.readouterr().err
    assert exit_.value.code == 2 and err == f"vfts-camera-check: camera {missing}: could not be opened " \
        "(no such device, in use by another program, or no permission)\n"


def test_camera_check_with_a_checkpoint_prints_the_capture_to_estimate_delay(tmp_path, capsys) -> None:
    from estimator import VFTSNet
    from estimator.model.checkpoint import CheckpointMeta, library_version, save_checkpoint
    from estimator.model.preprocess import PreprocessConfig

    torch.manual_seed(0)
    ckpt = tmp_path / "net.pt"
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=None, library_version=library_version())
    save_checkpoint(ckpt, VFTSNet().eval(), meta)
    fake = FakeCapture()
    fake.run_free()
    main = _camera_check()
    assert main(["--device", "0", "--frames", "4", "--out", str(tmp_path / "f.jpg"), "--checkpoint", str(ckpt)],
                capture_factory=Factory(fake)) == 0
    lines = capsys.readouterr().out.splitlines()
    delay = [ln for ln in lines if ln.startswith("capture-to-estimate delay (torch): median ")]
    assert len(delay) == 1 and "95th percentile" in delay[0] and "over 4 estimates" in delay[0], lines


def test_camera_check_onnx_needs_a_checkpoint(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        _camera_check()(["--device", "0", "--onnx", "m.onnx"], capture_factory=Factory())
    assert exit_.value.code == 2 and "--onnx needs --checkpoint" in capsys.readouterr().err


def test_a_device_option_is_an_index_when_a_whole_number_else_a_path() -> None:
    assert parse_device("3") == 3 and parse_device("0") == 0
    assert parse_device("/dev/v4l/by-id/usb-cam-video-index0") == "/dev/v4l/by-id/usb-cam-video-index0"
    assert parse_device("-1") == "-1" and parse_device("²") == "²"  # no index: a path, named if it does not open


def test_the_stable_camera_names_are_those_under_the_by_id_folder(tmp_path) -> None:
    assert stable_camera_names(tmp_path / "missing") == []  # no camera plugged in: no folder
    for name in ("usb-B_cam-video-index0", "usb-A_cam-video-index1", "usb-A_cam-video-index0"):
        (tmp_path / name).symlink_to("../../video3")  # as udev makes them: links to the /dev/videoN nodes
    assert stable_camera_names(tmp_path) == ["usb-A_cam-video-index0", "usb-A_cam-video-index1",
                                             "usb-B_cam-video-index0"]
    msg = missing_camera_message("--camera", tmp_path)
    assert msg.endswith(f"found under {tmp_path}: usb-A_cam-video-index0, usb-A_cam-video-index1, "
                        "usb-B_cam-video-index0") and "\n" not in msg
    assert f"give --camera {tmp_path}/...-video-index0" in msg and "device 0 is a Stretch's head camera" in msg
    assert missing_camera_message("--device", tmp_path / "missing").endswith(
        f"none found under {tmp_path / 'missing'}: is the gripper camera plugged in?")
