"""grasp_blanket and cover_manikin on the simulated Stretch: success, failure modes, determinism."""

from __future__ import annotations

import dataclasses
import json

import pytest

import skills
from controllers import SafetyConfig, SlowDown
from robot_io import ForwardingDriver
from robot_io.sim import MockStretch, SceneConfig, SimSensorConfig
from robot_io.sim import ForceWatch, judge_cover, judge_grasp


def _split(config: type, kwargs: dict[str, object]) -> dict[str, object]:
    """A skill's keyword arguments from ``kwargs``: those naming a field of ``config`` go into
    ``config=config(...)``, the rest (threshold, sensor, safety) stay as they are."""
    names = {f.name for f in dataclasses.fields(config)}
    out = {k: v for k, v in kwargs.items() if k not in names}
    settings = {k: v for k, v in kwargs.items() if k in names}
    if settings:
        out["config"] = config(**settings)
    return out


def _at_rest(robot: MockStretch) -> bool:
    robot.sleep(0.5)
    return not robot.get_status().is_moving()


def test_grasp_blanket_as_the_first_call() -> None:
    robot = MockStretch(seed=0)
    res = skills.grasp_blanket(robot, threshold=3.0)
    assert res.success and res.reason == "done"
    assert robot.world.blanket_state().grasped
    assert res.metrics["contact_force_n"] > 3.0  # the estimate that tripped the descent
    assert res.metrics["aperture_after_close_m"] > 0.005  # the blanket between the fingertips
    truth = judge_grasp(robot)
    assert truth.success and truth.metrics["blanket_lifted_m"] >= 0.05
    phases = {p.phase for p in res.trace}
    assert {"descend", "close", "lift"} <= phases
    json.dumps(res.to_dict(), allow_nan=False)  # JSON-serializable, trace included
    assert _at_rest(robot)


def test_cover_manikin_after_the_grasp_and_from_a_handed_blanket() -> None:
    robot = MockStretch(seed=0)
    assert skills.grasp_blanket(robot).success
    res = skills.cover_manikin(robot, threshold=2.5)
    assert res.success and res.reason == "done"
    assert judge_cover(robot).success and judge_cover(robot).metrics["covers_target"]
    assert res.metrics["pull_force_n"] > 2.5
    assert not robot.world.blanket_state().grasped  # released over the manikin
    handed = MockStretch(seed=1, lift=0.75)
    handed.hand_blanket()
    assert skills.cover_manikin(handed).success


def test_a_grasp_that_closes_on_the_mattress_beside_the_blanket_is_no_success() -> None:
    """The gripper 25 cm ahead of the blanket's edge: the descent stops on the bare mattress and
    the fingers close on nothing. The skill knows it from the aperture (no false success)."""
    x = MockStretch(seed=0).get_status().position("base_x")
    robot = MockStretch(seed=0, base_x=x + 0.25)
    res = skills.grasp_blanket(robot)
    assert not res.success and res.reason == "not_grasped", (res.reason, res.metrics)
    assert res.metrics["aperture_after_close_m"] < 0.003
    assert not judge_grasp(robot).success


def test_the_blanket_skills_on_another_driver_class() -> None:
    """One code path: on a driver that only forwards to the simulated Stretch each skill does
    exactly what it does on the MockStretch itself."""
    for skill, handed in ((skills.grasp_blanket, False), (skills.cover_manikin, True)):
        runs = []
        for wrap in (False, True):
            robot = MockStretch(seed=2)
            if handed:
                robot.hand_blanket()
            res = skill(ForwardingDriver(robot) if wrap else robot)
            runs.append((res.to_dict(with_trace=False), judge_grasp(robot) if not handed else judge_cover(robot)))
        assert runs[0] == runs[1]
        assert runs[0][0]["success"] and runs[0][1].success


def test_grasp_fails_safe_without_contact() -> None:
    robot = MockStretch(seed=0)
    res = skills.grasp_blanket(robot, config=skills.GraspConfig(max_travel=0.05))  # the blanket is ~12 cm below
    assert not res.success and res.reason == "no_contact"
    assert not robot.world.blanket_state().grasped
    assert _at_rest(robot)


def test_grasp_fails_safe_when_the_sensor_goes_stale() -> None:
    robot = MockStretch(seed=0)
    robot.sleep(0.5)
    robot.wrench_sensor.fail()
    res = skills.grasp_blanket(robot)
    assert not res.success and res.reason == "stale_estimate"
    assert _at_rest(robot)


