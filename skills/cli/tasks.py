"""Scripted task trials on the simulated Stretch, summarized like the paper's Tables II and III.

Runs N trials per task (default 10, as the paper) on MockStretch with seeded, randomized scenes
(bed height, blanket placement, limb pose and radius), writes one JSON line per trial to a log
file, and prints successes/trials for the two blanket tasks and the mean cleaned area for the
forearm and the thigh.

    vfts-tasks [--config trials.yaml] [--trials 10] [--tasks grasp,cover,forearm,thigh]
                                 [--seed 0] [--noise-scale 1.0] [--latency-frames 2]
                                 [--log logs/tasks.jsonl] [--resume]
                                 [--estimator sim] [--robot mock]
    vfts-tasks --robot stretch --estimator netft|vfts [--checkpoint PATH] [--camera DEVICE]
                                 [--netft-host 192.168.1.1] [--tasks grasp] [--plan plan.yaml] [--yes]

``--estimator sim`` (default) reads the simulated VFTS-like sensor; ``--estimator vfts
--checkpoint PATH`` runs VFTS-Net on the simulated camera's frames (``--backend torch|onnx``,
``--onnx PATH``), with the Kalman filter on and the camera showing the checkpoint's gripper.
The simulated clock stands still while the network runs, so each estimate is held back until
``--latency-frames`` camera frames after its frame's capture time; by default that is the
inference time measured on this machine at start-up, rounded up to whole frames (at least one),
and the run says what it measured. ``--beside-sim`` then also runs the same trials on the
simulated sensor (or takes them from the log) and prints both tables side by side.

``--robot stretch`` runs the skills on the real Stretch over stretch_body
(:class:`robot_io.stretch.StretchBodyDriver`; ``HELLO_FLEET_PATH``/``HELLO_FLEET_ID`` and the
fleet directory are checked first, then stretch_body is imported) with the wrench source of
``--estimator vfts --checkpoint PATH`` (VFTS-Net on the gripper's USB camera, ``--camera
DEVICE``, default 0) or ``--estimator netft`` (the ATI Net F/T at ``--netft-host``, default
192.168.1.1, its counts per unit and units read from the box's netftapi2.xml and printed);
``--estimator sim`` is refused there. A cleaning task needs ``--plan FILE`` (a
YAML wipe plan, :meth:`skills.wipe_plan.WipePlan.from_yaml`; one limb per run). Before each
trial the operator sets the scene up and presses Enter (``--yes`` skips the wait). There is no
judge: each record logs ``judged`` null and ``verdict`` ``"skill"`` (the skill's own verdict
is the trial's success; simulated records say ``"world"``), the robot's ``model`` and the
``wrench_source``, and the summary says so. The robot is stopped on any error and on Ctrl-C.
See docs/hardware.md.

``--config FILE`` reads a trials config (:class:`skills.harness.trials.TrialsConfig`, YAML, keys as
the options with underscores; unknown keys and wrong types are refused by name); options on
the command line override it. Every record logs the run's resolved config under ``config``
(all but the log's path; with ``--estimator vfts`` its ``noise_scale`` null, as the record's,
and its ``latency_frames`` the latency VFTS-Net's estimates had): written to a YAML file, it
repeats the run.

A mistake in the options, or in the files they name (a config, a checkpoint or ONNX model
that is missing or unreadable, a log that cannot be written), is one line on stderr
(``vfts-tasks: ...``) and exit status 2, before any trial runs. The options are checked by the
config's own checks (:meth:`~skills.harness.trials.TrialsConfig.check_run`), which the message names
as the options: a task named twice, an empty task list, a negative or non-finite number, and
``--onnx`` without ``--backend onnx`` are refused, never ignored.

The log (:mod:`skills.harness.trial_log`) is appended to, never overwritten. Each finished trial's
record is written as one complete line in a single write and fsynced before the next trial
starts, so a run killed at any point (Ctrl-C, SIGKILL, a crash) keeps every finished trial.
Besides :func:`~skills.harness.trials.run_trial`'s fields (``seed`` there is the trial's derived
seed) each record says the run's settings: ``base_seed``, ``estimator``, ``checkpoint``,
``backend`` and ``onnx`` (the last three null with ``--estimator sim``) and ``robot``. When
the log exists, a partial last line left by a kill during a write is cut off first (reported
on stderr; if only its newline is missing, the newline is added instead); complete lines are
never rewritten. A file that is no trial log (notes, another program's JSON lines), or one that
would need its tail cut while a complete line in it is not a trial record, is refused in one
line and left as it is (:func:`skills.harness.trial_log.check_trial_log`).

``--noise-scale`` is accepted in [0, 100] and ``--latency-frames`` in [0, 30]; an option given
twice with different values, and ``--checkpoint`` or ``--backend onnx`` without ``--estimator
vfts``, are refused (docs/errors.md).

Ctrl-C abandons the trial in progress (its robot is simulated), says on stderr how many
trials this run logged and that ``--resume`` continues, and exits with code 130.

``--resume`` reads the log and runs only the requested trials it lacks with the same settings
(base seed, noise scale (the simulated sensor's only; logged as null for VFTS-Net), latency
frames, estimator, and with ``--estimator vfts`` the checkpoint, backend and ONNX paths); records of other settings do not count, and a trial
logged twice counts once (records from before ``base_seed`` was logged match by their derived
seed). The summary then covers all requested trials, the logged and the
new ones. Corrupt lines are reported on stderr with their line number and skipped. ``--resume``
with no log yet says so and starts fresh.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import threading
import time
from contextlib import ExitStack, contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Iterator, NoReturn

from skills.harness.trial_log import (
    NotATrialLog,
    append_record,
    completed_trials,
    open_for_append,
    read_log,
    repair_tail,
    settings_match,
)
from skills.harness.trials import TASKS, TrialsConfig, TrialSettings, format_summary, noise_range, run_trial, summarize
from skills.harness.robot_trials import CLEANING_TASKS, default_prompt, run_robot_trial

from robot_io.util.cli import EXIT_USAGE, OneLineParser, fail, run_script, say
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.validation import check_output_file

#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130

Job = tuple[str, int]


def _progress(done: int, total: int, started: float, label: str) -> None:
    width = 30
    filled = int(width * done / total) if total else width
    rate = done / max(time.perf_counter() - started, 1e-9)
    eta = (total - done) / rate if rate > 0 else 0.0
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label:<12} eta {eta:4.0f} s")
    sys.stderr.flush()


def _warn(message: str) -> None:
    say("vfts-tasks", message)


def _fail(message: str) -> NoReturn:
    """Say ``message`` on one line of stderr (``vfts-tasks: ...``) and exit with :data:`EXIT_USAGE`."""
    fail("vfts-tasks", message)


def _as_options(message: str) -> str:
    """A :class:`~skills.harness.trials.TrialsConfig` message with its fields named as the options
    (``TrialsConfig.noise_scale`` -> ``--noise-scale``); an option always has a value, so "or
    None" is left out of what it expects."""
    text = re.sub(r"TrialsConfig\.(\w+)", lambda m: "--" + m.group(1).replace("_", "-"), message)
    return text.replace(" or None, got ", ", got ")


