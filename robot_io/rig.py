"""The real rig, opened as one: the Stretch over stretch_body, the gripper's USB camera and the
ATI Net F/T, each as asked, closed in the reverse order they were opened.

A tool that runs on the robot opens some of the three (``vfts-tasks --robot stretch`` the
camera or the Net F/T, then the driver; ``vfts-record --robot stretch`` all three), and must
close what it opened whatever happens: on exit, on an error while running, and when one of
them fails to open after others did. :class:`Rig` is that bookkeeping, once::

    with Rig() as rig:
        camera = rig.open_camera(3)                    # started: its first frame has come
        ft = rig.open_netft()                          # NETFT_HOST: the box's scaling read, streaming
        driver = rig.open_driver(wrench_sensor=ft)     # the camera's frames as the driver's
        ...
    # here the robot is stopped and its stretch_body session ended, then the Net F/T and the
    # camera are closed

A device that fails to open closes the rig (every device opened before it, in reverse) and its
error propagates, so a caller names the device in its own message. :meth:`Rig.callback` puts
something the caller started on top of a device (the live visual sensor on the camera) among
the closers, so it stops before the device under it closes.

Each device's module is imported when that device is opened: ``import robot_io.rig`` imports
neither OpenCV nor stretch_body.
"""

from __future__ import annotations

from contextlib import ExitStack, contextmanager
from types import TracebackType
from typing import TYPE_CHECKING, Callable, Iterator

from .netft_config import NETFT_HOST
from .wrench import WrenchSource

if TYPE_CHECKING:
    from .netft import NetFTClient
    from .stretch import StretchBodyDriver
    from .usb_camera import UsbCamera

__all__ = ["Rig"]


class Rig:
    """The real rig's devices, opened one by one as asked and closed together in reverse order
    (see the module docstring). A context manager; :meth:`close` does the same as its exit.

    Attributes:
        camera: the started USB camera, or None (not asked for).
        netft: the streaming Net F/T client, or None.
        driver: the stretch_body driver, or None.
    """

    def __init__(self) -> None:
        self._stack = ExitStack()
        self.camera: UsbCamera | None = None
        self.netft: NetFTClient | None = None
        self.driver: StretchBodyDriver | None = None

    @contextmanager
    def _opening(self) -> Iterator[None]:
        """Close the whole rig when what the block opens fails (any exception, Ctrl-C too)."""
        try:
            yield
        except BaseException:
            self.close()
            raise

    def open_camera(self, device: int | str = 0) -> UsbCamera:
        """Open and start the gripper's USB camera (:class:`robot_io.usb_camera.UsbCamera`, the
        mode VFTS-Net was trained on) at ``device``, an index or a device path.

        Raises:
            CameraError: the device did not open, gives another frame size, or gave no first
                frame in time (the message names the device).
            ValueError: ``device`` is no index >= 0 or path.
            ImportError: OpenCV is not installed.
        """
        from .usb_camera import UsbCamera, UsbCameraConfig

        with self._opening():
            camera = UsbCamera(UsbCameraConfig(device=device))
            self._stack.callback(camera.close)  # before start: a camera that starts halfway is released
            camera.start()
        self.camera = camera
        return camera

    def open_netft(self, host: str = NETFT_HOST, first_timeout: float | None = None) -> NetFTClient:
        """Open the Net F/T at ``host``, read its counts per unit and units (its
        ``netftapi2.xml``), start streaming and wait for the first record.

        Args:
            host: the box's address or host name.
            first_timeout: the longest wait for the first record (s); None: the config's
                ``timeout``.

        Raises:
            NetFTError: the box's XML cannot be read or names a unit the client does not
                convert (:class:`~robot_io.netft.NetFTUnitError`), or the socket fails.
            TimeoutError: no record within the wait (the message names ``host:port``).
            ValueError: an empty ``host``.
        """
        from .netft import NetFTClient, NetFTConfig

        with self._opening():
            client = NetFTClient(NetFTConfig(host=host))
            self._stack.callback(client.close)
            client.start()
            client.wait_first(first_timeout)
        self.netft = client
        return client

    def open_driver(self, wrench_sensor: WrenchSource | None = None) -> StretchBodyDriver:
        """Open the real Stretch over stretch_body (:meth:`robot_io.stretch.StretchBodyDriver.open`),
        with the rig's camera as its ``get_frame`` when one is open and ``wrench_sensor`` as its
        wrench source. On closing, the driver's exit stops the robot and ends the session.

        Raises:
            RobotConnectionError: the fleet setup is missing, stretch_body is not installed, or
                the robot did not start (the message says which).
            DriverError: the robot opened but could not be wrapped.
        """
        from .stretch import StretchBodyDriver

        with self._opening():
            camera = self.camera.get_frame if self.camera is not None else None
            driver = StretchBodyDriver.open(camera=camera, wrench_sensor=wrench_sensor)
            self._stack.enter_context(driver)
        self.driver = driver
        return driver

    def callback(self, close: Callable[[], object]) -> None:
        """Call ``close`` when the rig closes, before the devices opened so far are closed."""
        self._stack.callback(close)

    def close(self) -> None:
        """Close everything opened, last opened first (idempotent)."""
        self._stack.close()

    def __enter__(self) -> Rig:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
