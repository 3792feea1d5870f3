"""``vfts-tasks``' options: the parser, its checks, and what the run's settings are made of.

:func:`parse_args` reads the command line (and ``--config``), checks it with the trials config's
own checks (:meth:`~skills.harness.trials.TrialsConfig.check_run`, the message naming the
options) and this tool's, and refuses a mistake in one line, ``vfts-tasks: ...``, with exit
status 2, before anything opens or runs. The rest turn the parsed options into the run's
config (as logged and read back by ``--config``), its trial settings, and the real robot's
devices.
"""

from __future__ import annotations

import argparse
import re
from dataclasses import replace
from pathlib import Path
from typing import NoReturn

from controllers import SafetyConfig
from skills.harness.trials import DEFAULT_FORCE_LIMIT, TASKS, TrialsConfig, TrialSettings

from robot_io.netft_config import NETFT_HOST
from robot_io.usb_camera import missing_camera_message, parse_device
from robot_io.util import cli
from robot_io.util.cli import OneLineParser, positive_float, say
from robot_io.util.validation import check_output_file

__all__ = ["PROG", "about", "build_parser", "config_of", "fail", "logged_config", "netft_host", "parse_args",
           "path_field", "safety_of", "settings_of", "warn"]

#: The tool's name, heading every message.
PROG = "vfts-tasks"


def warn(message: str) -> None:
    """Say ``message`` on stderr (``vfts-tasks: ...``): a note, the run goes on."""
    say(PROG, message)


def fail(message: str) -> NoReturn:
    """Say ``message`` on one line of stderr (``vfts-tasks: ...``) and exit with :data:`EXIT_USAGE`."""
    cli.fail(PROG, message)


def _as_options(message: str) -> str:
    """A :class:`~skills.harness.trials.TrialsConfig` message with its fields named as the options
    (``TrialsConfig.noise_scale`` -> ``--noise-scale``); an option always has a value, so "or
    None" is left out of what it expects."""
    text = re.sub(r"TrialsConfig\.(\w+)", lambda m: "--" + m.group(1).replace("_", "-"), message)
    return text.replace(" or None, got ", ", got ")


def about(option: str, path: Path, exc: BaseException) -> str:
    """``exc``'s message, headed by the option (and its path unless the message names it)."""
    text = str(exc)
    return f"{option}: {text}" if str(path) in text else f"{option} {path}: {text}"