def _about(option: str, path: Path, exc: BaseException) -> str:
    """``exc``'s message, headed by the option (and its path unless the message names it)."""
    text = str(exc)
    return f"{option}: {text}" if str(path) in text else f"{option} {path}: {text}"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = OneLineParser(prog="vfts-tasks", description="Scripted VFTS task trials on the simulated Stretch (or a real one: --robot stretch).")
    parser.add_argument("--config", type=Path, default=None,
                        help="a trials config (YAML; keys as these options, with underscores: trials, tasks, seed, "
                             "noise_scale, ...); options given here override it. Each log record holds the run's "
                             "resolved config under 'config'")
    parser.add_argument("--trials", type=int, default=10, help="trials per task (paper: 10)")
    parser.add_argument("--tasks", default=",".join(TASKS),
                        help=f"comma-separated subset of {','.join(TASKS)}, each named once")
    parser.add_argument("--seed", type=int, default=0, help="base seed of the scenes and sensors")
    parser.add_argument("--noise-scale", type=float, default=1.0, help="simulated sensor error, times its default (the paper's per-axis "
                             "error, RMSE_F 1.688 N as RMS over the axes; 0.577 is the earlier default)")
    parser.add_argument("--latency-frames", type=int, default=None, help="estimate latency in camera frames (default 2)")
    parser.add_argument("--log", type=Path, default=Path("logs/tasks.jsonl"), help="JSON-lines log, one line per trial (appended to)")
    parser.add_argument("--resume", action="store_true",
                        help="run only the trials the log lacks for these settings; summarize all of them")
    parser.add_argument("--estimator", choices=["sim", "vfts", "netft"], default="sim",
                        help="wrench source: the simulated VFTS-like sensor, VFTS-Net on the (simulated or, with "
                             "--robot stretch, the gripper's) camera, or the ATI Net F/T (--robot stretch)")
    parser.add_argument("--checkpoint", type=Path, default=None, help="VFTS-Net checkpoint (with --estimator vfts)")
    parser.add_argument("--backend", choices=["torch", "onnx"], default="torch", help="inference backend (--estimator vfts)")
    parser.add_argument("--onnx", type=Path, default=None, help="ONNX model from vfts-export (--backend onnx)")
    parser.add_argument("--beside-sim", action="store_true",
                        help="with --estimator vfts: also run (or resume) the same trials on the simulated sensor and print both")
    parser.add_argument("--robot", choices=["mock", "stretch"], default="mock",
                        help="robot: the simulated Stretch, or the real one over stretch_body (the skill's own verdict "
                             "is the trial's; see docs/hardware.md)")
    parser.add_argument("--plan", type=Path, default=None,
                        help="with --robot stretch and a cleaning task: the wipe plan (YAML: limb, and lines or across; "
                             "odometry frame, m)")
    parser.add_argument("--camera", type=_device, default=None,
                        help="with --robot stretch --estimator vfts: the gripper camera (index or /dev path; default 0)")
    parser.add_argument("--netft-host", default=None,
                        help="with --estimator netft: the Net F/T's address (default 192.168.1.1)")
    parser.add_argument("--yes", action="store_true",
                        help="with --robot stretch: do not wait for Enter before each trial (the scene is set up already)")
    parser.add_argument("--gripper", choices=["tendon", "pneumatic"], default=None,
                        help="the simulated gripper: its camera look and its error figures on the simulated sensor "
                             "(default tendon; with --estimator vfts, the checkpoint's)")
    known, _ = parser.parse_known_args(argv)
    if known.config is not None:
        try:
            cfg = TrialsConfig.from_yaml(known.config)
        except (OSError, ValueError, TypeError) as exc:
            _fail(_about("--config", known.config, exc))
        parser.set_defaults(**_defaults_from(cfg))
    args = parser.parse_args(argv)
    args.tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    try:  # the config's checks, once, with its fields named as the options
        config_of(args).check_run()
    except ValueError as exc:
        _fail(_as_options(str(exc)))
    if args.estimator == "vfts" and args.noise_scale != 1.0 and not args.beside_sim:
        _fail("--noise-scale scales the simulated sensor's error; with --estimator vfts it applies only to "
              "the simulated-sensor run beside it (--beside-sim)")
    if args.onnx is not None and not args.onnx.is_file():
        _fail(f"ONNX model not found: {args.onnx}")
    if args.checkpoint is not None and not args.checkpoint.is_file():
        _fail(f"checkpoint not found: {args.checkpoint}")
    if args.backend != "torch" and args.estimator != "vfts":
        _fail(f"--backend {args.backend} is read only by --estimator vfts (the simulated sensor and the Net F/T "
              "run no network)")
    if args.robot == "stretch":
        _check_real_robot(args)
    elif args.yes:
        _fail("--yes skips the operator's wait before each trial of --robot stretch; the simulated robot has none")
    if args.beside_sim and args.estimator != "vfts":
        _fail("--beside-sim compares VFTS-Net with the simulated sensor; give --estimator vfts")
    args.requested_gripper = args.gripper
    args.gripper = args.gripper or "tendon"
    args.inference_ms = None
    try:
        check_output_file(args.log, "--log", "--log folder")
    except ValueError as exc:
        _fail(str(exc))
    return args


