"""What ``vfts-tasks`` prints: VFTS-Net's line before the trials, the summary after them (one
table, or the VFTS-Net and simulated-sensor tables side by side), and what Ctrl-C left."""

from __future__ import annotations

import argparse

from skills.harness.trials import noise_range

from robot_io.specs import CAMERA_RATE_HZ
from skills.cli.tasks_log import Job

__all__ = ["interrupted_message", "print_summary", "ran_on", "side_by_side", "vfts_line"]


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


def side_by_side(tables: list[tuple[str, str, float]]) -> str:
    """Summary tables next to each other, each headed by its estimator and wall time."""
    columns = [[f"{label} ({wall:.0f} s wall)"] + table.splitlines() for label, table, wall in tables]
    width = [max(len(line) for line in col) for col in columns]
    rows = max(len(col) for col in columns)
    return "\n".join("   ".join((col[r] if r < len(col) else "").ljust(w) for col, w in zip(columns, width)).rstrip()
                     for r in range(rows))


def interrupted_message(args: argparse.Namespace, ran: int, done: int, requested: int) -> str:
    """What Ctrl-C left: the trials this run logged, and how to continue."""
    text = f"interrupted: {ran} trial(s) of this run logged to {args.log}"
    if args.resume:
        text += f" ({done} of the {requested} requested are done)"
    abandoned = ("the trial in progress was abandoned and the robot stopped" if args.robot == "stretch"
                 else "the trial in progress was abandoned")
    return text + (f"; {abandoned}. Run again with the same options and --resume to continue.")


def print_summary(run: argparse.Namespace, table: str, jobs: list[Job], records: dict[Job, dict[str, object]],
                  wall: float, resumed: int, ran: int) -> None:
    """Print one run's summary: its table, what the trials ran on and in how long (``wall``, s),
    the force noise the skills' tares measured, and with ``--resume`` the trials taken from the
    log (``resumed``) and run now (``ran``)."""
    print(table)
    seed = "" if run.robot == "stretch" else f" (seed {run.seed})"
    print(f"\n{len(jobs)} trials {ran_on(run)}{seed} in {wall:.1f} s wall; log: {run.log}")
    noise = noise_range(records[job] for job in jobs)
    if noise is not None:
        print(f"force noise at rest, as the skills' tares measured it: {noise[0]:.2f}-{noise[1]:.2f} N")
    if run.resume:
        print(f"resumed {resumed} trial(s) from the log; ran {ran}")
