"""Scripted task trials on the simulated Stretch, summarized like the paper's Tables II and III.

Runs N trials per task (default 10, as the paper) on MockStretch with seeded, randomized scenes
(bed height, blanket placement, limb pose and radius), writes one JSON line per trial to a log
file, and prints successes/trials for the two blanket tasks and the mean cleaned area for the
forearm and the thigh.

    vfts-tasks [--config trials.yaml] [--trials 10] [--tasks grasp,cover,forearm,thigh]
                                 [--seed 0] [--noise-scale 1.0] [--latency-frames 2]
                                 [--log logs/tasks.jsonl] [--resume] [--force-limit 25]
                                 [--estimator sim] [--robot mock]
    vfts-tasks --robot stretch --estimator netft|vfts [--checkpoint PATH] [--camera DEVICE]
                                 [--netft-host 192.168.1.1] [--tasks grasp] [--plan plan.yaml] [--yes]

Each trial is one line in the log; while they run, a progress bar (tqdm) is drawn on stderr
when stderr is a terminal, and nothing in its place when it is a file or a pipe.

``--force-limit N`` lowers the safety monitor's force limit every task's skill runs under
(:meth:`skills.harness.trials.TrialsConfig.safety`; N > 0, at most the library's 25 N, and above
the forces the requested skills work at, :func:`skills.harness.trials.skill_forces`); each
record logs it as ``force_limit``, given or 25, and ``--resume`` counts only records of the same
limit.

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
DEVICE``, required: on a Stretch index 0 is the head camera, so without it the tool refuses in
one line listing the stable names under /dev/v4l/by-id, :func:`robot_io.usb_camera.missing_camera_message`;
an index given explicitly is taken) or ``--estimator netft`` (the ATI Net F/T at ``--netft-host``, default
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
logged twice counts once (a record without ``base_seed`` matches by its derived seed). The summary then covers all requested trials, the logged and the
new ones. Corrupt lines are reported on stderr with their line number and skipped. ``--resume``
with no log yet says so and starts fresh.

The tool's parts: the options and their checks (:mod:`skills.cli.tasks_options`), the log's
fields and writing (:mod:`skills.cli.tasks_log`), the simulated run (:mod:`skills.cli.tasks_sim`),
the real robot's (:mod:`skills.cli.tasks_robot`) and what is printed (:mod:`skills.cli.tasks_report`).
"""

from __future__ import annotations

import argparse
import time

from skills.harness.trial_log import NotATrialLog
from skills.harness.trials import format_summary, summarize

from robot_io.util.cli import EXIT_INTERRUPTED, run_script
from skills.cli.tasks_log import Job, already_logged, open_log, requested_jobs
from skills.cli.tasks_options import PROG, about, fail, parse_args, warn
from skills.cli.tasks_report import interrupted_message, print_summary, side_by_side, vfts_line
from skills.cli.tasks_robot import run_robot_jobs
from skills.cli.tasks_sim import prepare_vfts, run_jobs


def main(argv: list[str] | None = None) -> int:
    """Run the requested trials (only the missing ones with ``--resume``) and print the summary.

    Returns 0, or :data:`EXIT_INTERRUPTED` after Ctrl-C.
    """
    args = parse_args(argv)
    jobs = requested_jobs(args)
    if args.estimator == "vfts" and args.robot == "mock":
        prepare_vfts(args)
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
                open_log(run.log)
                records = already_logged(run, jobs) if run.resume else {}
            except (OSError, NotATrialLog) as exc:  # a log that cannot be read, or a file that is no trial log
                fail(about("--log", run.log, exc))
            resumed = len(records)
            todo = [job for job in jobs if job not in records]
            (run_robot_jobs if run.robot == "stretch" else run_jobs)(run, todo, records)
        except KeyboardInterrupt:
            warn(interrupted_message(run, len(records) - resumed, len(records), len(jobs)))
            return EXIT_INTERRUPTED
        wall = time.perf_counter() - started
        table = format_summary(summarize(records[job] for job in jobs))
        label = ("VFTS-Net on the simulated camera" if run.estimator == "vfts"
                 else f"simulated sensor at noise scale {run.noise_scale:g}")
        tables.append((label, table, wall))
        if not args.beside_sim:
            print_summary(run, table, jobs, records, wall, resumed, len(todo))
    if args.beside_sim:
        print(side_by_side(tables))
        print(f"\n{len(jobs)} trials each (seed {args.seed}); log: {args.log}")
    return 0


def run() -> int:
    """The console script ``vfts-tasks``: :func:`main` on the command line, an input error one
    line and exit status 2, Ctrl-C exit status 130 (:func:`robot_io.util.cli.run_script`)."""
    return run_script(PROG, main)


if __name__ == "__main__":
    raise SystemExit(run())