def _device(text: str) -> int | str:
    """A camera device as ``--camera`` takes it: an index (``3``) or a path."""
    return int(text) if text.isdigit() else text


def _check_real_robot(args: argparse.Namespace) -> None:
    """What ``--robot stretch`` needs before anything opens: the plan file readable and valid,
    the fleet setup and stretch_body importable (one line, exit 2, naming what is missing)."""
    import importlib.util

    from robot_io.stretch import fleet_directory
    from robot_io.types import RobotConnectionError
    from skills.wipe_plan import WipePlan

    if args.beside_sim:
        _fail("--beside-sim runs the simulated sensor beside VFTS-Net on the simulated robot; not with --robot stretch")
    args.wipe_plan = None
    if args.plan is not None:
        try:
            args.wipe_plan = WipePlan.from_yaml(args.plan)
        except (OSError, ValueError, TypeError) as exc:
            _fail(_about("--plan", args.plan, exc))
    try:
        fleet_directory()
    except RobotConnectionError as exc:
        _fail(f"--robot stretch: {exc}")
    try:
        found = importlib.util.find_spec("stretch_body") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        _fail("--robot stretch: stretch_body is not installed in this Python (pip install 'vfts-skills[stretch]'; "
              "it needs libusb and portaudio from the OS)")


def _defaults_from(cfg: TrialsConfig) -> dict[str, object]:
    """A trials config as the parser's defaults (the options' own types)."""
    values = cfg.to_dict()
    values["tasks"] = ",".join(cfg.tasks)
    if values["noise_scale"] is None:  # what a VFTS-Net run logs: the simulated sensor's default
        values["noise_scale"] = 1.0
    values["log"] = Path(cfg.log)
    for key in ("checkpoint", "onnx", "plan"):
        values[key] = Path(values[key]) if values[key] is not None else None
    return values


