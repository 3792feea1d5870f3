"""Estimator throughput on this machine: data loading and training iterations (measured, not asserted).

1. Data loading: decode (cv2) + preprocess (resize 275, bottom-centre crop 224) + colour jitter,
   images per second in one process (= per DataLoader worker), on synthetic 640x480 JPEGs
   (quality 95, camera-like: gradient, noise, shapes) written to a temporary folder in the
   authors' layout.
2. Training: ResNet-18 VFTS-Net forward + backward + Adam step at batch 4, fp32, 224x224 on
   this CPU (iterations per second; also images per second).

Run: python benchmarks/bench_estimator.py [--images 200] [--iterations 20] [--threads N]
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import torch

from estimator.data.augment import ColorJitter, TrainAugment
from estimator.data.layout import write_sample
from estimator.data.index import scan_dataset
from estimator.training.loss import wrench_loss
from estimator.model.net import VFTSNet
from estimator.model.preprocess import PreprocessConfig, preprocess
from estimator.data.torch_dataset import FTDataset
from robot_io.util.cli import OneLineParser, positive_int, run_script
from robot_io.specs import CAMERA_RATE_HZ


def _camera_like(rng: np.random.Generator) -> np.ndarray:
    y, x = np.mgrid[0:480, 0:640]
    base = (60 + 0.15 * x + 0.1 * y)[..., None] + np.array([0, 10, 20])
    img = np.clip(base + rng.normal(0, 8, (480, 640, 3)), 0, 255).astype(np.uint8)
    for _ in range(30):
        c = tuple(int(v) for v in rng.integers(0, 256, 3))
        cv2.circle(img, (int(rng.integers(0, 640)), int(rng.integers(0, 480))), int(rng.integers(5, 40)), c, -1)
    return img


def bench_loading(root: Path, n: int) -> tuple[float, float]:
    rng = np.random.default_rng(0)
    sess = root / "train" / "bench_0"
    for k in range(n):
        t = 1663012345.0 + k / CAMERA_RATE_HZ
        write_sample(sess, t, _camera_like(rng), t + 0.008, rng.normal(size=6))
    samples = scan_dataset(root, "train").samples
    cfg = PreprocessConfig("tendon")
    ds = FTDataset(samples, transform=lambda im: preprocess(im, cfg), augment=TrainAugment(ColorJitter(), hflip=True))
    plain = FTDataset(samples, transform=lambda im: preprocess(im, cfg))
    for i in range(len(plain)):
        plain[i]  # warm up (file cache, allocator)
    rates: dict[int, list[float]] = {0: [], 1: []}
    for _ in range(3):  # alternate, keep the best round of each (the VM is noisy)
        for k, d in enumerate((plain, ds)):
            t0 = time.perf_counter()
            for i in range(len(d)):
                d[i]
            rates[k].append(len(d) / (time.perf_counter() - t0))
    return max(rates[0]), max(rates[1])


def bench_training(iterations: int, batch: int = 4) -> list[float]:
    torch.manual_seed(0)
    model = VFTSNet().train()
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    x, y = torch.rand(batch, 3, 224, 224), torch.randn(batch, 6)
    times = []
    for i in range(iterations + 3):
        t0 = time.perf_counter()
        loss, _, _ = wrench_loss(model(x), y, 5.6)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        if i >= 3:
            times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    ap = OneLineParser(prog="bench_estimator", description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=positive_int, default=200,
                    help="synthetic JPEGs the loading benchmark writes and reads")
    ap.add_argument("--iterations", type=positive_int, default=20, help="timed training iterations")
    ap.add_argument("--threads", type=positive_int, default=None, help="torch threads (default: torch's choice)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, OpenCV {cv2.__version__}")
    cv2.setNumThreads(1)  # as in a DataLoader worker
    with tempfile.TemporaryDirectory() as tmp:
        plain, aug = bench_loading(Path(tmp), args.images)
    print(f"data loading, one process (per worker), {args.images} JPEGs 640x480:")
    print(f"  decode + preprocess:                 {plain:7.1f} images/s ({1000 / plain:.2f} ms/image)")
    print(f"  decode + preprocess + jitter + flip: {aug:7.1f} images/s ({1000 / aug:.2f} ms/image)")
    times = bench_training(args.iterations)
    med = statistics.median(times)
    print(f"training, VFTS-Net ResNet-18, batch 4, fp32, 224x224, {args.iterations} timed iterations:")
    print(f"  median {med * 1000:.0f} ms/iteration -> {1 / med:.2f} it/s ({4 / med:.1f} images/s); "
          f"min {min(times) * 1000:.0f} ms, max {max(times) * 1000:.0f} ms")
    print(f"  300k iterations (the paper) would take {300_000 * med / 3600:.0f} h here")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_estimator", main))
