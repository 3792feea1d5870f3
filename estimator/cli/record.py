"""``vfts-record``: record sessions in the authors' dataset layout (:mod:`estimator.data.recording`).

    vfts-record --root data/mine [--robot mock|stretch] [--sessions 2] [--samples 300]
                [--split train] [--prefix session] [--rate 15] [--no-level] [--operator press|none]
                [--seed 0] [--camera DEVICE] [--netft-host 192.168.1.1] [--config recorder.yaml]

``--robot mock`` (default) records from the simulated Stretch: its camera's frames, its
reference F/T sensor as the labels. ``--robot stretch`` records from a real Stretch through
stretch_body, the gripper's USB camera (``--camera``, required there: its stable name
``/dev/v4l/by-id/...-video-index0``, or an index or a /dev path; without it the tool refuses in
one line listing the names found, since index 0 is a Stretch's head camera) and the ATI Net F/T
(``--netft-host``; its counts per unit and units are read from the box's ``netftapi2.xml`` when it
starts, and ``session.json`` keeps them as ``label_scaling``). ``--operator press`` (the default with ``mock``) presses the gripper onto
the surface below it and lifts it off (:class:`controllers.press_cycle.PressCycle`, watching the
F/T reading); ``none`` (the default with ``stretch``) records while a person drives the robot.
``--config`` reads a
:class:`~estimator.data.recording.RecorderConfig` from YAML (the options override it). Prints one line
per session; a mistake is one line on stderr and exit status 2; Ctrl-C stops the robot, keeps
every sample written and exits with 130. The real robot, its camera and the Net F/T open as one
:class:`robot_io.rig.Rig`, which closes them (the last opened first) on every way out.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Sequence

from robot_io.netft_config import NETFT_HOST
from robot_io.usb_camera import missing_camera_message, parse_device
from robot_io.util.cli import EXIT_INTERRUPTED, OneLineParser, fail, say
from robot_io.util.validation import check_output_dir, check_seed

from estimator.data.recording import SPLITS, RecorderConfig, RecordingError, SessionRecorder, SessionSummary

PROG = "vfts-record"


def build_parser() -> OneLineParser:
    """The options of ``vfts-record``, each with its help (its mistakes are one line, exit 2)."""
    ap = OneLineParser(prog=PROG, description="Record camera frames, F/T readings and robot states in the "
                                              "authors' dataset layout.")
    ap.add_argument("--root", type=Path, required=True, help="data root; sessions go to ROOT/SPLIT/PREFIX_k")
    ap.add_argument("--robot", choices=["mock", "stretch"], default="mock",
                    help="the simulated Stretch (default) or a real one through stretch_body")
    ap.add_argument("--operator", choices=["press", "none"], default=None,
                    help="press: scripted presses onto the surface below; none: a person drives (defaults: "
                         "press with mock, none with stretch)")
    ap.add_argument("--camera", type=parse_device, default=None,
                    help="the gripper camera with --robot stretch (required there: index 0 is a Stretch's head "
                         "camera): /dev/v4l/by-id/...-video-index0, or an index or a device path")
    ap.add_argument("--netft-host", default=NETFT_HOST, help="the ATI Net F/T's address with --robot stretch")
    ap.add_argument("--sessions", type=int, default=1, help="sessions to record (default 1)")
    ap.add_argument("--samples", type=int, default=None, help="samples per session (default 300)")
    ap.add_argument("--split", choices=SPLITS, default=None, help="top folder under the root (default train)")
    ap.add_argument("--prefix", default=None, help="session name prefix (default session)")
    ap.add_argument("--rate", type=float, default=None, help="samples per second at most (default 15)")
    ap.add_argument("--no-level", action="store_true", help="do not level the wrist and bias the F/T sensor first")
    ap.add_argument("--seed", type=int, default=0, help="seed of the simulated robot (--robot mock)")
    ap.add_argument("--config", type=Path, default=None, help="a RecorderConfig YAML file")
    return ap


def _config(args) -> RecorderConfig:  # type: ignore[no-untyped-def]
    cfg = RecorderConfig.load_yaml(args.config) if args.config is not None else RecorderConfig()
    changes = {k: v for k, v in (("samples", args.samples), ("split", args.split), ("prefix", args.prefix),
                                 ("rate_hz", args.rate)) if v is not None}
    if args.no_level:
        changes["level"] = False
    return replace(cfg, **changes) if changes else cfg


def _say(summary: SessionSummary) -> str:
    skipped = ", ".join(f"{k} {v}" for k, v in sorted(summary.skipped.items())) or "none"
    gap = summary.label_minus_frame_s
    offset = f"; F/T minus frame time {1e3 * gap['mean']:+.1f} ± {1e3 * gap['std']:.1f} ms" if gap else ""
    return f"recorded {summary.samples} samples to {summary.path} (skipped: {skipped}{offset})"


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point ``vfts-record``: :data:`EXIT_INTERRUPTED` after Ctrl-C at any point
    (one line, no traceback; what was written is kept), 2 for a mistake."""
    try:
        return _main(argv)
    except KeyboardInterrupt:  # before the robot opened (reading the options, the config)
        say(PROG, "interrupted during start-up; nothing was recorded")
        return EXIT_INTERRUPTED