def config_of(args: argparse.Namespace) -> TrialsConfig:
    """The run's trials config as requested (its values checked as the config checks them)."""
    return TrialsConfig(
        trials=args.trials, tasks=tuple(args.tasks), seed=args.seed, noise_scale=args.noise_scale,
        latency_frames=args.latency_frames, gripper=getattr(args, "requested_gripper", None),
        estimator=args.estimator, checkpoint=_path_field(args.checkpoint), backend=args.backend,
        onnx=_path_field(args.onnx), log=str(args.log), robot=args.robot, plan=_path_field(args.plan),
        camera=args.camera, netft_host=args.netft_host,
    )


def logged_config(args: argparse.Namespace) -> dict[str, object]:
    """The run's resolved config as each record logs it under ``config`` (what ``--config``
    reads back to repeat it): all but the log's path, and with ``--estimator vfts`` the noise
    scale null, as the record's own ``noise_scale`` (the simulated sensor's error does not apply;
    the latency is the one VFTS-Net's estimates were delivered with, measured or given)."""
    cfg = config_of(args)
    if args.estimator != "sim":
        cfg = replace(cfg, noise_scale=None)
    return {k: v for k, v in cfg.to_dict().items() if k != "log"}


def _sensor_factory(args: argparse.Namespace):
    """None for the simulated sensor; else a builder of VFTS-Net on each trial's camera."""
    if args.estimator == "sim":
        return None
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor  # torch only when asked for

    if args.latency_frames is None:
        _prepare_vfts(args)
    config = LiveConfig(backend=args.backend, onnx_path=str(args.onnx) if args.onnx else None,
                        delivery_delay=args.latency_frames / CAMERA_RATE_HZ)
    return lambda robot: VisualWrenchSensor.from_checkpoint(robot, args.checkpoint, config, clock=robot.now)


def _prepare_vfts(args: argparse.Namespace) -> None:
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
        _fail(_about("--checkpoint", args.checkpoint, exc))
    requested = getattr(args, "requested_gripper", None)
    if requested is not None and requested != meta.gripper:
        _fail(f"--gripper {requested} but {args.checkpoint} was trained on the "
              f"{meta.gripper} gripper; drop --gripper (the checkpoint's is used)")
    if args.backend == "onnx":  # read now, not in the first trial
        try:
            make_backend("onnx", onnx_path=args.onnx)
        except (ImportError, OSError, ValueError) as exc:
            _fail(_about("--onnx", args.onnx, exc))
    args.gripper = meta.gripper
    if args.latency_frames is None:
        robot = make_robot(args.tasks[0], 0, _settings(args))
        probe = VisualWrenchSensor.from_checkpoint(
            robot, args.checkpoint, LiveConfig(backend=args.backend, onnx_path=str(args.onnx) if args.onnx else None),
            clock=robot.now)
        seconds = inference_seconds(probe, robot.get_frame().image)
        args.inference_ms = 1000.0 * seconds
        args.latency_frames = simulated_delay(seconds, CAMERA_RATE_HZ)


