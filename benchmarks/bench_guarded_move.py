"""How far a force-guarded descent goes past the touch, and how often sensor noise stops it in the air.

Each run lowers the lift of a ``MockStretch`` (default start: wrist pitched -45° over the
blanket's edge, fingertips about 12 cm above it) at 3 cm/s with :func:`controllers.guarded.guarded_move`,
tared at the start, until the base-frame vertical force exceeds 3 N on the default number of
consecutive new estimates (``DEFAULT_DEBOUNCE``). The simulated sensor is the default one (the
paper's test-set error, 2 frames of latency, 2 % dropped frames) with its error scaled by
``noise_scale`` (0 = exact values, still late by the latency).

``main()`` prints one row per noise scale (0, 1, 2), over ``runs`` seeds:

- ``overshoot mean/max`` (mm): travel from the trip (the moment the controller decided to stop)
  to rest, the result's ``overshoot``;
- ``past 3 N mean/max`` (mm): travel from the moment the TRUE contact force crossed 3 N to rest,
  the distance ``expected_stopping_distance`` is meant to bound;
- ``expected`` (mm): the result's ``expected_stopping_distance``;
- ``F rest`` (N): mean true vertical contact force at rest, over the runs that touched;
- ``false trips``: runs that stopped while the true contact force was zero;
- ``no contact``: runs that ended another way (max travel, safety stop).

``--stiffness`` also runs ``skills.grasp_blanket`` (its descent at 2 cm/s, slowed to 0.75 cm/s
once the force starts to rise, then the confirmation at rest) on mattresses of 200, 800, 2,000
and 4,000 N/m per contact sphere at 0, 1 and 2 times the paper's error, over ``--runs`` seeds,
and prints per stiffness the largest, 90th-percentile and mean peak TRUE contact force of the
whole skill, the successes and the force-limit endings: the bound on the force after the touch
that the grasp keeps whatever the surface.

``--study`` also repeats the free-air study behind ``DEFAULT_DEBOUNCE``: the share of seeds in
which a tared sensor at rest in the air reads more than 3 N vertically on at least k
consecutive new estimates within 5 s. No timing is measured.

``--latencies 2,4,6,8`` runs that study at each latency (frames at 30 Hz), to show the bound
the delay-scaled speed keeps (:func:`controllers.guarded.bounded_speed`).

``--stiffest`` descends at 2 cm/s onto the stiffest mattress the scene allows (20,000 N/m per
fingertip), exact estimates at each of ``--latencies``, once with ``SafetyConfig.contact_stiffness``
set to it (two fingertips: 40,000 N/m) and once without, and prints the speed each ran at, the
peak true force and how it ended.

Run: python benchmarks/bench_guarded_move.py [--runs 20] [--stiffness] [--stiffest] [--latencies 2,4,6,8] [--study]
                                           [--study-seeds 2000]
"""

from __future__ import annotations

import numpy as np

from controllers.frames import CompensatedWrench
from controllers.guarded import DEFAULT_DEBOUNCE, GuardedMoveConfig, StopCondition, guarded_move
from robot_io.sim import MockStretch, SimSensorConfig
from robot_io.sim import ForceWatch
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.cli import OneLineParser, latency_list, positive_int, run_script

SPEED = 0.03  # m/s
THRESHOLD = 3.0  # N, vertical, up


def _contact_z(robot: MockStretch) -> float:
    """True vertical contact force in the base frame (N), without the weight change."""
    r = robot.kinematics.sensor_to_base(robot.get_status())
    return float((r @ robot.contact_wrench()[:3])[2])


def _crossing_travel() -> float:
    """Lift travel (m) from the default start at which the true vertical contact force exceeds 3 N.

    The geometry and the contact model do not depend on the seed; found once with a plain
    velocity command stepped every physics step (0.3 mm resolution at 3 cm/s).
    """
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
    lift0 = robot.get_status().position("lift")
    robot.set_velocity("lift", -SPEED)
    while _contact_z(robot) <= THRESHOLD and robot.now() < 30.0:
        robot.sleep(0.01)
    return lift0 - robot.get_status().position("lift")


class _TouchLog:
    """Passes the sensor through and notes whether the gripper touches anything at each read."""

    def __init__(self, robot: MockStretch) -> None:
        self.robot, self.inner, self.touching = robot, robot.wrench_sensor, []

    def read(self):  # type: ignore[no-untyped-def]
        self.touching.append((self.robot.now(), bool(np.any(self.robot.contact_wrench()[:3]))))
        return self.inner.read()

    def touching_at(self, t: float) -> bool:
        return [c for tt, c in self.touching if tt <= t + 1e-9][-1]


