"""``vfts-record``: record sessions in the authors' dataset layout (:mod:`estimator.recording`).

    vfts-record --root data/mine --robot mock [--sessions 2] [--samples 300] [--split train]
                [--prefix session] [--rate 15] [--no-level] [--seed 0] [--config recorder.yaml]

``--robot mock`` records from the simulated Stretch: its camera's frames, its reference F/T
sensor as the labels, a scripted operator pressing the gripper onto the bed and lifting it off
(:class:`robot_io.sim.operator.PressCycle`). ``--config`` reads a
:class:`~estimator.recording.RecorderConfig` from YAML (the options override it). Prints one line
per session; a mistake is one line on stderr and exit status 2; Ctrl-C stops the robot, keeps
every sample written and exits with 130.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path
from typing import Sequence

from robot_io.cli import OneLineParser, fail
from robot_io.validation import check_output_dir, check_seed

from .recording import SPLITS, RecorderConfig, RecordingError, SessionRecorder, SessionSummary

#: Exit status after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
PROG = "vfts-record"


def _parser() -> OneLineParser:
    ap = OneLineParser(prog=PROG, description="Record camera frames, F/T readings and robot states in the "
                                              "authors' dataset layout.")
    ap.add_argument("--root", type=Path, required=True, help="data root; sessions go to ROOT/SPLIT/PREFIX_k")
    ap.add_argument("--robot", choices=["mock"], default="mock", help="the simulated Stretch (default)")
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
    """Console entry point ``vfts-record``."""
    args = _parser().parse_args(argv)
    try:
        if args.sessions < 1:
            raise ValueError(f"--sessions must be at least 1, got {args.sessions}")
        check_seed("--seed", args.seed)
        cfg = _config(args)
        check_output_dir(args.root, "--root")
    except (ValueError, FileNotFoundError, OSError) as exc:
        fail(PROG, exc)
    from robot_io import MockStretch
    from robot_io.sim.ft_sensor import SimForceTorqueSensor
    from robot_io.sim.operator import PressCycle

    robot = MockStretch(seed=args.seed)
    labels = SimForceTorqueSensor(robot)
    recorder = SessionRecorder(robot, robot, labels, args.root, cfg)
    operator = PressCycle(robot)
    done = 0
    try:
        for i in range(args.sessions):
            if i:
                operator.lift_off()  # out of contact for the next session's bias
            summary = recorder.record_session(step=operator.step)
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
        sys.stderr.write(f"{PROG}: interrupted; the robot is stopped and every sample written is kept "
                         f"({done} session(s) complete)\n")
        return EXIT_INTERRUPTED
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