def _settings(args: argparse.Namespace) -> TrialSettings:
    return TrialSettings(noise_scale=args.noise_scale, latency_frames=args.latency_frames, seed=args.seed,
                         gripper=getattr(args, "gripper", "tendon"))


def _path_field(path: Path | None) -> str | None:
    return str(path.resolve()) if path is not None else None


def run_fields(args: argparse.Namespace) -> dict[str, object]:
    """The run's settings, as logged in each record and matched by ``--resume``.

    ``latency_frames`` is the resolved value (the default is the simulated sensor's), so a run
    with ``--latency-frames 2`` matches one without the option. Paths are absolute.
    """
    vfts = args.estimator == "vfts"
    if args.robot == "stretch":
        return {
            "estimator": args.estimator,
            "checkpoint": _path_field(args.checkpoint) if vfts else None,
            "backend": args.backend if vfts else None,
            "onnx": _path_field(args.onnx) if vfts and args.backend == "onnx" else None,
            "camera": _camera_of(args) if vfts else None,
            "netft_host": _netft_host(args) if args.estimator == "netft" else None,
            "plan_file": _path_field(args.plan),
            "noise_scale": None,
            "robot": args.robot,
        }
    return {
        "base_seed": args.seed,
        "noise_scale": None if vfts else args.noise_scale,  # the simulated sensor's; VFTS-Net has its own error
        # the simulated sensor's per-axis error at noise scale 1 (N, N·m): older logs had a smaller one
        "sensor_error": None if vfts else [round(float(x), 6) for x in _settings(args).sensor().scaled(1.0).std],
        "gripper": getattr(args, "gripper", "tendon"),
        "latency_frames": _settings(args).sensor().latency_frames,
        "estimator": args.estimator,
        "checkpoint": _path_field(args.checkpoint) if vfts else None,
        "backend": args.backend if vfts else None,
        "onnx": _path_field(args.onnx) if vfts and args.backend == "onnx" else None,
        "robot": args.robot,
    }


def _requested_jobs(args: argparse.Namespace) -> list[Job]:
    return [(task, i) for task in args.tasks for i in range(args.trials)]


def _open_log(path: Path) -> None:
    """Cut a partial last line off an existing log, saying so on stderr."""
    note = repair_tail(path)
    if note is not None:
        _warn(note)


def _resumed(args: argparse.Namespace, jobs: list[Job]) -> dict[Job, dict[str, object]]:
    """The requested trials already in the log with these settings (``--resume``)."""
    if not args.log.exists():
        _warn(f"--resume: no log at {args.log} yet; starting fresh")
        return {}
    contents = read_log(args.log)
    for problem in contents.problems:
        _warn(problem)
    fields = run_fields(args)
    done = completed_trials(contents.records, fields, jobs)
    wanted = set(jobs)
    other = sum(1 for _, r in contents.records if (r["task"], r["trial"]) in wanted and not settings_match(r, fields)
                and r.get("estimator", "sim") == args.estimator)  # --beside-sim logs both estimators
    if other:
        _warn(f"--resume: {other} logged record(s) of the requested trials have other settings; not counted")
    return done


@contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold a Ctrl-C that arrives inside the block until it ends (writing a record whole)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous in (signal.SIG_IGN, None):
        yield  # SIGINT is ignored (or not ours to handle): nothing to defer
        return
    pending: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if pending:
        if callable(previous):
            previous(signal.SIGINT, None)
        else:
            raise KeyboardInterrupt


def _run_jobs(args: argparse.Namespace, todo: list[Job], records: dict[Job, dict[str, object]]) -> None:
    """Run ``todo``, appending each record to the log (durably) and to ``records``."""
    sensor = _sensor_factory(args)
    settings = _settings(args)
    fields = {**run_fields(args), "config": logged_config(args)}
    started = time.perf_counter()
    try:
        fd = open_for_append(args.log)
    except OSError as exc:
        _fail(_about("--log", args.log, exc))
    try:
        for n, (task, i) in enumerate(todo):
            _progress(n, len(todo), started, task)
            rec = {**run_trial(task, i, settings, sensor), **fields}
            with _sigint_deferred():
                append_record(fd, rec)
                records[(task, i)] = rec
        _progress(len(todo), len(todo), started, "done")
    finally:
        os.close(fd)
        sys.stderr.write("\n")


#: The Net F/T's factory address (``--netft-host``'s default).
NETFT_HOST = "192.168.1.1"


