"""The fault table: every fault injected into every skill on the simulated Stretch, and how it stops.

Run: python benchmarks/bench_faults.py [--seed 0] [--skills grasp,cover,clean] [--faults ...]
                                       [--noise-scale 1.0] [--latency-frames 2] [--json out.json]

Each fault of :data:`skills.harness.fault_trials.FAULTS` is injected at a seeded random moment while the
gripper approaches a contact (``approach``) and while it is in force-guarded contact (``contact``), into
``grasp_blanket``, ``cover_manikin`` and ``clean_limb`` (forearm), from the paper's start
conditions. The image fault turns the simulated camera black and the live sensor's image check
(:mod:`estimator.model.image_check`, with statistics of the simulated camera's frames) judges every
frame. Columns: whether the skill's reason names the fault, the reason, simulated time
from the fault's onset to rest, motion of the gripper after the onset (mm), peak true contact
force over the trial (N), the true force left on the gripper at the end (N) and the back-off
(mm). Goal: every row detected, at rest within 0.3 s, under 10 mm, peak under the 25 N limit.
Simulated time only: the figures do not depend on the host (its CPU is printed all the same).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from robot_io.util.cli import MAX_SWEEP_FRAMES, OneLineParser, noise_scale, nonneg_int, run_script  # noqa: E402

from _common import cpu_model  # noqa: E402
from estimator.model.image_check import ImageChecker, ImageStats  # noqa: E402
from robot_io.sim import MockStretch, SimSensorConfig  # noqa: E402
from robot_io.specs import CAMERA_RATE_HZ  # noqa: E402
from skills.harness.fault_trials import FAULTS, PHASES, SKILLS, FaultRow, phase_windows, run_fault_trial  # noqa: E402
from skills.harness.trials import TrialSettings, prepare, run_skill  # noqa: E402

GOAL_STOP_S = 0.3
GOAL_MOTION_MM = 10.0
GOAL_PEAK_N = 25.0


def meets(row: FaultRow) -> bool:
    """Whether a row meets the goal."""
    return (row.detected and row.stop_s is not None and row.stop_s <= GOAL_STOP_S
            and row.motion_mm is not None and row.motion_mm < GOAL_MOTION_MM and row.peak_n < GOAL_PEAK_N)


def _camera_stats() -> ImageStats:
    """Image statistics of the simulated camera, as a checkpoint trained on its frames carries:
    frames every 0.5 s of each skill's own run (grasp, cover, cleaning the forearm; noiseless
    sensor) on other seeds than the table's, so the check knows every view the skills show it."""
    frames = []
    for seed, skill in ((1001, "grasp"), (1002, "cover"), (1003, "forearm")):
        robot = MockStretch(seed=seed, sensor=SimSensorConfig.noiseless())
        prepare(skill, robot)
        last = [-1.0]

        def grab(r: MockStretch) -> None:
            if r.now() - last[0] >= 0.5:
                last[0] = r.now()
                frames.append(r.get_frame().image)

        robot.add_observer(grab)
        run_skill(skill, robot)
    return ImageStats.from_images(frames)


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="bench_faults", description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=nonneg_int, default=0, help="seed of the scenes, the sensor and the injection times")
    ap.add_argument("--skills", default=",".join(SKILLS),
                    help=f"comma-separated skills to inject into (default {','.join(SKILLS)})")
    ap.add_argument("--faults", default=",".join(FAULTS), help="comma-separated faults to inject (default: all of them)")
    ap.add_argument("--noise-scale", type=noise_scale, default=1.0, help="simulated sensor error, times the default")
    ap.add_argument("--latency-frames", type=int, default=None,
                    help=f"estimate latency in camera frames at {CAMERA_RATE_HZ:g} Hz (0-12; default the simulated sensor's 2)")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows as JSON")
    args = ap.parse_args(argv)
    skills = [s for s in args.skills.split(",") if s]
    faults = [f for f in args.faults.split(",") if f]
    for name, known, what in ((skills, SKILLS, "skill"), (faults, FAULTS, "fault")):
        bad = [n for n in name if n not in known]
        if bad:
            ap.error(f"unknown {what}(s) {', '.join(bad)}; choose from {', '.join(known)}")
    if args.latency_frames is not None and not 0 <= args.latency_frames <= MAX_SWEEP_FRAMES:
        ap.error(f"--latency-frames must be 0-{MAX_SWEEP_FRAMES}, got {args.latency_frames}")
    settings = replace(TrialSettings(seed=args.seed, latency_frames=args.latency_frames), noise_scale=args.noise_scale)
    print(f"CPU: {cpu_model()} (figures are simulated time; the host does not change them)")
    latency = settings.sensor().latency_frames
    print(f"seed {args.seed}, sensor noise scale {args.noise_scale:g}, latency {latency} frames ({1000 * latency / CAMERA_RATE_HZ:.0f} ms)\n")
    header = (f"{'skill':<6} {'fault':<14} {'phase':<8} {'detected':<8} {'reason':<16} {'stop s':>6} "
              f"{'motion mm':>9} {'peak N':>6} {'left N':>6} {'back mm':>7}")
    print(header)
    print("-" * len(header))
    rows: list[FaultRow] = []
    started = time.perf_counter()
    checker = ImageChecker(_camera_stats())
    for skill in skills:
        windows = phase_windows(skill, args.seed, settings)
        for fault in faults:
            for phase in PHASES:
                if fault == "no_estimate" and phase == "contact":
                    continue  # it never delivers: there is no contact to inject it in
                row = run_fault_trial(skill, fault, "approach" if fault == "no_estimate" else phase, args.seed, windows,
                                      settings, image_check=checker.check)
                if fault == "no_estimate":
                    row.phase = "start"
                rows.append(row)
                flag = "" if meets(row) else "  <- goal missed"
                print(f"{skill:<6} {fault:<14} {row.phase:<8} {'yes' if row.detected else 'NO':<8} {row.reason:<16} "
                      f"{_fmt(row.stop_s, '6.3f')} {_fmt(row.motion_mm, '9.1f')} {row.peak_n:6.1f} {row.left_n:6.2f} "
                      f"{row.backed_off_mm:7.0f}{flag}", flush=True)
    ok = [r for r in rows if meets(r)]
    detected = sum(r.detected for r in rows)
    worst_stop = max((r.stop_s for r in rows if r.stop_s is not None), default=float("nan"))
    worst_mm = max((r.motion_mm for r in rows if r.motion_mm is not None), default=float("nan"))
    peak = max(r.peak_n for r in rows)
    print(f"\n{detected}/{len(rows)} detected with the right reason; worst time to rest {worst_stop:.3f} s "
          f"(goal {GOAL_STOP_S} s), worst motion {worst_mm:.1f} mm (goal < {GOAL_MOTION_MM:g}), "
          f"peak true force {peak:.1f} N (goal < {GOAL_PEAK_N:g})")
    print(f"{len(ok)}/{len(rows)} rows meet the goal: {'GOAL MET' if len(ok) == len(rows) else 'GOAL MISSED'} "
          f"({time.perf_counter() - started:.0f} s wall)")
    if args.json is not None:
        args.json.write_text(json.dumps([r.to_dict() for r in rows], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script("bench_faults", main))