def _main(argv: Sequence[str] | None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.robot == "stretch" and args.camera is None:
            raise ValueError(f"--robot stretch: {missing_camera_message()}")
        if args.sessions < 1:
            raise ValueError(f"--sessions must be at least 1, got {args.sessions}")
        check_seed("--seed", args.seed)
        cfg = _config(args)
        check_output_dir(args.root, "--root")
    except (ValueError, FileNotFoundError, OSError) as exc:
        fail(PROG, exc)
    try:
        robot, camera, labels, clock, close = _open(args)
    except (ValueError, OSError, RuntimeError) as exc:
        fail(PROG, exc)
    except KeyboardInterrupt:  # Ctrl-C while the robot, camera or sensor opens: nothing recorded yet
        say(PROG, "interrupted during start-up; nothing was recorded")
        return EXIT_INTERRUPTED
    try:
        operator, recorder = _start(args, robot, camera, labels, clock, cfg)
    except KeyboardInterrupt:
        robot.stop()
        close()
        say(PROG, "interrupted during start-up; the robot is stopped and nothing was recorded")
        return EXIT_INTERRUPTED
    except BaseException:  # the devices are open: closed before the error goes on
        robot.stop()
        close()
        raise
    done = 0
    try:
        for i in range(args.sessions):
            if i and operator is not None:
                operator.lift_off()  # out of contact for the next session's bias
            summary = recorder.record_session(step=operator.step if operator is not None else None)
            done += 1
            print(_say(summary), flush=True)
    except RecordingError as exc:
        robot.stop()
        fail(PROG, f"{exc} (the samples written so far are kept; {done} session(s) complete)")
    except OSError as exc:
        robot.stop()
        fail(PROG, f"cannot write under {args.root}: {exc}")
    except KeyboardInterrupt:
        robot.stop()
        say(PROG, f"interrupted; the robot is stopped and every sample written is kept ({done} session(s) complete)")
        return EXIT_INTERRUPTED
    finally:
        robot.stop()
        close()
    return 0


def _start(args, robot, camera, labels, clock, cfg):  # type: ignore[no-untyped-def]
    """The operator (None, or the simulated presses) and the session recorder."""
    operator_kind = args.operator or ("press" if args.robot == "mock" else "none")
    operator = None
    if operator_kind == "press":
        from controllers.press_cycle import PressConfig, PressCycle

        # the simulated start hangs the fingertips 12 cm over the blanket (PressConfig's drop);
        # on a real robot the presses start where the operator left the gripper
        operator = PressCycle(robot, PressConfig() if args.robot == "mock" else PressConfig(drop=0.0))
    return operator, SessionRecorder(robot, camera, labels, args.root, cfg, clock=clock)


def _open(args):  # type: ignore[no-untyped-def]
    """The robot, camera, reference F/T sensor, clock and what closes them at the end."""
    if args.robot == "mock":
        from robot_io.sim import MockStretch
        from robot_io.sim.ft_sensor import SimForceTorqueSensor

        robot = MockStretch(seed=args.seed)
        return robot, robot, SimForceTorqueSensor(robot), robot.now, lambda: None
    from robot_io.rig import Rig

    import cv2

    rig = Rig()
    log_level = cv2.utils.logging.getLogLevel()
    rig.callback(lambda: cv2.utils.logging.setLogLevel(log_level))  # closed last: OpenCV quiet while its camera runs
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # OpenCV's warnings: our one line says it
    camera = rig.open_camera(args.camera)
    ft = rig.open_netft(args.netft_host, first_timeout=2.0)  # reads the box's counts per unit and units first
    robot = rig.open_driver()
    # the driver's clock (time.monotonic on the real robot, as the camera's and the Net F/T's): the
    # one the frames', readings' and states' times are compared on
    return robot, camera, ft, robot.now, rig.close


if __name__ == "__main__":
    raise SystemExit(main())
