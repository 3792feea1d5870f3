"""Trace one task trial on VFTS-Net: the true wrench beside the network's raw estimate, frame by frame.

    python examples/trace_trial.py --checkpoint runs/synth_tendon/vfts/best.pt --task forearm
        [--onnx runs/synth_tendon/vfts/frames.onnx] [--trial 0] [--seed 0] [--seconds 1.5] [--every 3]

Runs trial ``--trial`` of ``--task`` on the simulated Stretch as ``vfts-tasks --estimator vfts``
does (the checkpoint's gripper on the camera, each estimate delivered one camera frame after its
capture), records the true sensor-frame wrench and the newest raw (unfiltered, untared)
estimate after every physics step, and prints how the skill ended, the RMS difference per axis
over the trial, and the last ``--seconds`` of the trace (every ``--every``-th step), to see
where a learned estimate and the truth part.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot_io.util.cli import OneLineParser, nonneg_int, positive_float, positive_int, run_script  # noqa: E402
from robot_io.specs import CAMERA_RATE_HZ

from estimator.model.checkpoint import load_checkpoint  # noqa: E402
from estimator.deployment.live import LiveConfig, VisualWrenchSensor  # noqa: E402
from skills.harness.trials import TASKS, TrialSettings, make_robot, run_skill  # noqa: E402

AXES = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="trace_trial", description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", type=Path, required=True, help="the VFTS-Net checkpoint whose estimates are traced")
    ap.add_argument("--onnx", type=Path, default=None, help="ONNX model from vfts-export (else torch)")
    ap.add_argument("--task", choices=TASKS, default="forearm", help="the task to run")
    ap.add_argument("--trial", type=nonneg_int, default=0, help="the trial number (its scene)")
    ap.add_argument("--seed", type=nonneg_int, default=0, help="base seed of the trial")
    ap.add_argument("--seconds", type=positive_float, default=1.5, help="how much of the trace's end to print (s)")
    ap.add_argument("--every", type=positive_int, default=3, help="print every n-th physics step")
    args = ap.parse_args(argv)
    if not args.checkpoint.is_file():
        ap.error(f"no checkpoint at {args.checkpoint}")
    _, meta = load_checkpoint(args.checkpoint)
    robot = make_robot(args.task, args.trial, TrialSettings(seed=args.seed, gripper=meta.gripper))
    config = LiveConfig(backend="onnx" if args.onnx else "torch", onnx_path=str(args.onnx) if args.onnx else None,
                        delivery_delay=1 / CAMERA_RATE_HZ)
    sensor = VisualWrenchSensor.from_checkpoint(robot, args.checkpoint, config, clock=robot.now)
    trace: list[tuple[float, np.ndarray, np.ndarray]] = []

    def record(r: object) -> None:
        est = sensor.read()
        if est is not None and est.raw is not None:
            trace.append((robot.now(), robot.true_wrench("sensor"), np.asarray(est.raw, float)))

    robot.add_observer(record)
    result = run_skill(args.task, robot, sensor)
    print(f"{args.task} trial {args.trial}: success {result.success}, reason {result.reason}"
          + (f" ({result.metrics['error']})" if "error" in result.metrics else ""))
    if not trace:
        print("no estimate was read")
        return 1
    t = np.array([x[0] for x in trace])
    true = np.array([x[1] for x in trace])
    est = np.array([x[2] for x in trace])
    rms = np.sqrt(np.mean((est - true) ** 2, axis=0))
    print("RMS estimate - truth over the trial: " + ", ".join(f"{a} {v:.3f}" for a, v in zip(AXES, rms)))
    print(f"last {args.seconds:g} s (N, N·m, sensor frame):")
    print("t (s)  | true " + " ".join(f"{a:>6}" for a in AXES) + " | estimate " + " ".join(f"{a:>6}" for a in AXES))
    for i in np.flatnonzero(t >= t[-1] - args.seconds)[:: max(1, args.every)]:
        print(f"{t[i]:6.2f} |      " + " ".join(f"{v:6.2f}" for v in true[i]) + " |          "
              + " ".join(f"{v:6.2f}" for v in est[i]))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script("trace_trial", main))