def build_parser() -> OneLineParser:
    """The options of ``vfts-tasks``, each with its help (its mistakes are one line, exit 2)."""
    parser = OneLineParser(prog=PROG, description="Scripted VFTS task trials on the simulated Stretch (or a real one: --robot stretch).")
    parser.add_argument("--config", type=Path, default=None,
                        help="a trials config (YAML; keys as these options, with underscores: trials, tasks, seed, "
                             "noise_scale, ...); options given here override it. Each log record holds the run's "
                             "resolved config under 'config'")
    parser.add_argument("--trials", type=int, default=10, help="trials per task (paper: 10)")
    parser.add_argument("--tasks", default=",".join(TASKS),
                        help=f"comma-separated subset of {','.join(TASKS)}, each named once")
    parser.add_argument("--seed", type=int, default=0, help="base seed of the scenes and sensors")
    parser.add_argument("--noise-scale", type=float, default=1.0, help="simulated sensor error, times its default (the paper's per-axis "
                             "error, RMSE_F 1.688 N as RMS over the axes)")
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
    parser.add_argument("--camera", type=parse_device, default=None,
                        help="with --robot stretch --estimator vfts (required there: index 0 is a Stretch's head "
                             "camera): the gripper camera, /dev/v4l/by-id/...-video-index0 (or an index or /dev path)")
    parser.add_argument("--netft-host", default=None,
                        help=f"with --estimator netft: the Net F/T's address (default {NETFT_HOST})")
    parser.add_argument("--yes", action="store_true",
                        help="with --robot stretch: do not wait for Enter before each trial (the scene is set up already)")
    parser.add_argument("--force-limit", type=positive_float, default=None, metavar="N",
                        help=f"the safety monitor's force limit for every task's skill, N (default and most "
                             f"{DEFAULT_FORCE_LIMIT:g}: it may only be lowered; above the forces the skills work at)")
    parser.add_argument("--gripper", choices=["tendon", "pneumatic"], default=None,
                        help="the simulated gripper: its camera look and its error figures on the simulated sensor "
                             "(default tendon; with --estimator vfts, the checkpoint's)")
    return parser


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The checked options of ``argv`` (default ``sys.argv[1:]``), ``--config``'s values under them;
    a mistake is one line on stderr and exit status 2."""
    parser = build_parser()
    known, _ = parser.parse_known_args(argv)
    if known.config is not None:
        try:
            cfg = TrialsConfig.from_yaml(known.config)
        except (OSError, ValueError, TypeError) as exc:
            fail(about("--config", known.config, exc))
        parser.set_defaults(**_defaults_from(cfg))
    args = parser.parse_args(argv)
    args.tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    try:  # the config's checks, once, with its fields named as the options
        config_of(args).check_run()
    except ValueError as exc:
        fail(_as_options(str(exc)))
    if args.estimator == "vfts" and args.noise_scale != 1.0 and not args.beside_sim:
        fail("--noise-scale scales the simulated sensor's error; with --estimator vfts it applies only to "
             "the simulated-sensor run beside it (--beside-sim)")
    if args.onnx is not None and not args.onnx.is_file():
        fail(f"ONNX model not found: {args.onnx}")
    if args.checkpoint is not None and not args.checkpoint.is_file():
        fail(f"checkpoint not found: {args.checkpoint}")
    if args.backend != "torch" and args.estimator != "vfts":
        fail(f"--backend {args.backend} is read only by --estimator vfts (the simulated sensor and the Net F/T "
             "run no network)")
    if args.robot == "stretch":
        _check_real_robot(args)
    elif args.yes:
        fail("--yes skips the operator's wait before each trial of --robot stretch; the simulated robot has none")
    if args.beside_sim and args.estimator != "vfts":
        fail("--beside-sim compares VFTS-Net with the simulated sensor; give --estimator vfts")
    args.requested_gripper = args.gripper
    args.gripper = args.gripper or "tendon"
    args.inference_ms = None
    try:
        check_output_file(args.log, "--log", "--log folder")
    except ValueError as exc:
        fail(str(exc))
    return args


def _check_real_robot(args: argparse.Namespace) -> None:
    """What ``--robot stretch`` needs before anything opens: the plan file readable and valid,
    the fleet setup and stretch_body importable (one line, exit 2, naming what is missing)."""
    import importlib.util

    from robot_io.stretch import fleet_directory
    from robot_io.types import RobotConnectionError
    from skills.wipe_plan import WipePlan

    if args.beside_sim:
        fail("--beside-sim runs the simulated sensor beside VFTS-Net on the simulated robot; not with --robot stretch")
    if args.estimator == "vfts" and args.camera is None:
        fail(f"--robot stretch --estimator vfts: {missing_camera_message()}")
    args.wipe_plan = None
    if args.plan is not None:
        try:
            args.wipe_plan = WipePlan.from_yaml(args.plan)
        except (OSError, ValueError, TypeError) as exc:
            fail(about("--plan", args.plan, exc))
    try:
        fleet_directory()
    except RobotConnectionError as exc:
        fail(f"--robot stretch: {exc}")
    try:
        found = importlib.util.find_spec("stretch_body") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        fail("--robot stretch: stretch_body is not installed in this Python (pip install 'vfts-skills[stretch]'; "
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
        estimator=args.estimator, checkpoint=path_field(args.checkpoint), backend=args.backend,
        onnx=path_field(args.onnx), log=str(args.log), robot=args.robot, plan=path_field(args.plan),
        camera=args.camera, netft_host=args.netft_host, force_limit=args.force_limit,
    )


def logged_config(args: argparse.Namespace) -> dict[str, object]:
    """The run's resolved config as each record logs it under ``config`` (what ``--config``
    reads back to repeat it): all but the log's path, and with ``--estimator vfts`` the noise
    scale null, as the record's own ``noise_scale`` (the simulated sensor's error does not apply;
    the latency is the one VFTS-Net's estimates were delivered with, measured or given), and the
    force limit the skills ran under (N), given or the library's."""
    cfg = config_of(args)
    cfg = replace(cfg, force_limit=cfg.safety().force_limit)
    if args.estimator != "sim":
        cfg = replace(cfg, noise_scale=None)
    return {k: v for k, v in cfg.to_dict().items() if k != "log"}


def settings_of(args: argparse.Namespace) -> TrialSettings:
    """The trials' settings of the run: the simulated sensor's noise scale and latency, the seed, the gripper."""
    return TrialSettings(noise_scale=args.noise_scale, latency_frames=args.latency_frames, seed=args.seed,
                         gripper=getattr(args, "gripper", "tendon"))


def safety_of(args: argparse.Namespace) -> SafetyConfig:
    """The safety monitor's limits every skill of the run gets (``--force-limit``, else the library's)."""
    return config_of(args).safety()


def path_field(path: Path | None) -> str | None:
    """``path`` made absolute, as the log and the config write it (None stays None)."""
    return str(path.resolve()) if path is not None else None


def netft_host(args: argparse.Namespace) -> str:
    """The Net F/T's address ``--netft-host`` names (default :data:`~robot_io.netft_config.NETFT_HOST`)."""
    return NETFT_HOST if args.netft_host is None else args.netft_host