def test_grasp_fails_safe_over_the_force_limit() -> None:
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
    res = skills.grasp_blanket(robot, threshold=3.0, safety=SafetyConfig(force_limit=4.0))
    assert not res.success and res.reason == "force_limit"
    assert "exceeds 4.0 N" in res.metrics["error"]
    assert _at_rest(robot)


@pytest.mark.parametrize("bed_height, stiffness", [(0.70, 3000.0), (0.72, 2000.0)])
def test_cover_lowers_onto_a_high_firm_bed_under_the_force_limit(bed_height, stiffness) -> None:
    """A high bed puts the mattress within the cover's 8 cm lowering; unguarded at the lift's
    default speed the fingertips pressed into it at 200 N (0.70 m, 3,000 N/m) and 80 N before the
    force limit stopped them. The guarded lowering stops on the touch, far below the limit. (The
    default start moves with the bed; this one is the default bed's, 0.80 m, as a lab that keeps
    one start pose for every bed would have it.)"""
    import numpy as np

    robot = MockStretch(seed=3, scene=SceneConfig(bed_height=bed_height, mattress_stiffness=stiffness),
                        sensor=SimSensorConfig().scaled(0.0), lift=0.80)
    watch = ForceWatch().attach(robot)  # the largest true contact force (N)
    robot.hand_blanket()
    res = skills.cover_manikin(robot)
    assert res.success, (res.reason, res.metrics)
    assert res.metrics["lowered_m"] < 0.08 and res.metrics["lower_contact"]  # it stopped on the mattress
    assert watch.peak_n < 20.0


def test_cover_fails_without_a_blanket_or_when_never_taut() -> None:
    robot = MockStretch(seed=0)
    res = skills.cover_manikin(robot)
    assert not res.success and res.reason == "not_holding_blanket"
    robot.hand_blanket()
    short = skills.cover_manikin(robot, config=skills.CoverConfig(max_travel=0.2))  # the blanket goes taut only ~0.65 m ahead
    assert not short.success and short.reason == "no_contact"
    assert robot.world.blanket_state().grasped  # still held: it failed safe, did not let go
    assert _at_rest(robot)


def test_same_seed_same_result() -> None:
    scene = SceneConfig.randomized(__import__("numpy").random.default_rng(7))
    a = skills.grasp_blanket(MockStretch(seed=7, scene=scene)).to_dict()
    b = skills.grasp_blanket(MockStretch(seed=7, scene=scene)).to_dict()
    assert a == b


def test_the_blanket_skills_refuse_unsafe_arguments_before_moving() -> None:
    """One contract for every skill: a bad argument raises, naming it, and nothing moves."""
    robot = MockStretch(seed=0)
    before = robot.get_status().positions()
    for kwargs, match in [
        (dict(threshold=25.0), "force limit"),           # at the monitor's default 25 N limit
        (dict(threshold=3.0, safety=SafetyConfig(force_limit=2.0)), "force limit"),
        (dict(threshold=float("nan")), "threshold"),
        (dict(speed=-0.03), "speed"),                    # refused, not silently flipped
        (dict(speed=1.0), "max speed"),
        (dict(lift_height=0.5), "room"),                 # checked before the descent, not after the grasp
        (dict(max_travel=0.0), "max_travel"),
        (dict(debounce=0), "debounce"),
        (dict(relieve=float("inf")), "relieve"),
        (dict(threshold=2.0), "slow_down"),              # the descent would slow at its own stop
    ]:
        with pytest.raises(ValueError, match=match):
            skills.grasp_blanket(robot, **_split(skills.GraspConfig, kwargs))
    with pytest.raises(TypeError, match="read"):
        skills.grasp_blanket(robot, sensor=42)
    assert robot.get_status().positions() == before
    robot.hand_blanket()
    before = robot.get_status().positions()
    for kwargs in (dict(threshold=30.0), dict(speed=-0.05), dict(lower_by=float("nan")), dict(timeout=-1.0),
                   dict(probe_pull=25.0), dict(lower_speed=0.0), dict(threshold=0.5),
                   dict(lower_slow_down=SlowDown(threshold=4.0, speed=0.004))):
        with pytest.raises(ValueError):
            skills.cover_manikin(robot, **_split(skills.CoverConfig, kwargs))
    assert robot.get_status().positions() == before


