"""``vfts-tasks --robot stretch``: the trials on the real Stretch, with the Net F/T or VFTS-Net on
the gripper's camera as the wrench source, opened and closed as one rig
(:class:`robot_io.rig.Rig`).

The robot is stopped on any error and on Ctrl-C: the rig's exit stops it and ends the
stretch_body session, then closes the wrench source. A device that cannot be opened is one line
naming the option that chose it (``--estimator netft``, ``--camera``, ``--checkpoint``,
``--robot stretch``) and exit status 2, the devices opened before it closed.
"""

from __future__ import annotations

import argparse
import os

from skills.harness.robot_trials import CLEANING_TASKS, default_prompt, run_robot_trial

from robot_io.rig import Rig
from robot_io.wrench import WrenchSource
from skills.cli.tasks_log import Job, keep, log_for_append, run_fields
from skills.cli.tasks_options import about, fail, logged_config, netft_host, safety_of

__all__ = ["run_robot_jobs"]


def _open_wrench_source(args: argparse.Namespace, rig: Rig) -> tuple[WrenchSource, str]:
    """The real robot's wrench source, started on ``rig`` (the Net F/T, or the camera with
    VFTS-Net on it): (source, label for the log). A source that cannot start is one line, exit 2."""
    if args.estimator == "netft":
        from robot_io.netft import NetFTError

        try:
            client = rig.open_netft(netft_host(args))  # reads the box's counts per unit and units, then streams
        except (NetFTError, TimeoutError, ValueError) as exc:
            fail(f"--estimator netft: {exc}")
        print(f"netft: {client.scaling.describe()}", flush=True)
        return client, f"netft {client.config.address}"
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor
    from robot_io.usb_camera import CameraError

    try:
        camera = rig.open_camera(args.camera)
    except (CameraError, ImportError, ValueError) as exc:
        fail(f"--camera {args.camera}: {exc}")
    config = LiveConfig(backend=args.backend, onnx_path=str(args.onnx) if args.onnx else None)
    try:
        sensor = VisualWrenchSensor.from_checkpoint(camera, args.checkpoint, config, clock=camera.clock)
    except (OSError, ValueError, ImportError) as exc:
        fail(about("--checkpoint", args.checkpoint, exc))
    rig.callback(sensor.stop)
    sensor.start()
    return sensor, f"vfts {args.backend} on {camera.name}"


def run_robot_jobs(args: argparse.Namespace, todo: list[Job], records: dict[Job, dict[str, object]]) -> None:
    """Run ``todo`` on the real Stretch, one record per trial appended to the log (durably) and
    to ``records``; the robot is stopped on any error and on Ctrl-C (the rig's exit)."""
    from robot_io.types import DriverError, RobotConnectionError

    fields = {**run_fields(args), "config": logged_config(args)}
    safety = safety_of(args)
    prompt = None if args.yes else default_prompt
    fd = log_for_append(args.log)
    try:
        with Rig() as rig:
            sensor, label = _open_wrench_source(args, rig)
            try:
                driver = rig.open_driver(wrench_sensor=sensor)
            except (RobotConnectionError, DriverError) as exc:
                fail(f"--robot stretch: {exc}")
            args.robot_label = f"the {driver.model_name} over stretch_body with {label}"
            print(f"robot: {args.robot_label}", flush=True)
            for task, i in todo:
                plan = args.wipe_plan if task in CLEANING_TASKS else None
                rec = {**run_robot_trial(task, i, driver, sensor, plan=plan, prompt=prompt, wrench_source=label,
                                         safety=safety), **fields}
                keep(fd, records, (task, i), rec)
                result = rec["result"]
                print(f"{task} trial {i}: {'success' if result['success'] else 'failure'} ({result['reason']}), "
                      "the skill's own verdict", flush=True)
    finally:
        os.close(fd)
