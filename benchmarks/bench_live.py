"""End-to-end live inference on this CPU: frame -> filtered wrench, torch and ONNX Runtime side by side.

Each sensor row runs the live sensor's whole per-frame path (``VisualWrenchSensor.step``: BGR
640x480 frame -> preprocessing -> VFTS-Net -> Kalman filter (the default switching model) ->
tare) on synthetic eye-in-hand frames, a new frame each call, one after the other, and prints
frames per second (calls / wall time) and the per-frame latency (p50, p99) from taking the
frame to the finished estimate. The goal row is the recommended live path with ONNX Runtime:
the graph with the preprocessing inside (``vfts-export --frame-size 480 640``, crop before
resize: :mod:`estimator.onnx_preprocess`). Also printed: ONNX Runtime inference alone (fixed and
dynamic batch axis), the OpenCV preprocessing alone, the plain graph fed by OpenCV preprocessing
(``preprocess_array``) and torch eager.
Rows are timed in alternating rounds so that a slow spell of this shared machine falls on all of
them alike; the figures pool all rounds, and ``best round`` is the fastest round's frames per
second (noise only ever adds time). Weights are random: the speed does not depend on them.
Goal from the issue: at least 60 frames per second with ONNX Runtime in fp32 (the paper: 25 on
the robot's 4-core i5; the camera gives 30).

Run: python benchmarks/bench_live.py [--frames 200] [--rounds 3] [--threads 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, save_checkpoint
from estimator.backends import OnnxBackend, TorchBackend, export_onnx
from estimator.checkpoint import library_version
from estimator.filtering import WrenchKalmanFilter
from estimator.live import VisualWrenchSensor
from estimator.preprocess import preprocess_array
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


def _time(fns: dict[str, Callable[[], object]], frames: int, rounds: int) -> dict[str, tuple[float, float, float, float]]:
    """Frames per second, p50 and p99 latency (ms), best round's frames per second of each function: ``rounds`` rounds, each
    timing ``frames`` calls of every function in turn (after 15 warm-up calls), so that a slow
    spell of this shared machine falls on all of them alike; figures pooled over the rounds."""
    lat: dict[str, list[float]] = {k: [] for k in fns}
    wall = dict.fromkeys(fns, 0.0)
    best = dict.fromkeys(fns, 0.0)
    for fn in fns.values():
        for _ in range(15):
            fn()
    for _ in range(rounds):
        for name, fn in fns.items():
            t_start = time.perf_counter()
            for _ in range(frames):
                t0 = time.perf_counter()
                fn()
                lat[name].append(time.perf_counter() - t0)
            elapsed = time.perf_counter() - t_start
            wall[name] += elapsed
            best[name] = max(best[name], frames / elapsed)
    out = {}
    for name in fns:
        ms = 1e3 * np.array(lat[name])
        out[name] = (len(ms) / wall[name], float(np.percentile(ms, 50)), float(np.percentile(ms, 99)), best[name])
    return out


def sensor_step(backend) -> Callable[[], object]:
    """The live sensor's whole per-frame path on ``backend``."""
    camera = _Frames(60)
    sensor = VisualWrenchSensor(camera, backend, clock=lambda: camera.i / 30.0, filter=WrenchKalmanFilter())
    return sensor.step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200, help="frames per row and round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.manual_seed(0)
    net = VFTSNet().eval()
    rows: dict[str, Callable[[], object]] = {}
    goal = "sensor, onnxruntime fp32, preprocessing in the graph"
    try:
        import onnxruntime  # noqa: F401
    except ImportError:
        print("onnxruntime is not installed (pip install 'vfts-skills[onnx]'): ONNX rows skipped")
        tmp = None
    else:
        tmp = tempfile.TemporaryDirectory()
        meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                              target_mean=None, residual_cov=None, library_version=library_version())
        ckpt = Path(tmp.name) / "net.pt"
        save_checkpoint(ckpt, net, meta)
        plain = OnnxBackend(export_onnx(ckpt, Path(tmp.name) / "plain.onnx"), threads=args.threads)
        batched = OnnxBackend(export_onnx(ckpt, Path(tmp.name) / "batched.onnx", dynamic_batch=True), threads=args.threads)
        fused = OnnxBackend(export_onnx(ckpt, Path(tmp.name) / "frames.onnx", frame_size=(480, 640)), threads=args.threads)
        x = np.zeros((1, 3, 224, 224), np.float32)
        image = _Frames(1).images[0]
        rows["onnxruntime inference alone, fixed batch"] = lambda: plain(x)
        rows["onnxruntime inference alone, dynamic batch"] = lambda: batched(x)
        rows["OpenCV preprocessing alone"] = lambda: preprocess_array(image)
        rows[goal] = sensor_step(fused)
        rows["sensor, onnxruntime fp32, OpenCV preprocessing"] = sensor_step(plain)
    results = _time(rows, args.frames, args.rounds)
    # torch after all ONNX Runtime rounds: its OpenMP threads keep spinning for a while after a
    # run and would slow an ONNX Runtime call that starts right after them on the same two cores
    torch_row = {"sensor, torch eager, channels_last": sensor_step(TorchBackend(net, threads=args.threads))}
    results.update(_time(torch_row, args.frames, args.rounds))
    print(f"{args.rounds} rounds x {args.frames} frames per row, {args.threads} inference threads")
    print(f"{'':<52} | frames/s | latency p50 (ms) | p99 (ms) | best round (frames/s)")
    for label, (fps, p50, p99, top) in results.items():
        note = "   (goal >= 60 frames/s)" if label == goal else ""
        print(f"{label:<52} | {fps:8.1f} | {p50:16.2f} | {p99:8.1f} | {top:8.1f}{note}")
    if goal in results:
        fps = results[goal][0]
        print(f"goal (>= 60 frames/s, all rounds pooled): {'MET' if fps >= 60.0 else 'NOT MET'} ({fps:.1f} frames/s)")
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