def guarded_figures(noise_scale: float, runs: int = 20) -> dict[str, float | int]:
    """Run ``runs`` seeded guarded descents (seeds 0..runs-1) and summarize them.

    Returns (distances in m, forces in N): ``overshoot_mean``, ``overshoot_max``,
    ``past_threshold_mean``, ``past_threshold_max`` (travel after the true force crossed 3 N,
    over the runs that touched), ``expected_stopping_distance``, ``contact_force_mean`` (true
    vertical contact force at rest, over the runs that touched), ``false_trips`` (stopped while
    touching nothing), ``no_contact`` (ended without a trip), ``runs``.
    """
    crossing = _crossing_travel()
    overshoot, past, force = [], [], []
    false_trips = no_contact = 0
    expected = float("nan")
    stop = StopCondition(force_axis="z", force_threshold=THRESHOLD)
    for seed in range(runs):
        robot = MockStretch(seed=seed, sensor=SimSensorConfig().scaled(noise_scale))
        log = _TouchLog(robot)
        res = guarded_move(robot, log, GuardedMoveConfig(speed=-SPEED, stop=stop, tare=True), joint="lift",
                           max_travel=0.2, timeout=20.0)
        expected = res.expected_stopping_distance
        if not res.contact:
            no_contact += 1
            continue
        overshoot.append(res.overshoot)
        if not log.touching_at(res.trip_time):
            false_trips += 1
            continue
        past.append(res.travel - crossing)
        force.append(_contact_z(robot))

    def stat(xs: list[float], f) -> float:  # type: ignore[no-untyped-def]
        return float(f(xs)) if xs else float("nan")

    return {
        "runs": runs,
        "overshoot_mean": stat(overshoot, np.mean),
        "overshoot_max": stat(overshoot, np.max),
        "past_threshold_mean": stat(past, np.mean),
        "past_threshold_max": stat(past, np.max),
        "expected_stopping_distance": expected,
        "contact_force_mean": stat(force, np.mean),
        "false_trips": false_trips,
        "no_contact": no_contact,
    }


def free_air_runs(seeds: int = 2000, seconds: float = 5.0, noise_scale: float = 1.0, longest: int = 6) -> list[float]:
    """Share of seeds in which a tared sensor in free air reads Fz > 3 N on >= k consecutive new estimates.

    Default start pose, robot at rest, ``seconds`` of reading after a 15-estimate tare; the
    returned list holds the shares for k = 1..``longest``.
    """
    counts = np.zeros(longest, dtype=int)
    for seed in range(seeds):
        robot = MockStretch(seed=seed, sensor=SimSensorConfig().scaled(noise_scale))
        src = CompensatedWrench(robot.wrench_sensor, robot)
        src.tare()
        last, run, best = None, 0, 0
        end = robot.now() + seconds
        while robot.now() < end:
            robot.sleep(1 / CAMERA_RATE_HZ)
            est = src.read()
            if est is None or est.seq == last:
                continue
            last = est.seq
            run = run + 1 if est.wrench[2] > THRESHOLD else 0
            best = max(best, run)
        counts[: min(best, longest)] += 1
    return (counts / seeds).tolist()


def stiffest_descent(latency_frames: int, contact_stiffness: float | None):  # type: ignore[no-untyped-def]
    """A guarded lift descent at 2 cm/s onto the stiffest mattress the scene allows
    (``STIFFNESS_MAX`` per contact sphere, no damping), exact estimates ``latency_frames``
    late, under a monitor with ``SafetyConfig.contact_stiffness``: the
    :class:`~controllers.GuardedMoveResult` and the peak true contact force (N)."""
    from dataclasses import replace

    from controllers import SafetyConfig, SafetyMonitor
    from robot_io.sim import SceneConfig
    from robot_io.sim.scene import STIFFNESS_MAX

    scene = SceneConfig(mattress_stiffness=STIFFNESS_MAX, mattress_damping=0.0)
    sensor = replace(SimSensorConfig.noiseless(), latency_frames=latency_frames)
    robot = MockStretch(seed=6, scene=scene, sensor=sensor, lift=0.70)  # about 2 cm above the blanket
    watch = ForceWatch().attach(robot)
    monitor = SafetyMonitor(robot, SafetyConfig(contact_stiffness=contact_stiffness))
    robot.sleep(0.5)
    res = guarded_move(robot, robot.wrench_sensor,
                       GuardedMoveConfig(speed=-0.02,
                                         stop=StopCondition(force_axis="z", force_threshold=THRESHOLD, debounce=3),
                                         tare=True), joint="lift", monitor=monitor, max_travel=0.1, timeout=60.0)
    return res, watch.peak_n


STIFFNESSES = (200.0, 800.0, 2000.0, 4000.0)  # N/m per contact sphere, a topper to a table


