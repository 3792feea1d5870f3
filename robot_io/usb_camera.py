"""The eye-in-hand USB camera on a real robot: OpenCV capture on a grab thread, newest frame only.

:class:`UsbCamera` opens the fisheye gripper camera with ``cv2.VideoCapture``, asks for the mode
VFTS-Net was trained on (640x480 at 30 frames/s, MJPG), and reads it continuously on a
background thread that keeps only the newest frame with its capture time and a frame counter.
:meth:`UsbCamera.get_frame` returns that newest frame as a :class:`~robot_io.CameraFrame`, so the
live sensor (:class:`estimator.deployment.live.VisualWrenchSensor`) takes the camera where it takes a
driver::

    with UsbCamera(UsbCameraConfig(device=3)) as camera:
        sensor = VisualWrenchSensor.from_checkpoint(camera, "model.pt")
        ...

Conventions (those of :class:`~robot_io.CameraFrame`, which the preprocessing and the simulated
camera share): the image is **BGR** uint8, shape (height, width, 3), exactly as OpenCV delivers
it; it is *not* converted to RGB, because the network was trained on OpenCV's BGR frames.
``t`` is the capture time in seconds on the camera's ``clock`` (default :func:`time.monotonic`;
give the live sensor the same clock): the instant ``read()`` returned the frame on the grab
thread, so it includes the driver's and USB's delay before that but none of the waiting of
whoever reads the frame. ``seq`` counts the frames read since :meth:`UsbCamera.start` (1, 2, ...,
across reconnects); the same frame returned twice keeps its ``seq``, so a caller tells a new
frame from an old one.

Failures: a read that returns no frame, raises, or gives a frame of another size or type is a
failed read. While fewer than ``max_failures`` reads in a row have failed, :meth:`~UsbCamera.get_frame`
returns the last good frame (same ``seq``: nothing new, and its age grows, so the live sensor's
estimate goes stale). After ``max_failures`` in a row the device is released and reopened every
``reconnect_delay`` s, and :meth:`~UsbCamera.get_frame` raises :class:`CameraError` (naming the device, how
many reads failed and why) until a new frame arrives from the reopened device.
"""

from __future__ import annotations

import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any, Callable, Literal, Protocol

import numpy as np

from .driver import CameraFrame
from .specs import CAMERA_RATE_HZ
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

__all__ = ["BY_ID_DIR", "CameraError", "CaptureDevice", "UsbCamera", "UsbCameraConfig", "missing_camera_message",
           "open_capture", "parse_device", "stable_camera_names"]

#: OpenCV's capture-API names that :attr:`UsbCameraConfig.api` accepts (``cv2.CAP_<NAME>``).
CaptureApi = Literal["any", "v4l2", "gstreamer", "ffmpeg", "dshow", "msmf", "avfoundation"]


class CameraError(RuntimeError):
    """The camera cannot deliver frames: it did not open, gives another frame size, or its
    reads have failed ``max_failures`` times in a row (the message names the device and why)."""


class CaptureDevice(Protocol):
    """What :class:`UsbCamera` uses of ``cv2.VideoCapture`` (a fake in tests implements the same)."""

    def isOpened(self) -> bool:
        """Whether the device opened."""

    def read(self) -> tuple[bool, np.ndarray | None]:
        """Grab the next frame: ``(ok, image)``, the image BGR uint8 (H, W, 3), None when ``ok`` is False."""

    def set(self, prop: int, value: float) -> bool:
        """Set a capture property (a ``cv2.CAP_PROP_*`` id) to ``value``; whether the device took it."""

    def get(self, prop: int) -> float:
        """The value of a capture property (a ``cv2.CAP_PROP_*`` id; 0 when the device has none)."""

    def release(self) -> None:
        """Close the device."""