def _camera_of(args: argparse.Namespace) -> int | str:
    return 0 if args.camera is None else args.camera


def _netft_host(args: argparse.Namespace) -> str:
    return NETFT_HOST if args.netft_host is None else args.netft_host


def _open_wrench_source(args: argparse.Namespace, stack: ExitStack) -> tuple[object, object, str]:
    """The real robot's wrench source, started, its closing on ``stack``: (source, camera or
    None, label for the log). A source that cannot start is one line, exit 2 (``stack``
    closes what was opened)."""
    if args.estimator == "netft":
        from robot_io.netft import NetFTClient, NetFTConfig, NetFTError

        try:
            client = NetFTClient(NetFTConfig(host=_netft_host(args)))
            stack.callback(client.close)
            client.start()  # reads the box's counts per unit and units (netftapi2.xml), then streams
            client.wait_first()
        except (NetFTError, TimeoutError, ValueError) as exc:
            _fail(f"--estimator netft: {exc}")
        print(f"netft: {client.scaling.describe()}", flush=True)
        return client, None, f"netft {client.config.address}"
    from estimator.deployment.live import LiveConfig, VisualWrenchSensor
    from robot_io.usb_camera import CameraError, UsbCamera, UsbCameraConfig

    try:
        camera = UsbCamera(UsbCameraConfig(device=_camera_of(args)))
        stack.callback(camera.close)
        camera.start()
    except (CameraError, ImportError, ValueError) as exc:
        _fail(f"--camera {_camera_of(args)}: {exc}")
    config = LiveConfig(backend=args.backend, onnx_path=str(args.onnx) if args.onnx else None)
    try:
        sensor = VisualWrenchSensor.from_checkpoint(camera, args.checkpoint, config, clock=camera.clock)
    except (OSError, ValueError, ImportError) as exc:
        _fail(_about("--checkpoint", args.checkpoint, exc))
    stack.callback(sensor.stop)
    sensor.start()
    return sensor, camera, f"vfts {args.backend} on {camera.name}"


def _open_driver(camera: object, sensor: object, stack: ExitStack):
    """The real Stretch over stretch_body, entered on ``stack`` (its exit stops the robot and
    ends the session); a robot that cannot be opened is one line, exit 2."""
    from robot_io.stretch import StretchBodyDriver
    from robot_io.types import DriverError, RobotConnectionError

    try:
        driver = StretchBodyDriver.open(camera=getattr(camera, "get_frame", None), wrench_sensor=sensor)
    except (RobotConnectionError, DriverError) as exc:
        _fail(f"--robot stretch: {exc}")
    return stack.enter_context(driver)


def _run_robot_jobs(args: argparse.Namespace, todo: list[Job], records: dict[Job, dict[str, object]]) -> None:
    """Run ``todo`` on the real Stretch, one record per trial appended to the log (durably) and
    to ``records``; the robot is stopped on any error and on Ctrl-C (the driver's exit)."""
    fields = {**run_fields(args), "config": logged_config(args)}
    prompt = None if args.yes else default_prompt
    try:
        fd = open_for_append(args.log)
    except OSError as exc:
        _fail(_about("--log", args.log, exc))
    try:
        with ExitStack() as stack:
            sensor, camera, label = _open_wrench_source(args, stack)
            driver = _open_driver(camera, sensor, stack)
            args.robot_label = f"the {driver.model_name} over stretch_body with {label}"
            print(f"robot: {args.robot_label}", flush=True)
            for task, i in todo:
                plan = args.wipe_plan if task in CLEANING_TASKS else None
                rec = {**run_robot_trial(task, i, driver, sensor, plan=plan, prompt=prompt, wrench_source=label),
                       **fields}
                with _sigint_deferred():
                    append_record(fd, rec)
                    records[(task, i)] = rec
                result = rec["result"]
                print(f"{task} trial {i}: {'success' if result['success'] else 'failure'} ({result['reason']}), "
                      "the skill's own verdict", flush=True)
    finally:
        os.close(fd)


def _interrupted_message(args: argparse.Namespace, ran: int, done: int, requested: int) -> str:
    """What Ctrl-C left: the trials this run logged, and how to continue."""
    text = f"interrupted: {ran} trial(s) of this run logged to {args.log}"
    if args.resume:
        text += f" ({done} of the {requested} requested are done)"
    abandoned = ("the trial in progress was abandoned and the robot stopped" if args.robot == "stretch"
                 else "the trial in progress was abandoned")
    return text + (f"; {abandoned}. Run again with the same options and --resume to continue.")


