"""End-to-end live inference on this CPU: frame -> filtered wrench, torch and ONNX Runtime side by side.

Each backend runs the live sensor's whole per-frame path (``VisualWrenchSensor.step``: BGR
640x480 frame -> preprocessing -> VFTS-Net -> Kalman filter -> tare) on synthetic eye-in-hand
frames (for ONNX Runtime the model is exported with the preprocessing inside, as
``vfts-export --frame-size 480 640`` does), one frame after the other, and prints frames per second and the per-frame latency
(p50, p99) from taking the frame to the finished estimate. Weights are random: the speed does
not depend on them. Goal from the issue: at least 60 frames per second with ONNX Runtime in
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


def run(backend, frames: int) -> tuple[float, float, float]:
    camera = _Frames(frames)
    sensor = VisualWrenchSensor(camera, backend, clock=lambda: camera.i / 30.0, filter=WrenchKalmanFilter())
    for _ in range(15):  # warm-up
        sensor.step()
    lat = []
    t_start = time.perf_counter()
    for _ in range(frames):
        t0 = time.perf_counter()
        sensor.step()
        lat.append(time.perf_counter() - t0)
    wall = time.perf_counter() - t_start
    lat_ms = 1e3 * np.array(lat)
    return frames / wall, float(np.percentile(lat_ms, 50)), float(np.percentile(lat_ms, 99))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.manual_seed(0)
    net = VFTSNet().eval()
    print(f"{'backend':<28} | frames/s | latency p50 (ms) | p99 (ms)")
    try:
        import onnxruntime  # noqa: F401
    except ImportError:
        print("onnxruntime is not installed (pip install 'vfts-skills[onnx]'): ONNX row skipped")
    else:
        # ONNX Runtime first: torch's OpenMP threads keep spinning for a while after a run
        # and would slow a session that starts right after them on the same two cores
        with tempfile.TemporaryDirectory() as tmp:
            meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                                  target_mean=None, residual_cov=None, library_version=library_version())
            ckpt = Path(tmp) / "net.pt"
            save_checkpoint(ckpt, net, meta)
            onnx_path = export_onnx(ckpt, Path(tmp) / "net.onnx", frame_size=(480, 640))
            fps, p50, p99 = run(OnnxBackend(onnx_path, threads=args.threads), args.frames)
        print(f"{'onnxruntime fp32, frames in':<28} | {fps:8.1f} | {p50:16.1f} | {p99:8.1f}   (goal >= 60 frames/s)")
    fps, p50, p99 = run(TorchBackend(net, threads=args.threads), args.frames)
    print(f"{'torch eager, channels_last':<28} | {fps:8.1f} | {p50:16.1f} | {p99:8.1f}")


if __name__ == "__main__":
    main()