@dataclass(frozen=True)
class UsbCameraConfig(ConfigBase):
    """Settings of the eye-in-hand USB camera.

    Attributes:
        device: the camera: an index (``N`` of ``/dev/videoN``) or a device path. On a robot
            prefer the stable ``/dev/v4l/by-id/...-video-index0`` path: indexes change with
            the order USB devices come up (the authors' gripper camera was index 3 on their
            Stretch, after the head camera's nodes).
        width: frame width asked for and required (px). VFTS-Net was trained on 640x480
            frames; a device that gives another size is refused, never resized.
        height: frame height asked for and required (px).
        fps: frame rate asked for (frames/s; default :data:`robot_io.specs.CAMERA_RATE_HZ`, the
            rate VFTS-Net's frames came at). Devices round it to a mode they have; the rate
            actually delivered is what ``vfts-camera-check`` measures. Also paces retries:
            after a failed read the grab thread waits ``1 / fps`` s before the next one.
        fourcc: the pixel format asked for, four characters (``"MJPG"``: compressed, so
            640x480 at 30 frames/s fits any USB 2 port); None leaves the device's default.
        api: OpenCV's capture API (``"v4l2"`` on Linux; ``"any"`` lets OpenCV choose).
        max_failures: failed reads in a row after which :meth:`UsbCamera.get_frame` raises
            :class:`CameraError` and the device is reopened (count, >= 1).
        reconnect_delay: wait between attempts to reopen a failed device (s, > 0).
        first_frame_timeout: how long :meth:`UsbCamera.start` waits for the first frame (s, > 0).
        close_timeout: how long :meth:`UsbCamera.close` waits for the grab thread to end (s, > 0);
            a read blocks for at most about one frame period on a working device.
    """

    device: int | str = 0
    width: int = field(default=640, metadata={"unit": "px"})
    height: int = field(default=480, metadata={"unit": "px"})
    fps: float = field(default=CAMERA_RATE_HZ, metadata={"unit": "frames/s"})
    fourcc: str | None = "MJPG"
    api: CaptureApi = "any"
    max_failures: int = 10
    reconnect_delay: float = field(default=1.0, metadata={"unit": "s"})
    first_frame_timeout: float = field(default=5.0, metadata={"unit": "s"})
    close_timeout: float = field(default=2.0, metadata={"unit": "s"})

    def __post_init__(self) -> None:
        check_fields(self)
        if isinstance(self.device, int) and self.device < 0:
            raise ValueError(f"UsbCameraConfig.device must be an index >= 0 or a path, got {self.device}")
        if isinstance(self.device, str) and not self.device:
            raise ValueError("UsbCameraConfig.device must be an index >= 0 or a path, got ''")
        for name in ("width", "height", "max_failures"):
            if getattr(self, name) < 1:
                raise ValueError(f"UsbCameraConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.fourcc is not None and len(self.fourcc) != 4:
            raise ValueError(f"UsbCameraConfig.fourcc must be four characters (e.g. 'MJPG') or None, "
                             f"got {self.fourcc!r}")
        for name in ("fps", "reconnect_delay", "first_frame_timeout", "close_timeout"):
            check_number(f"UsbCameraConfig.{name}", getattr(self, name), positive=True)

    @property
    def size(self) -> str:
        """``"<width>x<height>"``, as the messages write it."""
        return f"{self.width}x{self.height}"


def parse_device(text: str) -> int | str:
    """A camera device as the tools' options take it: an index when ``text`` is a whole number
    (``"3"``: ``/dev/video3``), else a path (``/dev/v4l/by-id/...``), as given."""
    return int(text) if text.isdecimal() else text


#: Where udev names each video device after its USB identity (``usb-<maker>_<model>_<serial>-
#: video-index0``): names that stay the same when the devices come up in another order, which
#: indexes do not (on a Stretch index 0 is the head camera; the authors' gripper camera was 3).
BY_ID_DIR = Path("/dev/v4l/by-id")


def stable_camera_names(folder: Path | None = None) -> list[str]:
    """The names of the video devices under ``folder`` (default :data:`BY_ID_DIR`), sorted;
    empty when the folder does not exist or cannot be read (no camera plugged in)."""
    try:
        return sorted(p.name for p in (BY_ID_DIR if folder is None else folder).iterdir())
    except OSError:
        return []


def missing_camera_message(option: str = "--camera", folder: Path | None = None) -> str:
    """One line for a tool on a real Stretch given no camera: a default index would open the
    head camera, so ``option`` must name the gripper's, and the line lists the stable names
    found under ``folder`` (default :data:`BY_ID_DIR`) to choose from, or says there are none."""
    where = BY_ID_DIR if folder is None else folder
    names = stable_camera_names(folder)
    found = (f"found under {where}: {', '.join(names)}" if names
             else f"none found under {where}: is the gripper camera plugged in?")
    return (f"no {option} given, and device 0 is a Stretch's head camera, not the gripper's; give {option} "
            f"{where}/...-video-index0, the gripper camera's stable name; {found}")


def open_capture(config: UsbCameraConfig) -> CaptureDevice:
    """``cv2.VideoCapture`` of ``config.device`` with ``config.api`` (not yet configured)."""
    import cv2

    return cv2.VideoCapture(config.device, getattr(cv2, f"CAP_{config.api.upper()}"))


def _cv2() -> Any:
    """OpenCV, for its property ids (imported only once a camera is started)."""
    import cv2

    return cv2


class UsbCamera:
    """The eye-in-hand camera: newest frame only, from a grab thread (see the module docstring).

    Args:
        config: device, mode and failure handling.
        clock: the time base of the frames' capture times (s, monotonic); give the live sensor
            the same one.
        capture_factory: opens the device (default :func:`open_capture`, OpenCV); tests pass a
            fake. Called once by :meth:`start` and again on every reconnect attempt.

    Use it as a context manager (or :meth:`start` / :meth:`close`); a closed camera cannot be
    started again.
    """

    def __init__(
        self,
        config: UsbCameraConfig = UsbCameraConfig(),
        clock: Callable[[], float] = time.monotonic,
        capture_factory: Callable[[UsbCameraConfig], CaptureDevice] = open_capture,
    ) -> None:
        if not isinstance(config, UsbCameraConfig):
            raise TypeError(f"config must be a UsbCameraConfig, got {type(config).__name__}")
        self.config = config
        self.clock = clock
        self._factory = capture_factory
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._closed = False
        self._frame: CameraFrame | None = None
        self._failures_in_row = 0
        self._last_failure = ""
        self._reconnecting = False
        self._reopen_attempts = 0  # since the device last failed
        self._last_reopen_failure = ""
        self._fatal: BaseException | None = None
        #: OpenCV's frame rate for the opened mode (frames/s; 0 when the device does not say).
        self.reported_fps = 0.0
        #: Frames read since :meth:`start` (the newest frame's ``seq``).
        self.frames_read = 0
        #: Failed reads since :meth:`start`, in all.
        self.read_failures = 0
        #: Times the device was reopened after it failed.
        self.reconnects = 0

    @property
    def name(self) -> str:
        """The device as the messages name it (``camera 3`` or ``camera /dev/v4l/...``)."""
        return f"camera {self.config.device}"

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> "UsbCamera":
        """Open the device, start the grab thread and wait for the first frame.

        Raises:
            CameraError: the device did not open, gives another frame size than the config's,
                or gave no frame within ``first_frame_timeout`` s; or the camera was closed.
        """
        if self._closed:
            raise CameraError(f"{self.name}: closed; make a new UsbCamera")
        if self._thread is not None:
            return self
        cap = self._open()
        if isinstance(cap, str):
            raise CameraError(f"{self.name}: {cap}")
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, args=(cap,), name=f"usb-{self.name}", daemon=True)
        self._thread.start()
        timeout = self.config.first_frame_timeout
        with self._cond:
            self._cond.wait_for(lambda: self._frame is not None or self._reconnecting or self._fatal is not None,
                                timeout=timeout)
            frame, failing = self._frame, self._reconnecting or self._fatal is not None
        if frame is None:
            why = self._failure_message() if failing else f"{self.name}: no frame within {timeout:g} s"
            self.close()
            raise CameraError(why)
        return self

    def close(self) -> None:
        """Stop the grab thread (waits up to ``close_timeout`` s) and release the device."""
        with self._cond:
            self._closed = True
            self._stop.set()
            self._cond.notify_all()
        thread = self._thread  # kept: ``running`` tells whether it has ended
        if thread is not None:
            thread.join(self.config.close_timeout)
            if thread.is_alive():  # a read blocked in the driver; the thread releases the device when it returns
                warnings.warn(f"{self.name}: the grab thread did not stop within {self.config.close_timeout:g} s "
                              "(a read is blocked in the driver)", RuntimeWarning, stacklevel=2)

    def __enter__(self) -> "UsbCamera":
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    @property
    def failing(self) -> bool:
        """Whether the last ``max_failures`` reads failed and the device is being reopened
        (:meth:`get_frame` raises until a new frame arrives)."""
        with self._cond:
            return self._reconnecting or self._fatal is not None

    @property
    def running(self) -> bool:
        """Whether the grab thread is alive."""
        thread = self._thread
        return thread is not None and thread.is_alive()

    # ------------------------------------------------------------------ frames
    def get_frame(self) -> CameraFrame:
        """The newest frame (BGR uint8, height x width x 3, capture time in s on ``clock``).

        Never waits: the same frame (same ``seq``) comes back until a newer one is read. The
        image array is shared with every caller of this frame: copy it before changing it.

        Raises:
            CameraError: not started, closed, or the last ``max_failures`` reads failed and the
                device is not back yet (the message names the device, the count and the reason).
        """
        with self._cond:
            return self._current()

    def wait_frame(self, after_seq: int = 0, timeout: float = 1.0) -> CameraFrame:
        """The newest frame once its ``seq`` is above ``after_seq``, waiting up to ``timeout`` s.

        Raises:
            CameraError: as :meth:`get_frame` at the deadline, or no newer frame came in time.
        """
        check_number("timeout", timeout, nonneg=True)
        with self._cond:
            self._cond.wait_for(lambda: self._closed or self._fatal is not None
                                or (self._frame is not None and self._frame.seq > after_seq), timeout=timeout)
            frame = self._current()
            if frame.seq <= after_seq:
                raise CameraError(f"{self.name}: no frame newer than seq {after_seq} within {timeout:g} s")
            return frame

    def _current(self) -> CameraFrame:
        """The newest frame, or CameraError (call under the lock)."""
        if self._closed:
            raise CameraError(f"{self.name}: closed")
        if self._thread is None:
            raise CameraError(f"{self.name}: not started (call start() or use `with UsbCamera(...)`)")
        if self._fatal is not None or self._reconnecting or self._frame is None:
            raise CameraError(self._failure_message())
        return self._frame

    def _failure_message(self) -> str:
        if self._fatal is not None:
            return f"{self.name}: the grab thread failed: {self._fatal!r}"
        if not self._reconnecting:
            return f"{self.name}: no frame yet"
        msg = (f"{self.name}: {self._failures_in_row} reads in a row failed (last: {self._last_failure}); "
               f"reopening it every {self.config.reconnect_delay:g} s")
        if self._reopen_attempts:
            msg += f", {self._reopen_attempts} attempts so far (last: {self._last_reopen_failure})"
        return msg

    # ------------------------------------------------------------------ the grab thread
    def _open(self) -> CaptureDevice | str:
        """A configured, opened device in the asked-for size, or why not (the device released)."""
        cfg = self.config
        try:
            cap = self._factory(cfg)
        except Exception as exc:  # noqa: BLE001 - a factory failure is a failed open
            return f"could not be opened ({exc!r})"
        try:
            if not cap.isOpened():
                cap.release()
                return "could not be opened (no such device, in use by another program, or no permission)"
            cv2 = _cv2()
            if cfg.fourcc is not None:
                cap.set(cv2.CAP_PROP_FOURCC, float(cv2.VideoWriter_fourcc(*cfg.fourcc)))
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, float(cfg.width))
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, float(cfg.height))
            cap.set(cv2.CAP_PROP_FPS, float(cfg.fps))
            cap.set(cv2.CAP_PROP_BUFFERSIZE, 1.0)  # where the backend supports it (V4L2 does)
            w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
            if (w, h) != (0, 0) and (w, h) != (cfg.width, cfg.height):  # 0: the backend does not say
                cap.release()
                return (f"gives {w}x{h} frames, not the {cfg.size} asked for (VFTS-Net was trained on "
                        f"640x480 frames; choose a camera or mode that gives {cfg.size})")
            self.reported_fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        except Exception as exc:  # noqa: BLE001 - a device that fails while set up is a failed open
            cap.release()
            return f"could not be set up ({exc!r})"
        return cap

    def _read(self, cap: CaptureDevice) -> np.ndarray | str:
        """One frame from ``cap``, or why the read failed."""
        try:
            ok, image = cap.read()
        except Exception as exc:  # noqa: BLE001 - a raising read is a failed read
            return f"read raised {exc!r}"
        if not ok or image is None:
            return "read returned no frame"
        shape = (self.config.height, self.config.width, 3)
        if not isinstance(image, np.ndarray) or image.shape != shape or image.dtype != np.uint8:
            got = f"{image.dtype} {image.shape}" if isinstance(image, np.ndarray) else type(image).__name__
            return f"a frame of {got}, expected uint8 {shape} (BGR, {self.config.size})"
        return image

    def _run(self, cap: CaptureDevice | None) -> None:
        try:
            while not self._stop.is_set():
                if cap is None:
                    cap = self._reopen()
                    continue
                image = self._read(cap)
                t = self.clock()
                if isinstance(image, str):
                    if self._failed_read(image):
                        cap.release()
                        cap = None
                    else:
                        self._stop.wait(1.0 / self.config.fps)
                    continue
                with self._cond:
                    self.frames_read += 1
                    self._frame = CameraFrame(image=image, t=t, seq=self.frames_read)
                    self._failures_in_row = 0
                    self._reconnecting = False
                    self._reopen_attempts = 0
                    self._cond.notify_all()
        except BaseException as exc:  # noqa: BLE001 - kept for get_frame to report
            with self._cond:
                self._fatal = exc
                self._cond.notify_all()
        finally:
            if cap is not None:
                cap.release()

    def _failed_read(self, reason: str) -> bool:
        """Count a failed read; True when the device is to be reopened (after every
        ``max_failures`` in a row: a reopened device that fails gets as many tries)."""
        with self._cond:
            self.read_failures += 1
            self._failures_in_row += 1
            self._last_failure = reason
            self._reconnecting = self._reconnecting or self._failures_in_row % self.config.max_failures == 0
            self._cond.notify_all()
            return self._failures_in_row % self.config.max_failures == 0

    def _reopen(self) -> CaptureDevice | None:
        """After ``reconnect_delay`` s, the reopened device, or None (failed, or closing)."""
        if self._stop.wait(self.config.reconnect_delay):
            return None
        cap = self._open()
        with self._cond:
            self._reopen_attempts += 1
            if isinstance(cap, str):
                self._last_reopen_failure = cap
                return None
            self.reconnects += 1
        return cap
