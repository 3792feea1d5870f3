"""clean_limb on the simulated manikin: cleans both limbs, fails safe, is deterministic; the
same on a driver that is not the simulated Stretch's class, with the plan from the caller."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import skills
from controllers import SafetyConfig, WipingConfig
from robot_io import ForwardingDriver
from robot_io.sim import MockConfig, MockStretch
from robot_io.sim import ForceWatch, TruthLog, judge, judge_clean, plan_wipe
from skills import CleaningConfig
from skills.harness.trials import prepare


def _clean(robot: MockStretch, limb: str = "forearm", **kwargs):  # type: ignore[no-untyped-def]
    """The trial harness's way: cloth in hand, fresh markers, the scene's plan, then the
    skill; returns its result and the cleaned fraction the world measured."""
    prepare(limb, robot)
    res = skills.clean_limb(robot, plan_wipe(robot, limb), **kwargs)
    return res, robot.cleaned_fraction(limb)


@pytest.mark.parametrize("limb, floor", [("forearm", 0.9), ("thigh", 0.9)])
def test_clean_limb_on_the_default_scene(limb: str, floor: float) -> None:
    robot = MockStretch(seed=0)
    truth = TruthLog().attach(robot)  # the true contact force, observed from outside the skill
    res, cleaned = _clean(robot, limb, contact_force=5.0)
    assert res.success and res.reason == "done"
    assert cleaned >= floor  # seed 0 measured 0.996 (forearm), 0.982 (thigh)
    assert judge_clean(robot, limb).success
    assert res.metrics["wiped_fraction"] >= 0.8
    lines = res.metrics["lines"]
    assert len(lines) >= 2 and all(min(l["contact_fraction"]) > 0.5 for l in lines)
    judged = judge(limb, robot, result=res, truth=truth).metrics
    assert len(judged["lines_true_force_error_n"]) == len(lines)
    assert judged["true_force_error_n"] < 2.0  # mean | |F| - 5 N | in true contact
    json.dumps(res.to_dict(), allow_nan=False)
    robot.sleep(0.5)
    assert not robot.get_status().is_moving()


def test_clean_limb_fails_safe() -> None:
    stale = MockStretch(seed=0)
    stale.sleep(0.3)
    stale.wrench_sensor.fail()
    res, _ = _clean(stale)
    assert not res.success and res.reason == "stale_estimate"
    # a 7.5 N contact force overshoots an 8 N limit on the approach: the cloth is lifted off
    # (noiseless: with noise the skill refuses first, 0.5 N of room under the limit being too little)
    from robot_io.sim import SimSensorConfig

    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
    limit, _ = _clean(robot, contact_force=7.5, safety=SafetyConfig(force_limit=8.0))
    assert not limit.success and limit.reason == "force_limit"
    assert limit.metrics["backed_off_m"] == pytest.approx(0.03, abs=1e-3)
    assert np.linalg.norm(robot.contact_wrench()[:3]) < 0.5
    assert limit.final_position is not None
    for robot in (stale, robot):
        robot.sleep(0.5)
        assert not robot.get_status().is_moving()


def test_clean_limb_refuses_bad_arguments_before_moving() -> None:
    robot = MockStretch(seed=0)
    plan = plan_wipe(robot, "forearm")
    before = robot.get_status().positions()
    bad = [
        lambda: dict(contact_force=25.0),  # at the default 25 N force limit
        lambda: dict(contact_force=5.0, safety=SafetyConfig(force_limit=4.0)),
        lambda: dict(contact_force=float("nan")),
        lambda: dict(config=CleaningConfig(hover=-0.01)),
        lambda: dict(config=CleaningConfig(max_retries=-1)),
        lambda: dict(config=CleaningConfig(min_wiped=1.5)),
        lambda: dict(config=CleaningConfig(wiping={"approach_force": 30.0})),  # at or above the force limit
    ]
    for kwargs in bad:
        with pytest.raises(ValueError) as err:
            skills.clean_limb(robot, plan, **kwargs())
        assert str(err.value)
    with pytest.raises(TypeError, match="read"):
        skills.clean_limb(robot, plan, sensor=object())
    with pytest.raises(TypeError, match="WipePlan"):
        skills.clean_limb(robot, "forearm")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="CleaningConfig"):
        skills.clean_limb(robot, plan, config=WipingConfig())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tail"):
        plan_wipe(robot, "tail")
    assert robot.get_status().positions() == before


def test_wipe_plans_are_checked() -> None:
    with pytest.raises(ValueError, match="at least one line"):
        skills.WipePlan(())
    with pytest.raises(ValueError, match="direction"):
        skills.WipeLine((0.0, 0.0, 0.7), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="start"):
        skills.WipeLine((0.0, math.nan, 0.7), (1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="length"):
        skills.WipeLine((0.0, 0.0, 0.7), (1.0, 0.0, 0.0), length=-0.1)
    with pytest.raises(ValueError, match="lateral_offsets"):
        skills.WipePlan.across((0.0, 0.0, 0.7), (1.0, 0.0, 0.0), [0.0, math.inf])
    plan = skills.WipePlan.across((0.1, 0.2, 0.7), (2.0, 0.0, 0.0), [0.0, 0.03], length=0.2)
    assert [l.direction for l in plan.lines] == [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)]  # made unit, alternating
    assert plan.lines[1].start == pytest.approx((0.1, 0.23, 0.7))  # across: z x direction = +y


def test_the_same_run_on_another_driver_class() -> None:
    """One code path: on a driver that only forwards to the simulated Stretch the skill does
    exactly what it does on the MockStretch itself, success and every figure."""
    from skills.harness.trials import TrialSettings, make_robot, run_skill

    direct = make_robot("forearm", 0, TrialSettings())
    inner = make_robot("forearm", 0, TrialSettings())
    a = run_skill("forearm", direct).to_dict(with_trace=False)
    b = skills.clean_limb(ForwardingDriver(inner), plan_wipe(inner, "forearm"))
    assert b.to_dict(with_trace=False) == a
    assert a["success"] and inner.cleaned_fraction("forearm") == direct.cleaned_fraction("forearm") > 0.9


def test_a_plan_from_a_jogged_pose() -> None:
    """A user jogs the cloth 5 cm above the forearm's elbow end and names the direction: the
    plan starts on the limb's top below it. At 0.58 of the paper's error this single line
    wipes part of the marker on a driver that knows nothing of the world."""
    from robot_io.sim import SimSensorConfig

    inner = MockStretch(seed=0, config=MockConfig(holding_cloth=True), sensor=SimSensorConfig().scaled(1 / math.sqrt(3)))
    robot = ForwardingDriver(inner)
    start = {"base_x": 0.52, "lift": 0.86, "arm": 0.33, "wrist_pitch": -1.4}
    plan = skills.plan_from_pose(robot, start, (-1.0, 0.0, 0.0), [0.0], length=0.2, limb="forearm")
    with pytest.raises(ValueError, match="direction"):
        skills.plan_from_pose(robot, start, (0.0, 0.0, 0.0))
    res = skills.clean_limb(robot, plan)
    assert res.success and res.reason == "done", res.metrics
    assert "cleaned_fraction" not in res.metrics  # the robot cannot see the marker
    assert res.metrics["wiped_fraction"] >= 0.8
    assert inner.cleaned_fraction("forearm") > 0.3  # but the cloth really wiped the limb


def test_a_tapered_limb_gets_the_strips_its_thick_end_needs() -> None:
    """A strip cleans ±wipe_radius of arc, so it spans the least angle where the limb is
    thickest: the strips are counted for that end. A thigh tapering 0.083 -> 0.062 m (the
    scenes' thickest) is cleaned over its whole marker with the noiseless sensor; counted at
    the mean radius it got one strip fewer and cleaned 95.8 % (seed 0)."""
    from dataclasses import replace

    from robot_io.sim import SimSensorConfig
    from robot_io.sim.plans import strip_count

    scene = MockStretch(seed=0).scene
    limbs = tuple(replace(l, radius_start=0.083, radius_end=0.062) if l.name == "thigh" else l for l in scene.limbs)
    robot = MockStretch(seed=0, scene=replace(scene, limbs=limbs), sensor=SimSensorConfig.noiseless())
    thigh = {l.name: l for l in robot.scene.limbs}["thigh"]
    res, cleaned = _clean(robot, "thigh")
    assert res.success, (res.reason, res.detail)
    n = strip_count(0.083, thigh.marker_phi_max, robot.scene.wipe_radius)
    assert n > strip_count(0.5 * (0.083 + 0.062), thigh.marker_phi_max, robot.scene.wipe_radius)
    assert len(res.metrics["lines"]) >= n
    assert cleaned >= 0.97, cleaned


def _wide_limb_scene(bed_height: float, scale: float, skin: float):  # type: ignore[no-untyped-def]
    from dataclasses import replace

    from robot_io.sim import SceneConfig

    base = SceneConfig()
    limbs = tuple(replace(l, radius_start=l.radius_start * scale, radius_end=l.radius_end * scale) for l in base.limbs)
    return replace(base, bed_height=bed_height, limbs=limbs, skin_stiffness=skin)


def test_a_limb_out_of_the_lifts_reach_is_refused_before_moving_across() -> None:
    """A thigh 1.4 times the default on a 0.75 m bed: the cloth even 1.5 cm over its top needs
    more lift than the Stretch's 1.1 m. Moving across anyway ran the cloth into the thigh at
    34 N (``benchmarks/bench_scenes.py``, seed 1); the skill says so instead."""
    from robot_io.sim import SimSensorConfig

    robot = MockStretch(seed=0, scene=_wide_limb_scene(0.75, 1.4, 1500.0), sensor=SimSensorConfig.noiseless())
    watch = ForceWatch().attach(robot)  # the largest true contact force (N)
    base_x = robot.get_status().position("base_x")
    res, _ = _clean(robot, "thigh")
    assert not res.success and res.reason == "out_of_reach", (res.reason, res.metrics)
    assert "above what the lift reaches" in res.metrics["error"]
    assert watch.peak_n == 0.0 and robot.get_status().position("base_x") == pytest.approx(base_x, abs=1e-6)


def test_a_stiff_limb_is_approached_under_the_force_limit() -> None:
    """Skin of 3,800 N/m per contact sphere: the force at the approach's stop is the stiffness
    times the travel past the touch. At 1.5 cm/s, at the paper's error, seeds 0 and 1 of this
    forearm ended on the force limit (peak true force 23.7 and 26.0 N); the limb settings
    approach at 0.75 cm/s: 15.2 and 14.9 N, both cleaned."""
    from robot_io.sim import SimSensorConfig

    for seed in (0, 1):
        robot = MockStretch(seed=seed, scene=_wide_limb_scene(0.60, 1.2, 3800.0), sensor=SimSensorConfig())
        watch = ForceWatch().attach(robot)  # the largest true contact force (N)
        res, _ = _clean(robot)
        assert res.success and watch.peak_n < 20.0, (res.reason, watch.peak_n)


def test_a_limb_beyond_the_arms_travel_is_refused_not_a_driver_error() -> None:
    """A thigh 20 cm farther across the bed: its first line needs the arm at 0.61 m, past its
    0.52 m. Commanding it anyway raised the driver's JointLimitError mid-skill (``driver_error``;
    a wide scene of bench_scenes.py seed 3 did, 1 mm past); the skill says ``out_of_reach``
    before it moves across, and a start within 1 cm of the limit is wiped from the limit."""
    from dataclasses import replace

    from robot_io.sim import SceneConfig, SimSensorConfig

    base = SceneConfig()
    limbs = tuple(replace(l, start=(l.start[0], l.start[1] - 0.2), end=(l.end[0], l.end[1] - 0.2))
                  if l.name == "thigh" else l for l in base.limbs)
    robot = MockStretch(seed=0, scene=replace(base, limbs=limbs), sensor=SimSensorConfig.noiseless())
    arm = robot.get_status().position("arm")
    res, _ = _clean(robot, "thigh")
    assert not res.success and res.reason == "out_of_reach", (res.reason, res.metrics)
    assert "needs arm at 0.61" in res.metrics["error"]
    assert robot.get_status().position("arm") == pytest.approx(arm, abs=1e-6)


def test_a_line_start_just_past_the_arms_limit_is_wiped_from_the_limit() -> None:
    """bench_scenes.py seed 3, thigh scene 0: one line's start 1 mm past the arm's 0.52 m."""
    import runpy
    from pathlib import Path

    from skills.harness.trials import TrialSettings, trial_seed

    ns = runpy.run_path(str(Path(__file__).resolve().parents[1] / "benchmarks" / "bench_scenes.py"))
    seed = trial_seed(3, "thigh", 0)
    scene, _ = ns["wide_scene"](np.random.default_rng([seed, 7]))
    robot = MockStretch(seed=seed, scene=scene, sensor=TrialSettings(seed=3).sensor())
    res, cleaned = _clean(robot, "thigh")
    assert res.reason in ("done", "not_wiped"), (res.reason, res.metrics.get("error"))
    assert len(res.metrics["lines"]) >= 6 and cleaned > 0.7
