"""``vfts-tasks``' trial log: what each record says of the run, the trials it lacks, and
writing a record whole.

The log itself (appending, repairing a cut tail, reading, matching settings) is
:mod:`skills.harness.trial_log`; this module is what the tool asks of it: the run's fields every
record carries (:func:`run_fields`, which ``--resume`` matches), the requested trials already
logged with those settings (:func:`already_logged`), and one finished trial appended, fsynced,
with a Ctrl-C held until the line is whole (:func:`keep`).
"""

from __future__ import annotations

import argparse
import signal
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from skills.harness.trial_log import (
    append_record,
    completed_trials,
    open_for_append,
    read_log,
    repair_tail,
    settings_match,
)

from skills.cli.tasks_options import about, fail, netft_host, path_field, safety_of, settings_of, warn

__all__ = ["Job", "already_logged", "keep", "log_for_append", "open_log", "requested_jobs", "run_fields"]

#: A trial: its task and its index.
Job = tuple[str, int]


def run_fields(args: argparse.Namespace) -> dict[str, object]:
    """The run's settings, as logged in each record and matched by ``--resume``.

    ``latency_frames`` is the resolved value (the default is the simulated sensor's), so a run
    with ``--latency-frames 2`` matches one without the option; so is ``force_limit`` (N, the
    safety monitor's limit the skills ran under). Paths are absolute.
    """
    vfts = args.estimator == "vfts"
    force_limit = safety_of(args).force_limit
    if args.robot == "stretch":
        return {
            "estimator": args.estimator,
            "checkpoint": path_field(args.checkpoint) if vfts else None,
            "backend": args.backend if vfts else None,
            "onnx": path_field(args.onnx) if vfts and args.backend == "onnx" else None,
            "camera": args.camera if vfts else None,
            "netft_host": netft_host(args) if args.estimator == "netft" else None,
            "plan_file": path_field(args.plan),
            "noise_scale": None,
            "force_limit": force_limit,
            "robot": args.robot,
        }
    return {
        "base_seed": args.seed,
        "noise_scale": None if vfts else args.noise_scale,  # the simulated sensor's; VFTS-Net has its own error
        # the simulated sensor's per-axis error at noise scale 1 (N, N·m): --resume counts only the same figures
        "sensor_error": None if vfts else [round(float(x), 6) for x in settings_of(args).sensor().scaled(1.0).std],
        "gripper": getattr(args, "gripper", "tendon"),
        "latency_frames": settings_of(args).sensor().latency_frames,
        "estimator": args.estimator,
        "checkpoint": path_field(args.checkpoint) if vfts else None,
        "backend": args.backend if vfts else None,
        "onnx": path_field(args.onnx) if vfts and args.backend == "onnx" else None,
        "force_limit": force_limit,
        "robot": args.robot,
    }


def requested_jobs(args: argparse.Namespace) -> list[Job]:
    """Every requested trial, task by task."""
    return [(task, i) for task in args.tasks for i in range(args.trials)]


def open_log(path: Path) -> None:
    """Cut a partial last line off an existing log, saying so on stderr."""
    note = repair_tail(path)
    if note is not None:
        warn(note)


def already_logged(args: argparse.Namespace, jobs: list[Job]) -> dict[Job, dict[str, object]]:
    """The requested trials already in the log with these settings (``--resume``)."""
    if not args.log.exists():
        warn(f"--resume: no log at {args.log} yet; starting fresh")
        return {}
    contents = read_log(args.log)
    for problem in contents.problems:
        warn(problem)
    fields = run_fields(args)
    done = completed_trials(contents.records, fields, jobs)
    wanted = set(jobs)
    other = sum(1 for _, r in contents.records if (r["task"], r["trial"]) in wanted and not settings_match(r, fields)
                and r.get("estimator", "sim") == args.estimator)  # --beside-sim logs both estimators
    if other:
        warn(f"--resume: {other} logged record(s) of the requested trials have other settings; not counted")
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


def log_for_append(log: Path) -> int:
    """The log's file descriptor, open for appending; one line and exit 2 when it cannot be."""
    try:
        return open_for_append(log)
    except OSError as exc:
        fail(about("--log", log, exc))


def keep(fd: int, records: dict[Job, dict[str, object]], job: Job, rec: dict[str, object]) -> None:
    """Append ``rec`` to the log (one whole line, fsynced) and to ``records``, a Ctrl-C waiting
    until both are done."""
    with _sigint_deferred():
        append_record(fd, rec)
        records[job] = rec
