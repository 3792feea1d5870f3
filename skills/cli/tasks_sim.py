"""``vfts-tasks`` on the simulated Stretch: VFTS-Net's set-up (its gripper, its latency) and the
trials run one by one, each record logged before the next trial starts.

With ``--estimator vfts`` the simulated clock stands still while the network runs, so each
estimate is held back by whole camera frames (:data:`robot_io.specs.CAMERA_RATE_HZ`): the
latency given, or the inference time measured here on one simulated frame (:func:`prepare_vfts`).
"""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING, Callable

from skills.harness.trials import run_trial

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.cli import progress_bar
from skills.cli.tasks_log import Job, keep, log_for_append, run_fields
from skills.cli.tasks_options import about, fail, logged_config, safety_of, settings_of

if TYPE_CHECKING:
    from estimator.deployment.live import VisualWrenchSensor
    from robot_io.sim import MockStretch

__all__ = ["prepare_vfts", "run_jobs", "sensor_factory"]


def sensor_factory(args: argparse.Namespace) -> Callable[[MockStretch], VisualWrenchSensor] | None:
    """None for the simulated sensor; else a builder of VFTS-Net on each trial's camera."""
    if args.estimator == "sim":
        return None
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor  # torch only when asked for

    if args.latency_frames is None:
        prepare_vfts(args)
    config = LiveConfig(backend=args.backend, onnx_path=str(args.onnx) if args.onnx else None,
                        delivery_delay=args.latency_frames / CAMERA_RATE_HZ)
    return lambda robot: VisualWrenchSensor.from_checkpoint(robot, args.checkpoint, config, clock=robot.now)


def prepare_vfts(args: argparse.Namespace) -> None:
    """Read the checkpoint's gripper and, unless ``--latency-frames`` was given, measure the
    inference time on one simulated frame and turn it into whole camera frames of latency.

    A checkpoint or ONNX model that cannot be read, or a ``--gripper`` other than the
    checkpoint's, is one line on stderr and exit status 2 (before any trial runs).
    """
    from estimator.deployment.backends import make_backend
    from estimator.model.checkpoint import load_checkpoint
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor, inference_seconds, simulated_delay
    from skills.harness.trials import make_robot

    try:
        _, meta = load_checkpoint(args.checkpoint)
    except (OSError, ValueError) as exc:
        fail(about("--checkpoint", args.checkpoint, exc))
    requested = getattr(args, "requested_gripper", None)
    if requested is not None and requested != meta.gripper:
        fail(f"--gripper {requested} but {args.checkpoint} was trained on the "
             f"{meta.gripper} gripper; drop --gripper (the checkpoint's is used)")
    if args.backend == "onnx":  # read now, not in the first trial
        try:
            make_backend("onnx", onnx_path=args.onnx)
        except (ImportError, OSError, ValueError) as exc:
            fail(about("--onnx", args.onnx, exc))
    args.gripper = meta.gripper
    if args.latency_frames is None:
        robot = make_robot(args.tasks[0], 0, settings_of(args))
        probe = VisualWrenchSensor.from_checkpoint(
            robot, args.checkpoint, LiveConfig(backend=args.backend, onnx_path=str(args.onnx) if args.onnx else None),
            clock=robot.now)
        seconds = inference_seconds(probe, robot.get_frame().image)
        args.inference_ms = 1000.0 * seconds
        args.latency_frames = simulated_delay(seconds, CAMERA_RATE_HZ)


def run_jobs(args: argparse.Namespace, todo: list[Job], records: dict[Job, dict[str, object]]) -> None:
    """Run ``todo``, appending each record to the log (durably) and to ``records``; the
    progress bar on stderr is drawn only on a terminal (:func:`robot_io.util.cli.progress_bar`)."""
    sensor = sensor_factory(args)
    settings = settings_of(args)
    safety = safety_of(args)
    fields = {**run_fields(args), "config": logged_config(args)}
    fd = log_for_append(args.log)
    try:
        with progress_bar(len(todo), "trial") as bar:
            for task, i in todo:
                bar.set_description(task)
                rec = {**run_trial(task, i, settings, sensor, safety=safety), **fields}
                keep(fd, records, (task, i), rec)
                bar.update()
    finally:
        os.close(fd)
