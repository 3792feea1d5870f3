"""``vfts-camera-check``: check the eye-in-hand USB camera before running the live sensor on it.

    vfts-camera-check [--device 3] [--frames 90] [--out camera_check.jpg]
                      [--width 640] [--height 480] [--fps 30] [--fourcc MJPG]
                      [--api v4l2] [--checkpoint best.pt [--onnx model.onnx]]

(``python -m estimator.cli.camera_check`` does the same.)
Opens the camera with :class:`robot_io.usb_camera.UsbCamera` (the settings the live sensor
uses), prints the frame size, the frame rate measured over ``--frames`` new frames (from their
capture times) and the capture-to-read latency (from the grab thread's capture time to this
script holding the frame, median and max), and saves the last frame as a JPEG (as the camera
gives it: BGR, what ``cv2.imwrite`` expects). ``--device`` is an index (``3`` for
``/dev/video3``) or a path (``/dev/v4l/by-id/...``).

With ``--checkpoint`` (and ``--onnx`` for ONNX Runtime) it also runs the live sensor on the
camera for ``--frames`` estimates and prints the delay the skills see, from each frame's
capture to its estimate (median and 95th percentile), with a warning when the 95th percentile
is beyond the 300 ms the skills control (``SafetyConfig.max_delay``; what to do then:
docs/hardware.md).

Any error (no such device, another frame size, failing reads, a JPEG that cannot be written)
is one line on stderr, ``vfts-camera-check: ...``, and exit status 2.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Callable, Sequence

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.cli import OneLineParser, fail, positive_float, positive_int, run_script
from robot_io.usb_camera import (CameraError, CaptureDevice, UsbCamera, UsbCameraConfig, missing_camera_message,
                                 open_capture, parse_device)

PROG = "vfts-camera-check"


def build_parser() -> OneLineParser:
    """The options of ``vfts-camera-check``, each with its help (its mistakes are one line, exit 2)."""
    p = OneLineParser(prog=PROG, description="Check the eye-in-hand USB camera: size, frame rate, latency, one JPEG.")
    p.add_argument("--device", type=parse_device, default=None,
                   help="the gripper camera: its stable path /dev/v4l/by-id/...-video-index0, or an index (3 = /dev/video3); "
                        "required, since index 0 is a Stretch's head camera")
    p.add_argument("--width", type=positive_int, default=640, help="frame width asked for and required, px (default 640)")
    p.add_argument("--height", type=positive_int, default=480, help="frame height asked for and required, px (default 480)")
    p.add_argument("--fps", type=positive_float, default=CAMERA_RATE_HZ,
                   help=f"frame rate asked for, frames/s (default {CAMERA_RATE_HZ:g})")
    p.add_argument("--fourcc", default="MJPG", help="pixel format, four characters, or 'none' (default MJPG)")
    p.add_argument("--api", default="any", help="OpenCV capture API: any, v4l2, gstreamer, ... (default any)")
    p.add_argument("--frames", type=positive_int, default=90, help="new frames to measure the rate over (default 90, >= 2)")
    p.add_argument("--timeout", type=positive_float, default=2.0, help="longest wait for one new frame, s (default 2)")
    p.add_argument("--out", default="camera_check.jpg", help="where to save the last frame (JPEG)")
    p.add_argument("--checkpoint", default=None,
                   help="also run VFTS-Net on the camera and print the capture-to-estimate delay")
    p.add_argument("--onnx", default=None, help="with --checkpoint: run this vfts-export model on ONNX Runtime")
    return p


def main(argv: Sequence[str] | None = None,
         capture_factory: Callable[[UsbCameraConfig], CaptureDevice] = open_capture) -> int:
    """Run the check on ``argv`` (default ``sys.argv[1:]``; ``capture_factory``: what opens the
    device, tests pass a fake): 0, or one line on stderr and exit status 2 for any error."""
    args = build_parser().parse_args(argv)
    if args.device is None:
        fail(PROG, missing_camera_message("--device"))
    if args.frames < 2:
        fail(PROG, f"--frames must be at least 2, got {args.frames}")
    if args.onnx is not None and args.checkpoint is None:
        fail(PROG, "--onnx needs --checkpoint (the checkpoint gives the model's settings)")
    try:
        config = UsbCameraConfig(device=args.device, width=args.width, height=args.height, fps=args.fps,
                                 fourcc=None if args.fourcc.lower() == "none" else args.fourcc, api=args.api)
    except (TypeError, ValueError) as exc:
        fail(PROG, exc)
    import cv2

    log_level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # OpenCV's warnings: the one line says it
    try:
        return _check(args, config, capture_factory)
    finally:
        cv2.utils.logging.setLogLevel(log_level)


def _check(args: argparse.Namespace, config: UsbCameraConfig,
           capture_factory: Callable[[UsbCameraConfig], CaptureDevice]) -> int:
    """Open the camera, measure it and save one frame; any CameraError is the one line."""
    import cv2

    try:
        with UsbCamera(config, clock=time.monotonic, capture_factory=capture_factory) as camera:
            frame = camera.get_frame()
            h, w = frame.image.shape[:2]
            print(f"{camera.name}: {w}x{h}, {config.fourcc or 'default format'}, "
                  f"device reports {camera.reported_fps:g} frames/s")
            times, latencies = [], []
            for _ in range(args.frames):
                frame = camera.wait_frame(frame.seq, timeout=args.timeout)
                latencies.append(time.monotonic() - frame.t)
                times.append(frame.t)
            span = times[-1] - times[0]
            rate = (len(times) - 1) / span if span > 0 else float("inf")
            print(f"measured {rate:.1f} frames/s over {len(times)} frames "
                  f"({camera.frames_read} read, {camera.read_failures} failed reads)")
            print(f"capture-to-read latency: median {statistics.median(latencies) * 1e3:.1f} ms, "
                  f"max {max(latencies) * 1e3:.1f} ms")
            if args.checkpoint is not None:
                _estimate_delay(args, camera)
    except CameraError as exc:
        fail(PROG, exc)
    try:
        written = cv2.imwrite(args.out, frame.image)
    except cv2.error as exc:
        fail(PROG, f"could not write the JPEG {args.out}: {exc}")
    if not written:
        fail(PROG, f"could not write the JPEG {args.out}")
    print(f"saved {args.out}")
    return 0


def _estimate_delay(args: argparse.Namespace, camera: UsbCamera) -> None:
    """Run the live sensor on ``camera`` for ``args.frames`` estimates and print their delay
    from capture to estimate (median, 95th percentile), warning beyond what the skills control."""
    from controllers import SafetyConfig
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor
    from robot_io import DelayStats

    limit = SafetyConfig().max_delay
    config = LiveConfig(backend="onnx" if args.onnx else "torch", onnx_path=args.onnx, max_delay=limit)
    try:
        sensor = VisualWrenchSensor.from_checkpoint(camera, args.checkpoint, config=config, clock=time.monotonic)
    except (OSError, ValueError, RuntimeError) as exc:
        fail(PROG, f"could not load {args.checkpoint}: {exc}")
    delays: list[float] = []
    seen = None
    sensor.start()
    try:
        deadline = time.monotonic() + args.frames * args.timeout
        while len(delays) < args.frames and time.monotonic() < deadline:
            est = sensor.read()
            if est is not None and est.seq != seen and est.delay is not None:
                seen = est.seq
                delays.append(est.delay)
            time.sleep(0.002)
    finally:
        sensor.stop()
    if len(delays) < 2:
        fail(PROG, f"the live sensor gave {len(delays)} estimates in {args.frames * args.timeout:g} s"
                   f"{': ' + str(sensor.error) if sensor.error else ''}")
    stats = DelayStats.from_delays(delays)
    print(f"capture-to-estimate delay ({getattr(sensor.backend, 'name', config.backend)}): "
          f"median {stats.median * 1e3:.1f} ms, 95th percentile {stats.p95 * 1e3:.1f} ms over {stats.n} "
          f"estimates ({stats.p95 * CAMERA_RATE_HZ:.1f} frames at {CAMERA_RATE_HZ:g} Hz)")
    if stats.p95 > limit:
        print(f"warning: beyond the {limit * 1e3:.0f} ms the skills control: they will refuse to run "
              "(estimate_too_late); see docs/hardware.md, 'The estimate's delay'")


def run() -> int:
    """The console script ``vfts-camera-check``: :func:`main` on the command line, an input error
    one line and exit status 2, Ctrl-C exit status 130 (:func:`robot_io.util.cli.run_script`)."""
    return run_script(PROG, main)


if __name__ == "__main__":
    raise SystemExit(run())