def main(argv: list[str] | None = None) -> int:
    """Run the requested trials (only the missing ones with ``--resume``) and print the summary.

    Returns 0, or :data:`EXIT_INTERRUPTED` after Ctrl-C.
    """
    args = parse_args(argv)
    jobs = _requested_jobs(args)
    if args.estimator == "vfts" and args.robot == "mock":
        _prepare_vfts(args)
        print(vfts_line(args), flush=True)
    runs = [args]
    if args.beside_sim:
        sim = argparse.Namespace(**{**vars(args), "estimator": "sim", "latency_frames": None,
                                    "checkpoint": None, "beside_sim": False, "resume": True})
        runs.append(sim)
    tables: list[tuple[str, str, float]] = []
    for run in runs:
        records: dict[Job, dict[str, object]] = {}
        resumed = 0
        started = time.perf_counter()
        try:
            try:
                _open_log(run.log)
                records = _resumed(run, jobs) if run.resume else {}
            except (OSError, NotATrialLog) as exc:  # a log that cannot be read, or a file that is no trial log
                _fail(_about("--log", run.log, exc))
            resumed = len(records)
            todo = [job for job in jobs if job not in records]
            (_run_robot_jobs if run.robot == "stretch" else _run_jobs)(run, todo, records)
        except KeyboardInterrupt:
            _warn(_interrupted_message(run, len(records) - resumed, len(records), len(jobs)))
            return EXIT_INTERRUPTED
        wall = time.perf_counter() - started
        table = format_summary(summarize(records[job] for job in jobs))
        label = ("VFTS-Net on the simulated camera" if run.estimator == "vfts"
                 else f"simulated sensor at noise scale {run.noise_scale:g}")
        tables.append((label, table, wall))
        if not args.beside_sim:
            print(table)
            seed = "" if run.robot == "stretch" else f" (seed {run.seed})"
            print(f"\n{len(jobs)} trials {ran_on(run)}{seed} in {wall:.1f} s wall; log: {run.log}")
            noise = noise_range(records[job] for job in jobs)
            if noise is not None:
                print(f"force noise at rest, as the skills' tares measured it: {noise[0]:.2f}-{noise[1]:.2f} N")
            if run.resume:
                print(f"resumed {resumed} trial(s) from the log; ran {len(todo)}")
    if args.beside_sim:
        print(_side_by_side(tables))
        print(f"\n{len(jobs)} trials each (seed {args.seed}); log: {args.log}")
    return 0


def vfts_line(args: argparse.Namespace) -> str:
    """What a VFTS-Net run says before its trials: the backend, the gripper, and the latency its
    estimates are delivered with (the inference time measured here, or ``--latency-frames``)."""
    how = (f"measured {args.inference_ms:.1f} ms per frame, " if args.inference_ms is not None
           else "latency as --latency-frames gives it, ")
    return (f"VFTS-Net ({args.backend}, {args.gripper} gripper): {how}estimates delivered "
            f"{args.latency_frames} camera frame(s) ({1000 * args.latency_frames / CAMERA_RATE_HZ:.0f} ms) "
            "after their frame's capture")


def ran_on(run: argparse.Namespace) -> str:
    """What the summary's last line says the trials ran on: the simulated sensor at its noise
    scale, or VFTS-Net with its latency (its error is its own: no noise scale), or the real robot."""
    if run.robot == "stretch":
        return f"on {getattr(run, 'robot_label', 'the real Stretch')}"
    if run.estimator == "vfts":
        return f"on VFTS-Net ({run.latency_frames} camera frame(s) latency)"
    return f"at noise scale {run.noise_scale:g}"


def _side_by_side(tables: list[tuple[str, str, float]]) -> str:
    """Summary tables next to each other, each headed by its estimator and wall time."""
    columns = [[f"{label} ({wall:.0f} s wall)"] + table.splitlines() for label, table, wall in tables]
    width = [max(len(line) for line in col) for col in columns]
    rows = max(len(col) for col in columns)
    return "\n".join("   ".join((col[r] if r < len(col) else "").ljust(w) for col, w in zip(columns, width)).rstrip()
                     for r in range(rows))


if __name__ == "__main__":
    raise SystemExit(run_script("vfts-tasks", main))