def grasp_peak_forces(stiffness: float, noise_scale: float, runs: int,
                      latency_frames: int = 2) -> dict[str, float | int]:
    """``skills.grasp_blanket`` on the default scene with a mattress of ``stiffness`` (N/m per
    contact sphere), the sensor ``latency_frames`` late (at 30 Hz), seeds 0..runs-1: peak true
    contact force (N, ``||F||`` of the whole skill) max, 90th percentile and mean; successes;
    force-limit endings."""
    from dataclasses import replace

    import skills
    from robot_io.sim import SceneConfig

    peaks, ok, limit = [], 0, 0
    for seed in range(runs):
        sensor = replace(SimSensorConfig().scaled(noise_scale), latency_frames=latency_frames)
        robot = MockStretch(seed=seed, scene=SceneConfig(mattress_stiffness=stiffness), sensor=sensor)
        watch = ForceWatch().attach(robot)  # the largest true contact force (N)
        res = skills.grasp_blanket(robot)
        peaks.append(watch.peak_n)
        ok += bool(res.success)
        limit += res.reason == "force_limit"
    return {"max": float(np.max(peaks)), "p90": float(np.percentile(peaks, 90)), "mean": float(np.mean(peaks)),
            "successes": ok, "force_limit": limit}


def main() -> None:
    parser = OneLineParser(prog="bench_guarded_move", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=positive_int, default=20, help="seeded descents per noise scale")
    parser.add_argument("--study", action="store_true", help="also run the free-air debounce study")
    parser.add_argument("--stiffness", action="store_true",
                        help="also print grasp_blanket's peak true force per mattress stiffness")
    parser.add_argument("--study-seeds", type=positive_int, default=2000, help="with --study: seeded free-air runs")
    parser.add_argument("--latencies", type=latency_list, default=[2],
                        help=f"with --stiffness or --stiffest: comma-separated latencies in frames at {CAMERA_RATE_HZ:g} Hz "
                             "(e.g. 2,4,6,8)")
    parser.add_argument("--stiffest", action="store_true",
                        help="also descend onto the stiffest mattress the scene allows, with and without "
                             "SafetyConfig.contact_stiffness, at each of --latencies")
    args = parser.parse_args()
    latencies = args.latencies
    print(f"guarded lift descent at {SPEED * 100:.0f} cm/s, vertical force > {THRESHOLD} N, "
          f"debounce {DEFAULT_DEBOUNCE}, {args.runs} seeds per row")
    print(f"{'noise':>5} | {'overshoot mean/max (mm)':>23} | {'past 3 N mean/max (mm)':>22} | {'expected (mm)':>13} | "
          f"{'F rest (N)':>10} | {'false trips':>11} | {'no contact':>10}")
    for scale in (0.0, 1.0, 2.0):
        f = guarded_figures(scale, args.runs)
        print(f"{scale:5.1f} | {f['overshoot_mean'] * 1e3:11.2f} / {f['overshoot_max'] * 1e3:5.2f}     | "
              f"{f['past_threshold_mean'] * 1e3:10.2f} / {f['past_threshold_max'] * 1e3:5.2f}    | "
              f"{f['expected_stopping_distance'] * 1e3:13.2f} | {f['contact_force_mean']:10.2f} | "
              f"{f['false_trips']:11d} | {f['no_contact']:10d}")
    if args.stiffness:
        print(f"\ngrasp_blanket's peak true contact force (N) per mattress stiffness, {args.runs} seeds per row")
        print(f"{'frames':>6} | {'N/m':>5} | {'noise':>5} | {'max':>5} | {'p90':>5} | {'mean':>5} | {'success':>7} | force_limit")
        for frames in latencies:
            for k in STIFFNESSES:
                for scale in (0.0, 1.0, 2.0):
                    g = grasp_peak_forces(k, scale, args.runs, frames)
                    print(f"{frames:6d} | {k:5.0f} | {scale:5.1f} | {g['max']:5.1f} | {g['p90']:5.1f} | {g['mean']:5.1f} | "
                          f"{g['successes']:>3}/{args.runs:<3} | {g['force_limit']}", flush=True)
    if args.stiffest:
        from robot_io.sim.scene import STIFFNESS_MAX

        print(f"\n2 cm/s descent onto {STIFFNESS_MAX:g} N/m per fingertip (no damping), exact estimates")
        print(f"{'frames':>6} | {'contact_stiffness':>17} | {'speed (mm/s)':>12} | {'peak N':>6} | ending")
        for frames in latencies:
            for k in (2 * STIFFNESS_MAX, None):
                res, peak = stiffest_descent(frames, k)
                label = "none" if k is None else f"{k:g} N/m"
                print(f"{frames:6d} | {label:>17} | {1000 * res.moved_speed:12.2f} | {peak:6.1f} | {res.stop_reason}",
                      flush=True)
    if args.study:
        shares = free_air_runs(args.study_seeds)
        print(f"\nfree air, tared, 5 s at rest, {args.study_seeds} seeds: share with Fz > {THRESHOLD} N on >= k "
              "consecutive new estimates")
        print("  " + "  ".join(f"k={k}: {100 * s:5.2f} %" for k, s in enumerate(shares, start=1)))


if __name__ == "__main__":
    raise SystemExit(run_script("bench_guarded_move", main))
