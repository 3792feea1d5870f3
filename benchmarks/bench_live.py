"""End-to-end live inference on this CPU: frame -> filtered wrench, torch and ONNX Runtime side by side.

Each backend runs the live sensor's whole per-frame path (``VisualWrenchSensor.step``: BGR
640x480 frame -> preprocessing -> VFTS-Net -> Kalman filter -> tare) on synthetic eye-in-hand
frames, one frame after the other, and prints frames per second and the per-frame latency
(p50, p99) from taking the frame to the finished estimate. The goal row exports the model with
the preprocessing inside (``vfts-export --frame-size 480 640``); the rows above it break the
time down: ONNX Runtime inference alone (fixed and dynamic batch axis), and the sensor path
with the plain graph and torch preprocessing at 2 and at 1 torch thread. Weights are random:
the speed does not depend on them. Goal from the issue: at least 60 frames per second with ONNX Runtime in
fp32 (the paper: 25 on the robot's 4-core i5; the camera gives 30).

Run: python benchmarks/bench_live.py [--frames 300] [--threads 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, save_checkpoint
from estimator.backends import OnnxBackend, TorchBackend, export_onnx
from estimator.checkpoint import library_version
from estimator.filtering import WrenchKalmanFilter
from estimator.live import VisualWrenchSensor
from robot_io import CameraFrame
from robot_io.sim_camera import render_gripper_image


class _Frames:
    """A camera that hands out a new synthetic frame on every call."""

    def __init__(self, n: int) -> None:
        rng = np.random.default_rng(0)
        self.images = [render_gripper_image(rng.normal(0, 3, 6), 0.04, frame_index=i) for i in range(min(n, 60))]
        self.i = 0

    def get_frame(self) -> CameraFrame:
        self.i += 1
        return CameraFrame(self.images[self.i % len(self.images)], self.i / 30.0, self.i)


def _time(fn, frames: int) -> tuple[float, float, float]:
    """Frames per second, p50 and p99 latency (ms) of ``frames`` calls of ``fn`` after 15 warm-up calls."""
    for _ in range(15):
        fn()
    lat = []
    t_start = time.perf_counter()
    for _ in range(frames):
        t0 = time.perf_counter()
        fn()
        lat.append(time.perf_counter() - t0)
    wall = time.perf_counter() - t_start
    lat_ms = 1e3 * np.array(lat)
    return frames / wall, float(np.percentile(lat_ms, 50)), float(np.percentile(lat_ms, 99))


def run(backend, frames: int) -> tuple[float, float, float]:
    """The live sensor's whole per-frame path on ``backend``."""
    camera = _Frames(frames)
    sensor = VisualWrenchSensor(camera, backend, clock=lambda: camera.i / 30.0, filter=WrenchKalmanFilter())
    return _time(sensor.step, frames)


def _row(label: str, figures: tuple[float, float, float], extra: str = "") -> None:
    fps, p50, p99 = figures
    print(f"{label:<44} | {fps:8.1f} | {p50:16.1f} | {p99:8.1f}{extra}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.manual_seed(0)
    net = VFTSNet().eval()
    print(f"{'backend':<44} | frames/s | latency p50 (ms) | p99 (ms)")
    try:
        import onnxruntime  # noqa: F401
    except ImportError:
        print("onnxruntime is not installed (pip install 'vfts-skills[onnx]'): ONNX rows skipped")
    else:
        # ONNX Runtime first: torch's OpenMP threads keep spinning for a while after a run
        # and would slow a session that starts right after them on the same two cores
        with tempfile.TemporaryDirectory() as tmp:
            meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                                  target_mean=None, residual_cov=None, library_version=library_version())
            ckpt = Path(tmp) / "net.pt"
            save_checkpoint(ckpt, net, meta)
            fused = export_onnx(ckpt, Path(tmp) / "frames.onnx", frame_size=(480, 640))
            plain = export_onnx(ckpt, Path(tmp) / "plain.onnx")
            batched = export_onnx(ckpt, Path(tmp) / "batched.onnx", dynamic_batch=True)
            x = torch.zeros(1, 3, 224, 224)
            for label, path in (("onnxruntime inference alone, fixed batch", plain),
                                ("onnxruntime inference alone, dynamic batch", batched)):
                backend = OnnxBackend(path, threads=args.threads)
                _row(label, _time(lambda: backend(x), args.frames))
            _row("sensor, torch preprocessing, 2 torch threads",
                 run(OnnxBackend(plain, threads=args.threads, torch_threads=2), args.frames))
            _row("sensor, torch preprocessing, 1 torch thread", run(OnnxBackend(plain, threads=args.threads), args.frames))
            _row("sensor, onnxruntime fp32, frames in", run(OnnxBackend(fused, threads=args.threads), args.frames),
                 "   (goal >= 60 frames/s)")
    _row("sensor, torch eager, channels_last", run(TorchBackend(net, threads=args.threads), args.frames))


if __name__ == "__main__":
    main()