class _Burst:
    """The robot's own sensor plus ``newtons`` of upward base-frame force on every estimate
    captured in [``start``, ``start + length``) s of driver time: a run of noise in free air."""

    def __init__(self, robot: MockStretch, start: float, length: float, newtons: float) -> None:
        self.robot, self.inner = robot, robot.wrench_sensor
        self.start, self.end, self.newtons = start, start + length, newtons

    def read(self):  # type: ignore[no-untyped-def]
        import numpy as np
        from dataclasses import replace

        est = self.inner.read()
        if est is None or not (self.start <= est.t < self.end):
            return est
        r = self.robot.kinematics.sensor_to_base(self.robot.get_status())
        push = np.r_[r.T @ np.array([0.0, 0.0, self.newtons]), 0.0, 0.0, 0.0]
        return replace(est, wrench=est.wrench + push, raw=None if est.raw is None else est.raw + push)


class _Bursts(_Burst):
    """Bursts of ``newtons`` for ``length`` s every ``every`` s from ``start`` on."""

    def __init__(self, robot: MockStretch, start: float, length: float, newtons: float, every: float) -> None:
        super().__init__(robot, start, length, newtons)
        self.first, self.every, self.length = start, every, length

    def read(self):  # type: ignore[no-untyped-def]
        est = self.inner.read()
        if est is not None and est.t >= self.first:  # the burst that this estimate falls in
            self.start = self.first + ((est.t - self.first) // self.every) * self.every
            self.end = self.start + self.length
        return super().read()


def test_grasp_gives_up_when_the_stops_are_never_confirmed() -> None:
    """A burst of noise every 0.9 s in free air: each stops the descent and none is confirmed at
    rest, so after 12 the grasp says ``unconfirmed_contact`` (not ``no_contact``: a contact-like
    force kept appearing) and closes on nothing."""
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
    bursts = _Bursts(robot, start=robot.now() + 3.0, length=0.25, newtons=6.0, every=0.9)
    res = skills.grasp_blanket(robot, sensor=bursts, config=skills.GraspConfig(max_travel=0.08))
    assert not res.success and res.reason == "unconfirmed_contact", (res.reason, res.metrics)
    assert res.metrics["false_trips"] > 1
    assert not judge_grasp(robot).success


def test_grasp_confirms_the_contact_at_rest_and_goes_on_after_a_run_of_noise() -> None:
    """A burst of 6 N on the estimate in free air stops the descent; standing still, the mean
    force falls back below the threshold, so the grasp goes on down and takes the blanket.
    Without the confirmation the same burst ends the grasp in the air."""
    def run(confirm_s: float):  # type: ignore[no-untyped-def]
        robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
        burst = _Burst(robot, start=robot.now() + 3.0, length=0.3, newtons=6.0)  # after the 2 s tare
        return robot, skills.grasp_blanket(robot, sensor=burst, config=skills.GraspConfig(confirm_s=confirm_s))

    robot, res = run(0.5)
    assert res.success and res.reason == "done", (res.reason, res.metrics)
    assert res.metrics["false_trips"] == 1 and res.metrics["confirm_force_n"] > 3.0
    assert "confirm contact" in {p.phase for p in res.trace}
    # the descent after the unconfirmed stop goes on at the slow 0.75 cm/s (the surface may be
    # right below), the one before it ran at 2 cm/s
    first = next(i for i, p in enumerate(res.trace) if p.phase == "confirm contact")
    def top_speed(points):  # type: ignore[no-untyped-def]
        return max(abs(b.gripper_position[2] - a.gripper_position[2]) / (b.t - a.t)
                   for a, b in zip(points, points[1:]) if b.t > a.t)
    before = [p for p in res.trace[:first] if p.phase == "descend"]
    after = [p for p in res.trace[first:] if p.phase == "descend"]
    assert top_speed(before) > 0.019 and top_speed(after) < 0.0076, (top_speed(before), top_speed(after))
    robot, res = run(0.0)
    assert not res.success and res.reason == "not_grasped"
    assert res.metrics["descent_m"] < 0.06  # it stopped on the burst, ~12 cm above the blanket


@pytest.mark.parametrize("stiffness, bound", [(200.0, 6.0), (800.0, 10.0), (2000.0, 15.0), (4000.0, 25.0)])
def test_grasp_slows_down_on_the_touch_so_a_firm_mattress_stays_under_the_limit(stiffness, bound) -> None:
    """The descent runs at 2 cm/s and slows to 0.75 cm/s once the force starts to rise: the force
    at rest is the stiffness times the travel past the touch, which the speed at the touch sets.
    Noiseless, the peak is 3.4 / 6.7 / 10.1 / 18.7 N (200 / 800 / 2,000 / 4,000 N/m per contact
    sphere); 3 cm/s slowed to 1 cm/s meets the firm surface with 32.5 N, over the 25 N limit. With the paper's error the slow-down mostly trips in the
    air and the touch comes slower still (``benchmarks/bench_guarded_move.py --stiffness``)."""
    import numpy as np

    robot = MockStretch(seed=3, scene=SceneConfig(mattress_stiffness=stiffness), sensor=SimSensorConfig().scaled(0.0))
    watch = ForceWatch().attach(robot)  # the largest true contact force (N)
    res = skills.grasp_blanket(robot)
    assert res.success, (res.reason, res.metrics)
    assert watch.peak_n < bound, watch.peak_n


def _cover_peak(scene: SceneConfig, noise: float = 0.0, **kw):  # type: ignore[no-untyped-def]
    import numpy as np

    robot = MockStretch(seed=3, scene=scene, sensor=SimSensorConfig().scaled(noise))
    watch = ForceWatch().attach(robot)  # the largest true contact force (N)
    robot.hand_blanket()
    return robot, skills.cover_manikin(robot, **_split(skills.CoverConfig, kw)), watch.peak_n


def test_cover_stops_on_the_pull_over_the_blankets_sliding_drag() -> None:
    """A heavy blanket on a grippy bed drags with more than the paper's 2.5 N while it slides
    (2 kg at a friction of 0.8: 3.9 N measured here); stopped at 2.5 N it would stop at once, short of
    the shoulders. The drive's first 6 cm measure the drag and the pull stops 2.5 N over it."""
    robot, res, _ = _cover_peak(SceneConfig(blanket_mass=2.0, tether_stiffness=600.0, blanket_friction=0.8), 1.0)
    assert res.success, (res.reason, res.metrics)
    assert res.metrics["drag_n"] > 2.5 and res.metrics["drive_m"] > 0.3
    assert res.metrics["pull_force_n"] > res.metrics["drag_n"] + 2.5
    # the default blanket drags with well under a newton: the pull stops near the paper's 2.5 N
    _, light, _ = _cover_peak(SceneConfig(), 0.0)
    assert light.success and 0.0 < light.metrics["drag_n"] < 1.0


def test_cover_pulls_a_heavy_stiff_blanket_taut_under_the_limit() -> None:
    """A 2.2 kg blanket is a stiff tether (660 N/m): the pull grows by 33 N/s at 5 cm/s once it
    is taut, and the stop's 8 estimates and latency let it reach the 25 N force limit; the
    pull slows to 2 cm/s once it nears the stop."""
    _, res, peak = _cover_peak(SceneConfig(blanket_mass=2.2, tether_stiffness=660.0, blanket_friction=0.4), 1.0)
    assert res.success, (res.reason, res.metrics)
    assert peak < 20.0, peak


def test_cover_refuses_a_threshold_that_the_drag_would_carry_to_the_force_limit() -> None:
    robot, res, _ = _cover_peak(SceneConfig(blanket_mass=2.5, tether_stiffness=750.0, blanket_friction=1.0),
                                0.0, threshold=20.0)
    assert not res.success and res.reason == "blanket_too_heavy", (res.reason, res.metrics)
    assert "force limit" in res.metrics["error"] and res.metrics["drive_m"] < 0.07
    assert robot.world.blanket_state().grasped  # nothing pulled it out of the gripper


def test_a_sensor_too_noisy_for_the_skill_is_refused_before_anything_moves() -> None:
    """At 3.5 times the paper's error the force noise at rest is about 10 N: three times that
    reaches the 25 N limit from any working force, and the monitor would stop the skill on
    noise alone. Each skill says so before it moves; at the paper's error none refuses."""
    from skills.harness.trials import TASKS, prepare, run_task

    for task in TASKS[:3]:
        robot = MockStretch(seed=0, sensor=SimSensorConfig().scaled(3.5))
        prepare(task, robot)
        before = robot.get_status().positions()
        res, truth = run_task(task, robot)
        assert not res.success and res.reason == "estimate_too_noisy", (res.reason, res.metrics)
        assert "the robot did not move" in res.metrics["error"]
        assert not truth.success and truth.metrics["peak_true_force_n"] < 5.0  # at most the held blanket's load
        if task == "forearm":  # counted in the mean cleaned area as what it cleaned: nothing
            assert truth.metrics["cleaned_fraction"] == 0.0
        after = robot.get_status().positions()
        assert all(abs(after[j] - before[j]) < 1e-6 for j in ("lift", "arm", "base_x")), (before, after)
    # the tare's spread is the noise it saw, and it survives a round trip through JSON
    from robot_io import Tare

    robot = MockStretch(seed=0)
    res = skills.grasp_blanket(robot)
    assert res.success
    t = Tare.from_estimates([robot.wrench_sensor.read()] * 2)
    assert t.spread is not None and float(abs(t.spread).max()) == 0.0
    assert Tare.from_dict(t.to_dict()).to_dict() == t.to_dict()


def test_grasp_on_a_soft_mattress_met_slowly_confirms_after_going_on_down() -> None:
    """A soft mattress (238 N/m per contact sphere) met at 0.75 cm/s: the descent comes to rest
    just past 3 N and the mean at rest can read below it (bench_scenes.py seed 1, scene 8; a
    0.5 s look and resumed descents at 2 cm/s give up there after four unconfirmed stops). The
    descent goes on at the slow speed after an unconfirmed stop and looks for 1 s: it confirms
    the contact without pressing deeper for a second look."""
    import runpy
    from pathlib import Path

    import numpy as np

    from skills.harness.trials import trial_seed

    ns = runpy.run_path(str(Path(__file__).resolve().parents[1] / "benchmarks" / "bench_scenes.py"))
    seed = trial_seed(1, "grasp", 8)
    scene, drawn = ns["wide_scene"](np.random.default_rng([seed, 7]))
    assert drawn["mattress_stiffness"] < 250.0
    res = skills.grasp_blanket(MockStretch(seed=seed, scene=scene))
    assert res.success, (res.reason, res.metrics)
    assert "presses" not in res.metrics and res.metrics["confirm_force_n"] >= 3.0


def test_a_noisy_estimate_grasps_at_twice_the_papers_error() -> None:
    """At twice the paper's error, trial 2 of seed 0 (vfts-tasks --noise-scale 2) stops on noise
    in the air; pressing for a second look there confirms 3.3 N of air and closes on nothing.
    With one look per stop, 3.5 s long at that noise, and the slow descent after each false
    stop, it grasps."""
    from skills.harness.trials import TrialSettings, run_trial

    res = run_trial("grasp", 2, TrialSettings(noise_scale=2.0))["result"]
    assert res["success"], (res["reason"], res["metrics"])
    assert res["metrics"]["confirm_s"] > 3.0 and res["metrics"]["false_trips"] >= 1


def test_the_drag_probe_does_not_take_a_tightening_pull_for_drag() -> None:
    """The drag is the lower mean of the probe's last two quarters: flat at 1.5 N it reads
    1.5 N; rising from 1.5 N to 7.5 N over the second half (the blanket going taut within the
    probe) it reads the third quarter's 3.0 N, not the half's 4.5 N."""
    from types import SimpleNamespace

    from skills.blanket import _sliding_pull

    def probe(pulls):  # type: ignore[no-untyped-def]
        n = len(pulls)
        return SimpleNamespace(trace=[SimpleNamespace(travel=0.06 * i / (n - 1), wrench=[-f, 0, 0, 0, 0, 0])
                                      for i, f in enumerate(pulls)])

    import numpy as np

    flat = probe([1.5] * 41)
    assert _sliding_pull(flat, 0.06) == pytest.approx(1.5)
    rising = probe([1.5] * 20 + list(np.linspace(1.5, 7.5, 21)))
    assert _sliding_pull(rising, 0.06) == pytest.approx(3.0, abs=0.2)
    assert _sliding_pull(SimpleNamespace(trace=[]), 0.06) == 0.0


def test_cover_with_a_threshold_over_the_probes_pull() -> None:
    """A user's threshold above the probe's 8 N: the probe does not call the blanket taut below it."""
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
    robot.hand_blanket()
    res = skills.cover_manikin(robot, threshold=10.0)
    assert res.success, (res.reason, res.metrics)
    assert res.metrics["pull_force_n"] >= 10.0 and res.metrics["drive_m"] > 0.3

