"""Speed of the simulated eye-in-hand camera against VFTS-Net inference, on this CPU.

Run: python benchmarks/bench_render.py [--frames 300] [--threads 2] [--gripper tendon]
                                       [--environment bed_sheets]

Prints the CPU model, the median time per 640x480 frame of
:func:`robot_io.sim.camera.render_gripper_image` with nuisance (light, colour cast, noise,
a held cloth's fold) without and with JPEG encoding (quality 95, as the dataset writer),
and, in the same run, the median fp32 inference time of VFTS-Net (``VFTSNet().eval()``,
``torch.no_grad``, one (1, 3, 224, 224) float32 tensor, after warm-up runs, with
``torch.set_num_threads(threads)``), and the ratios. Goal: rendering with nuisance takes at
most a sixth of inference, so a synthetic data set or a simulated live run is bound by the
network. The JPEG row is shown for reference: the dataset writer pays that encoding anyway.
Every frame has a different wrench, aperture and frame index, so no frame is served from a cache
(the background texture is cached per environment and size, as in use).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from robot_io.util.cli import OneLineParser, positive_int, run_script  # noqa: E402

from _common import cpu_model  # noqa: E402

import numpy as np  # noqa: E402

from robot_io.sim.backgrounds import ENVIRONMENTS  # noqa: E402
from robot_io.sim.camera import CAMERA_GRIPPERS, SimCameraConfig, render_gripper_image  # noqa: E402

GOAL_RATIO = 1.0 / 6.0


def time_render(config: SimCameraConfig, n: int, seed: int = 0) -> float:
    """Median seconds per 640x480 frame over ``n`` frames of varying wrench and aperture."""
    rng = np.random.default_rng(seed)
    wrenches = np.concatenate([rng.uniform(-10, 10, (n, 3)), rng.uniform(-0.6, 0.6, (n, 3))], axis=1)
    apertures = rng.uniform(0.0, 0.12, n)
    holdings = (None, "cloth", "blanket", "rigid")
    render_gripper_image(wrenches[0], apertures[0], config=config)  # build the cached background
    times = []
    for k in range(n):
        t0 = time.perf_counter()
        render_gripper_image(wrenches[k], apertures[k], holding=holdings[k % 4], seed=seed, frame_index=k,
                             config=config)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def time_inference(n: int, threads: int, warmup: int = 5) -> float:
    """Median seconds of one fp32 VFTS-Net forward pass on a (1, 3, 224, 224) tensor."""
    import torch

    from estimator.model.net import VFTSNet

    torch.set_num_threads(threads)
    net = VFTSNet().eval()
    x = torch.rand(1, 3, 224, 224, dtype=torch.float32, generator=torch.Generator().manual_seed(0))
    times = []
    with torch.no_grad():
        for _ in range(warmup):
            net(x)
        for _ in range(n):
            t0 = time.perf_counter()
            net(x)
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="bench_render", description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=positive_int, default=300, help="rendered frames per setting")
    ap.add_argument("--inferences", type=positive_int, default=20, help="timed forward passes")
    ap.add_argument("--threads", type=positive_int, default=2, help="torch threads")
    ap.add_argument("--gripper", default="tendon", choices=CAMERA_GRIPPERS, help="the gripper the frames show")
    ap.add_argument("--environment", default="bed_sheets", choices=ENVIRONMENTS, help="the background of the frames")
    args = ap.parse_args(argv)
    if args.frames < 1 or args.inferences < 1 or args.threads < 1:
        ap.error("--frames, --inferences and --threads must be >= 1")
    print(f"CPU: {cpu_model()}")
    print(f"gripper {args.gripper}, environment {args.environment}, {args.frames} frames per setting, "
          f"torch threads {args.threads}\n")
    base = SimCameraConfig(gripper=args.gripper, environment=args.environment, nuisance=True)
    rows = [
        ("render, nuisance", time_render(base, args.frames)),
        ("render, nuisance + JPEG 95", time_render(SimCameraConfig(**{**base.to_dict(), "jpeg_quality": 95}),
                                                   args.frames)),
    ]
    infer = time_inference(args.inferences, args.threads)
    print(f"{'what':<30} {'ms/frame':>9} {'/ inference':>12}")
    print("-" * 53)
    for name, sec in rows:
        print(f"{name:<30} {1e3 * sec:9.2f} {sec / infer:12.3f}")
    print(f"{'VFTS-Net fp32 inference':<30} {1e3 * infer:9.2f} {1.0:12.3f}")
    ratio = rows[0][1] / infer
    print(f"\nratio render / inference {ratio:.3f} (goal <= 1/6 = {GOAL_RATIO:.3f}): "
          f"{'GOAL MET' if ratio <= GOAL_RATIO else 'GOAL MISSED'}; with JPEG {rows[1][1] / infer:.3f} "
          f"(the encode and decode a recorder or the dataset writer pays anyway)")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script("bench_render", main))
