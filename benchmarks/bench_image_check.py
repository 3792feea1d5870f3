"""Time the live image check on one 640x480 frame (goal: well under 1 ms), next to plain resizes.

Run: python benchmarks/bench_image_check.py [--calls 5000] [--rounds 5]
Prints the CPU model and the median and p99 microseconds per frame over batches for:
the check with training statistics (what the live sensor runs with a checkpoint of this
library), the absolute check alone (an authors' checkpoint), and two references on the same
frame: one ``cv2.resize`` to the 80x60 thumbnail with ``INTER_AREA`` and the preprocessing's
own resize (to 366x275, ``INTER_LINEAR``). Rows alternate in rounds so that a slow spell of a
shared machine falls on all of them alike. The frames are the simulated camera's.
"""

from __future__ import annotations

import os
import time
from typing import Callable

import cv2
import numpy as np

from estimator.model.image_check import ImageChecker, ImageStats
from estimator.model.preprocess import resized_size
from robot_io.sim.camera import render_gripper_image

from _common import cpu_model
from robot_io.util.cli import OneLineParser, positive_int, run_script


def _time_batch(fn: Callable[[], object], calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls * 1e6


def main() -> None:
    parser = OneLineParser(prog="bench_image_check", description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=positive_int, default=5000, help="calls per row and round")
    parser.add_argument("--rounds", type=positive_int, default=5, help="rounds of alternating rows")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    train = [render_gripper_image(np.concatenate([rng.uniform(-8, 8, 3), rng.uniform(-0.5, 0.5, 3)]),
                                  rng.uniform(0, 0.12), holding=(None, "cloth", "blanket")[k % 3], seed=k % 7,
                                  frame_index=k) for k in range(200)]
    stats = ImageStats.from_images(train)
    frame = render_gripper_image([3.0, -2.0, -4.0, 0.0, 0.0, 0.1], 0.06, holding="cloth", seed=99, frame_index=3)
    with_stats, absolute = ImageChecker(stats), ImageChecker(None)
    assert with_stats.check(frame) is None and absolute.check(frame) is None
    h, w = resized_size(*frame.shape[:2])
    rows: dict[str, Callable[[], object]] = {
        "image check, training statistics": lambda: with_stats.check(frame),
        "image check, absolute only": lambda: absolute.check(frame),
        "ref: cv2.resize -> 80x60 INTER_AREA": lambda: cv2.resize(frame, (80, 60), interpolation=cv2.INTER_AREA),
        f"ref: cv2.resize -> {w}x{h} INTER_LINEAR": lambda: cv2.resize(frame, (w, h), interpolation=cv2.INTER_LINEAR),
    }
    per_batch = max(1, args.calls // 20)
    samples: dict[str, list[float]] = {k: [] for k in rows}
    for fn in rows.values():  # warm up
        _time_batch(fn, 200)
    for _ in range(args.rounds):
        for name, fn in rows.items():
            samples[name] += [_time_batch(fn, per_batch) for _ in range(20)]
    threads = cv2.getNumThreads()
    print(f"CPU: {cpu_model()}, {os.cpu_count()} cores (OpenCV {cv2.__version__}, {threads} OpenCV threads)")
    print(f"frame {frame.shape[1]}x{frame.shape[0]} BGR uint8; statistics from {stats.n_images} simulated frames")
    for name, s in samples.items():
        print(f"{name:40s} median {np.median(s):7.1f} us  p99 {np.percentile(s, 99):7.1f} us")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_image_check", main))
