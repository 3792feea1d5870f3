"""Scripted task trials on the simulated Stretch, summarized like the paper's Tables II and III.

Runs N trials per task (default 10, as the paper) on MockStretch with seeded, randomized scenes
(bed height, blanket placement, limb pose and radius), writes one JSON line per trial to a log
file, and prints successes/trials for the two blanket tasks and the mean cleaned area for the
forearm and the thigh.

    python examples/run_tasks.py [--trials 10] [--tasks grasp,cover,forearm,thigh]
                                 [--seed 0] [--noise-scale 1.0] [--latency-frames 2]
                                 [--log logs/tasks.jsonl] [--estimator sim] [--robot mock]

``--estimator sim`` (default) reads the simulated VFTS-like sensor; ``--estimator vfts
--checkpoint PATH`` runs VFTS-Net on the simulated camera's frames (``--backend torch|onnx``,
``--onnx PATH``). ``--robot`` takes only ``mock`` until the stretch_body adapter lands.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from skills.trials import TASKS, TrialSettings, format_summary, run_trial, summarize


def _progress(done: int, total: int, started: float, label: str) -> None:
    width = 30
    filled = int(width * done / total)
    rate = done / max(time.perf_counter() - started, 1e-9)
    eta = (total - done) / rate if rate > 0 else 0.0
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label:<12} eta {eta:4.0f} s")
    sys.stderr.flush()


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description="Scripted VFTS task trials on the simulated Stretch.")
    parser.add_argument("--trials", type=int, default=10, help="trials per task (paper: 10)")
    parser.add_argument("--tasks", default=",".join(TASKS), help=f"comma-separated subset of {','.join(TASKS)}")
    parser.add_argument("--seed", type=int, default=0, help="base seed of the scenes and sensors")
    parser.add_argument("--noise-scale", type=float, default=1.0, help="simulated sensor error, times the paper's test-set error")
    parser.add_argument("--latency-frames", type=int, default=None, help="estimate latency in camera frames (default 2)")
    parser.add_argument("--log", type=Path, default=Path("logs/tasks.jsonl"), help="JSON-lines log, one line per trial")
    parser.add_argument("--estimator", choices=["sim", "vfts"], default="sim",
                        help="wrench source: the simulated VFTS-like sensor, or VFTS-Net on the simulated camera")
    parser.add_argument("--checkpoint", type=Path, default=None, help="VFTS-Net checkpoint (with --estimator vfts)")
    parser.add_argument("--backend", choices=["torch", "onnx"], default="torch", help="inference backend (--estimator vfts)")
    parser.add_argument("--onnx", type=Path, default=None, help="ONNX model from vfts-export (--backend onnx)")
    parser.add_argument("--robot", choices=["mock"], default="mock", help="robot: the simulated Stretch")
    args = parser.parse_args(argv)
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    unknown = [t for t in tasks if t not in TASKS]
    if unknown:
        parser.error(f"unknown task(s) {', '.join(unknown)}; choose from {', '.join(TASKS)}")
    if args.trials < 1:
        parser.error("--trials must be at least 1")
    if args.noise_scale < 0:
        parser.error("--noise-scale must be >= 0")
    if args.estimator == "vfts" and args.checkpoint is None:
        parser.error("--estimator vfts needs --checkpoint PATH")
    if args.checkpoint is not None and not args.checkpoint.is_file():
        parser.error(f"checkpoint not found: {args.checkpoint}")
    args.tasks = tasks
    return args


def _sensor_factory(args: argparse.Namespace):
    """None for the simulated sensor; else a builder of VFTS-Net on each trial's camera."""
    if args.estimator == "sim":
        return None
    from estimator.live import LiveConfig, VisualWrenchSensor  # torch only when asked for

    config = LiveConfig(backend=args.backend, onnx_path=str(args.onnx) if args.onnx else None)
    return lambda robot: VisualWrenchSensor.from_checkpoint(robot, args.checkpoint, config, clock=robot.now)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    sensor = _sensor_factory(args)
    settings = TrialSettings(noise_scale=args.noise_scale, latency_frames=args.latency_frames, seed=args.seed)
    args.log.parent.mkdir(parents=True, exist_ok=True)
    jobs = [(task, i) for task in args.tasks for i in range(args.trials)]
    records = []
    started = time.perf_counter()
    # append, so an earlier run's log is never lost; each line says its settings
    with args.log.open("a", encoding="utf-8") as log:
        for n, (task, i) in enumerate(jobs):
            _progress(n, len(jobs), started, task)
            rec = run_trial(task, i, settings, sensor)
            rec["estimator"] = args.estimator
            records.append(rec)
            log.write(json.dumps(rec, allow_nan=False) + "\n")
            log.flush()
        _progress(len(jobs), len(jobs), started, "done")
    sys.stderr.write("\n")
    wall = time.perf_counter() - started
    print(format_summary(summarize(records)))
    print(f"\n{len(jobs)} trials at noise scale {args.noise_scale:g} (seed {args.seed}) in {wall:.1f} s wall; log: {args.log}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
