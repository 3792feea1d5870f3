"""The wiping law (pure) and the wiping controller on the simulated Stretch's forearm.

Bounds on the simulated runs are measured values with margin (default config, seed 0):
noiseless sensor: estimated and true contact 100 % of every pass's cycles, true force error
0.09 N, 69 % of the forearm's marker cleaned; default (paper-like) noise: contact >= 84 % per
pass (estimated 86 %), true force error 0.82 N, 72 % cleaned. One pass along the whole top of
the forearm cleans a strip ~4 cm wide of the 6 cm wide marker, so ~0.7 is the most a
back-and-forth along one line can clean.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from controllers.safety import SafetyConfig, SafetyMonitor
from controllers.wiping import LimbWipingConfig, WipingConfig, WipingResult, cartesian_to_joints, wipe, wiping_step
from robot_io import WrenchEstimate
from robot_io.sim import MockConfig, MockStretch, SimSensorConfig, TruthLog, WipeTruth, judge_wipe

NOISELESS = SimSensorConfig.noiseless()
K_F = 5.0
UP = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])


def law(force, direction=X, **kw):
    kw.setdefault("gain", 0.0002)
    kw.setdefault("step", 0.001)
    kw.setdefault("max_normal_step", 0.002)
    return wiping_step(force, K_F, direction, **kw)


def forearm_robot(seed: int = 0, sensor: SimSensorConfig | None = None) -> MockStretch:
    """The cloth (2.5 cm sphere at the grasp centre) 7 cm above the forearm's top at x = 0.43."""
    return MockStretch(seed=seed, sensor=sensor, config=MockConfig(holding_cloth=True),
                       base_x=0.45, lift=0.9, arm=0.33, wrist_pitch=-1.4)


def mattress_robot(arm: float) -> MockStretch:
    """The cloth over bare mattress (no limb) at world x = 0.1, y = -0.17 - arm."""
    return MockStretch(seed=0, sensor=NOISELESS, config=MockConfig(holding_cloth=True),
                       base_x=0.12, lift=0.85, arm=arm, wrist_pitch=-1.4)


def at_rest(robot: MockStretch) -> bool:
    return not robot.get_status().is_moving()


def reversal_cycles(result: WipingResult) -> list:
    return [c for c in result.trace if c.phase == "reverse"]


#: The wipe phase's cycles: the law's (``wipe``, ``reverse``) and those without a new estimate.
WIPING = ("wipe", "coast", "reverse")


def judged_wipe(robot: MockStretch, sensor, direction, config: WipingConfig | None = None,
                **kwargs) -> tuple[WipingResult, WipeTruth, TruthLog]:
    """:func:`wipe` with the simulation's truth observed from outside (a :class:`TruthLog`
    attached first): the result, its figures by the truth (:func:`judge_wipe`) and the log."""
    log = TruthLog().attach(robot)
    res = wipe(robot, sensor, direction, config, **kwargs)
    return res, judge_wipe(res.trace, log, (config or WipingConfig()).contact_force), log


# ------------------------------------------------------------------------------------- the law
def test_pressing_too_hard_steps_away_from_the_surface() -> None:
    s = law([0.0, 0.0, 8.0])  # the surface below pushes up with 8 N > k_F
    assert s.in_contact
    np.testing.assert_allclose(s.normal, UP)
    np.testing.assert_allclose(s.normal_part, [0.0, 0.0, 0.0002 * 3.0], atol=1e-15)
    assert s.displacement[2] > 0  # up, away from the surface


def test_pressing_too_light_steps_toward_the_surface() -> None:
    s = law([0.0, 0.0, 3.0])
    np.testing.assert_allclose(s.normal_part, [0.0, 0.0, -0.0002 * 2.0], atol=1e-15)
    assert s.displacement[2] < 0


def test_exactly_the_contact_force_gives_no_normal_motion() -> None:
    s = law([3.0, 0.0, 4.0])  # |F| = 5 N, tilted
    np.testing.assert_allclose(s.normal_part, np.zeros(3), atol=1e-15)
    np.testing.assert_allclose(s.displacement, s.tangential_part)


@pytest.mark.parametrize("seed", range(5))
def test_tangential_part_is_orthogonal_to_the_force_and_has_the_step_length(seed: int) -> None:
    rng = np.random.default_rng(seed)
    f = rng.normal(size=3) * 4 + [0, 0, 5]
    d = rng.normal(size=3)
    n = f / np.linalg.norm(f)
    assume_not_parallel = np.linalg.norm(d / np.linalg.norm(d) - (d @ n) / np.linalg.norm(d) * n)
    assert assume_not_parallel > 0.2
    s = law(f, d, step=0.004)
    assert abs(s.tangential_part @ n) < 1e-12
    assert np.linalg.norm(s.tangential_part) == pytest.approx(0.004, rel=1e-12)
    assert s.tangential_part @ d > 0  # toward the wiping direction
    np.testing.assert_allclose(s.displacement, s.normal_part + s.tangential_part)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_direction_parallel_to_the_force_gives_no_tangential_part(sign: float) -> None:
    s = law([0.0, 0.0, 6.0], sign * UP)
    np.testing.assert_array_equal(s.tangential_part, np.zeros(3))
    assert np.all(np.isfinite(s.displacement))


def test_tangential_part_tapers_continuously_near_parallel() -> None:
    lengths = []
    for deg in (0.0, 2.0, 5.0, 9.0, 15.0):
        a = math.radians(deg)
        s = law([0.0, 0.0, 5.0], [math.sin(a), 0.0, math.cos(a)], step=0.001)
        lengths.append(np.linalg.norm(s.tangential_part))
    assert lengths[0] == 0.0 and lengths[-1] == pytest.approx(0.001)
    assert all(a < b for a, b in zip(lengths, lengths[1:-1]))  # grows with the angle inside 10 deg


@pytest.mark.parametrize("force", [[0.0, 0.0, 0.0], [1e-12, 0.0, 0.0], [0.1, -0.2, 0.1]])
def test_no_contact_searches_along_the_last_normal(force) -> None:
    normal = np.array([0.6, 0.0, 0.8])
    s = law(force, last_normal=normal * 3, min_force=0.5, search_step=0.0005)
    assert not s.in_contact
    np.testing.assert_allclose(s.normal, normal)
    np.testing.assert_allclose(s.normal_part, -0.0005 * normal)
    np.testing.assert_array_equal(s.tangential_part, np.zeros(3))
    assert np.all(np.isfinite(s.displacement))


def test_no_contact_without_a_known_normal_goes_straight_down() -> None:
    s = law(np.zeros(3), min_force=0.5, max_normal_step=0.002)  # search step defaults to the cap
    np.testing.assert_allclose(s.displacement, [0.0, 0.0, -0.002])
    np.testing.assert_allclose(s.normal, UP)


def test_normal_step_is_capped() -> None:
    s = law([0.0, 0.0, 100.0], max_normal_step=0.001)
    np.testing.assert_allclose(s.normal_part, [0.0, 0.0, 0.001])
    s = law([0.0, 0.0, 2.6], gain=1.0, max_normal_step=0.001)
    np.testing.assert_allclose(s.normal_part, [0.0, 0.0, -0.001])


def test_integral_term_adds_along_the_normal_after_the_cap() -> None:
    s = law([0.0, 0.0, 100.0], max_normal_step=0.001, integral=-0.0004)
    np.testing.assert_allclose(s.normal_part, [0.0, 0.0, 0.0006])


def test_a_six_axis_wrench_uses_its_force() -> None:
    a = law([0.0, 0.0, 7.0, 1.0, 2.0, 3.0])
    b = law([0.0, 0.0, 7.0])
    np.testing.assert_array_equal(a.displacement, b.displacement)


def test_a_given_normal_steers_the_step_but_the_magnitude_stays_the_forces() -> None:
    """With ``normal`` the law steps along it (normal part) and across it (tangential part),
    while the force regulated is still ||F||: a force tilted 30 deg toward d by noise moves the
    cloth as if it were straight up when the smoothed normal says the surface is level."""
    tilted = 7.0 * np.array([math.sin(math.radians(30.0)), 0.0, math.cos(math.radians(30.0))])
    own = wiping_step(tilted, K_F, X, gain=0.0002, step=0.001)
    level = wiping_step(tilted, K_F, X, gain=0.0002, step=0.001, normal=[0.0, 0.0, 3.0])
    np.testing.assert_allclose(level.normal, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(level.normal_part, [0.0, 0.0, 0.0002 * 2.0])  # (7 - 5) N along z
    np.testing.assert_allclose(level.tangential_part, [0.001, 0.0, 0.0])  # along the surface: d itself
    assert level.force_magnitude == pytest.approx(7.0) == own.force_magnitude
    assert own.tangential_part[2] < -1e-4  # the paper's law steps into the tilt's plane instead
    # out of contact the given normal is not used: the search goes along the last normal
    air = wiping_step([0.0, 0.0, 0.5], K_F, X, gain=0.0002, step=0.001, normal=[1.0, 0.0, 0.0],
                      last_normal=[0.0, 0.0, 1.0], min_force=2.5)
    assert not air.in_contact and air.displacement[2] < 0 and air.displacement[0] == 0.0


def test_along_the_normal_the_law_regulates_the_normal_component() -> None:
    """``along_normal``: the force regulated (and the contact judged) is F . n. A force of 4 N
    up and 3 N sideways has ||F|| = 5 N (no step in the paper's law) but presses 4 N: the law
    steps 1 N's worth toward the surface; 6 N sideways alone is no contact at all."""
    f = [3.0, 0.0, 4.0]
    paper = wiping_step(f, K_F, X, gain=0.0002, step=0.001, normal=UP)
    along = wiping_step(f, K_F, X, gain=0.0002, step=0.001, normal=UP, along_normal=True)
    np.testing.assert_allclose(paper.normal_part, [0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(along.normal_part, [0.0, 0.0, -0.0002])  # (4 - 5) N along z
    assert along.force_magnitude == pytest.approx(4.0) and along.in_contact
    sideways = wiping_step([6.0, 0.0, 0.0], K_F, X, gain=0.0002, step=0.001, normal=UP, along_normal=True,
                           min_force=2.5, last_normal=UP)
    assert not sideways.in_contact and sideways.displacement[2] < 0  # searches down for the surface


def test_along_the_normal_a_push_beyond_max_force_counts_in_full() -> None:
    """Where the surface turns away from the normal (a limb's end) F . n stays small while ||F||
    grows: 12 N mostly along the path presses only 3 N along the normal. The excess of ||F||
    over ``max_force`` (10 N) is added, so the law steps away instead of pressing on."""
    kw = dict(gain=0.0002, step=0.001, normal=UP, along_normal=True, max_force=10.0)
    mild = wiping_step([8.0, 0.0, 3.0], K_F, X, **kw)  # ||F|| 8.5 N: under the bound
    assert mild.force_magnitude == pytest.approx(3.0) and mild.normal_part[2] < 0  # presses on
    hard = wiping_step([12.0, 0.0, 3.0], K_F, X, **kw)  # ||F|| 12.4 N
    assert hard.force_magnitude == pytest.approx(3.0 + math.hypot(12.0, 3.0) - 10.0)
    assert hard.normal_part[2] > 0  # steps away from the surface
    unbounded = wiping_step([12.0, 0.0, 3.0], K_F, X, **{**kw, "max_force": None})
    assert unbounded.normal_part[2] < 0
    with pytest.raises(ValueError, match="max_force"):
        WipingConfig(max_force=4.0)  # not above the 5 N contact force
    assert WipingConfig().max_force_n == 10.0


def test_along_the_normal_pure_noise_does_not_read_as_contact() -> None:
    """Why ``along_normal``: ||F|| of noise alone averages about 1.6 times the per-axis error
    (here 3 N, the paper's error twice over on Fz is 5 N), so near k_F noise reads as contact;
    its component along a known normal averages zero."""
    rng = np.random.default_rng(0)
    noise = rng.normal(0.0, 3.0, size=(2000, 3))
    norms = [wiping_step(f, K_F, X, gain=0.0002, step=0.001).force_magnitude for f in noise]
    along = [wiping_step(f, K_F, X, gain=0.0002, step=0.001, normal=UP, along_normal=True).force_magnitude
             for f in noise]
    assert np.mean(norms) > 4.0  # 1.6 x 3 N = 4.8 N: close to the 5 N contact force
    assert abs(np.mean(along)) < 0.2
    contact = [wiping_step(f, K_F, X, gain=0.0002, step=0.001, normal=UP, along_normal=True, min_force=2.5).in_contact
               for f in noise]
    paper_contact = [wiping_step(f, K_F, X, gain=0.0002, step=0.001, min_force=2.5).in_contact for f in noise]
    assert np.mean(contact) < 0.25 < 0.75 < np.mean(paper_contact)  # ~0.2 against ~0.9


def test_the_smoothed_normal_options_are_validated() -> None:
    cfg = WipingConfig()
    assert cfg.normal_filter is None and not cfg.normal_across_path and not cfg.approach_vertical  # the paper's law
    limb = LimbWipingConfig()
    assert limb.normal_filter == 0.5 and limb.normal_across_path and limb.approach_vertical
    with pytest.raises(ValueError, match="normal_filter"):
        WipingConfig(normal_filter=-0.1)
    with pytest.raises(ValueError, match="normal_across_path"):
        WipingConfig(normal_across_path="yes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="approach_vertical"):
        WipingConfig(approach_vertical=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="along_normal"):
        WipingConfig(along_normal="yes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="normal_prior"):
        WipingConfig(normal_prior=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="normal_prior"):
        WipingConfig(normal_prior=(0.0, 1.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="approach_confirm"):
        WipingConfig(approach_confirm=-1.0)
    assert WipingConfig(normal_prior=(0.0, 0.0, 2.0)).normal_prior == (0.0, 0.0, 1.0)  # made a unit vector


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"force": [math.nan, 0.0, 5.0]}, "force"),
        ({"force": [0.0, math.inf, 5.0]}, "force"),
        ({"force": [0.0, 5.0]}, "force"),
        ({"direction": [0.0, 0.0, 0.0]}, "direction"),
        ({"direction": [math.nan, 1.0, 0.0]}, "direction"),
        ({"last_normal": [0.0, 0.0, 0.0]}, "last_normal"),
        ({"gain": -1.0}, "gain"),
        ({"step": math.nan}, "step"),
        ({"max_normal_step": 0.0}, "max_normal_step"),
        ({"contact_force": 0.0}, "contact_force"),
        ({"normal": [0.0, 0.0, 0.0]}, "normal"),
        ({"normal": [0.0, math.nan, 1.0]}, "normal"),
    ],
)
def test_bad_law_inputs_raise(kwargs, match) -> None:
    args = {"force": [0.0, 0.0, 5.0], "contact_force": K_F, "direction": X}
    args.update({k: kwargs.pop(k) for k in list(kwargs) if k in args})
    with pytest.raises(ValueError, match=match):
        wiping_step(args["force"], args["contact_force"], args["direction"], gain=kwargs.pop("gain", 0.0002),
                    step=kwargs.pop("step", 0.001), **kwargs)


# ------------------------------------------------------------------------------------- config
def test_config_defaults_are_valid_and_round_trip() -> None:
    cfg = WipingConfig()
    assert cfg.contact_force == 5.0 and cfg.no_contact_timeout == 3.0 and cfg.period == pytest.approx(1 / 30)
    assert cfg.approach_force_n == 5.0 and cfg.min_force_n == 2.5 and cfg.contact_threshold == 2.5
    d = cfg.to_dict()
    json.dumps(d)
    assert WipingConfig.from_dict(d) == cfg


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"contact_force": 0.0}, "contact_force"),
        ({"gain": -1e-4}, "gain"),
        ({"step": math.nan}, "step"),
        ({"period": 0.0}, "period"),
        ({"passes": 0}, "passes"),
        ({"passes": 2.5}, "passes"),
        ({"approach_debounce": True}, "approach_debounce"),
        ({"min_force": 6.0}, "min_force"),
        ({"min_z": math.inf}, "min_z"),
        ({"edge_angle": 2.0}, "edge_angle"),
        ({"duration": "long"}, "duration"),
        ({"wrist": {"lift": 0.5}}, "wrist"),
        ({"no_contact_timeout": -3.0}, "no_contact_timeout"),
    ],
)
def test_invalid_config_values_raise_naming_the_field(kwargs, field) -> None:
    with pytest.raises(ValueError, match=field):
        WipingConfig(**kwargs)


def test_unknown_config_field_raises_naming_it() -> None:
    with pytest.raises(ValueError, match="speeed"):
        WipingConfig.from_dict({"speeed": 1.0})


# ------------------------------------------------------------------------------------- kinematics
def test_cartesian_step_maps_to_base_lift_and_arm() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    status = robot.get_status()
    dq = cartesian_to_joints(robot, status, [0.01, 0.02, 0.03])
    assert dq["base_x"] == pytest.approx(0.01, abs=1e-5)  # the URDF's axes are within ~1e-5 of base x, z, -y
    assert dq["lift"] == pytest.approx(0.03, abs=1e-5)
    assert dq["arm"] == pytest.approx(-0.02, abs=1e-5)  # the arm extends toward base -y
    # and the forward kinematics agree (odometry frame: the base moved)
    pos = status.positions()
    moved = {k: pos[k] + dq.get(k, 0.0) for k in pos}
    kin = robot.kinematics
    delta = kin.fk(moved, "grasp_center", "odom").translation - kin.fk(pos, "grasp_center", "odom").translation
    np.testing.assert_allclose(delta, [0.01, 0.02, 0.03], atol=1e-9)


# ------------------------------------------------------------------------------------- controller
@pytest.fixture(scope="module")
def noiseless_run() -> tuple[MockStretch, WipingResult, WipeTruth, TruthLog]:
    robot = forearm_robot(sensor=NOISELESS)
    return (robot, *judged_wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0)))


@pytest.fixture(scope="module")
def noisy_run() -> tuple[MockStretch, WipingResult, WipeTruth, TruthLog]:
    # 0.58 (1/sqrt(3)) of the paper's VFTS error, 2 frames latency: the paper's law; at the
    # full error the skills use LimbWipingConfig and a longer tare (tests/test_skills_limb.py, vfts-tasks)
    robot = forearm_robot(seed=0, sensor=SimSensorConfig().scaled(1 / math.sqrt(3)))
    return (robot, *judged_wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0)))


def test_the_limb_settings_lag_a_little_without_noise() -> None:
    """The smoothed normal of LimbWipingConfig lags where the forearm's normal turns (its ends),
    and they regulate the force along that normal, not ||F||: 0.75 N of error in ||F|| measured
    without noise (0.28 N regulating ||F||), against the paper's law's 0.09 N above; the same
    area is cleaned (0.688 and 0.685)."""
    robot = forearm_robot(seed=0, sensor=NOISELESS)
    res, truth, _ = judged_wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), LimbWipingConfig(passes=4))
    assert res.success and res.passes_completed == 4
    assert truth.force_error < 1.2
    assert robot.cleaned_fraction("forearm") > 0.6  # measured 0.68


def test_noiseless_wipe_keeps_contact_and_cleans_the_forearm(noiseless_run) -> None:
    robot, res, truth, log = noiseless_run
    assert res.success and res.reason == "completed" and res.passes_completed == 4
    assert len(res.contact_fraction) == 4 and min(res.contact_fraction) > 0.95
    assert min(truth.contact_fraction) > 0.95
    assert truth.force_error < 0.3  # N, measured 0.09
    assert res.force_error < 0.3
    assert robot.cleaned_fraction("forearm") > 0.6  # measured 0.69
    assert [r["reason"] for r in res.reversals] == ["edge"] * 4  # both ends of the forearm, twice
    # back and forth over the forearm's length (x 0.30..0.55), not beyond its ends
    x = [log.grasp_at(c.t)[0] for c in res.trace if c.phase in WIPING]
    assert 0.25 < min(x) < 0.33 and 0.52 < max(x) < 0.60
    assert at_rest(robot)


def test_noisy_wipe_keeps_contact_and_cleans_the_forearm(noisy_run) -> None:
    robot, res, truth, _ = noisy_run
    assert res.success and res.reason == "completed" and res.passes_completed == 4
    assert min(res.contact_fraction) > 0.7  # measured 0.86 (0.85 over 10 seeds)
    assert min(truth.contact_fraction) > 0.7  # measured 0.84
    assert truth.force_error < 1.5  # N, measured 0.82
    assert robot.cleaned_fraction("forearm") > 0.6  # measured 0.72
    assert at_rest(robot)


def test_true_force_stays_far_below_the_safety_limit(noiseless_run, noisy_run) -> None:
    for _, res, _, log in (noiseless_run, noisy_run):
        peak = max(np.linalg.norm(log.wrench_at(c.t)[:3]) for c in res.trace)
        assert peak < 15.0  # measured 7.6 N noiseless, 9.4 N noisy (approach overshoot)


def test_trace_and_result_are_complete_and_serializable(noiseless_run) -> None:
    robot, res, _, log = noiseless_run
    phases = [c.phase for c in res.trace]
    assert phases[0] == "approach" and phases[-1] == "retract"
    assert phases.count("reverse") == 4 and {"wipe"} <= set(phases)
    assert [c.t for c in res.trace] == sorted(c.t for c in res.trace)
    for c in res.trace:
        assert len(c.gripper_position) == 3 and len(log.grasp_at(c.t)) == 3 and len(log.wrench_at(c.t)) == 6
        assert len(c.wrench) == 6
    assert [r["t"] for r in res.reversals] == [c.t for c in reversal_cycles(res)]
    for r in res.reversals:
        assert np.linalg.norm(r["direction"]) == pytest.approx(1.0)
    # the cloth ends lifted off the limb (retract) and the passes alternate direction
    approach_z = [c.gripper_position[2] for c in res.trace if c.phase == "approach"][-1]
    assert res.trace[-1].gripper_position[2] > approach_z + 0.02
    dirs = [r["direction"][0] for r in res.reversals]
    assert dirs == [-1.0, 1.0, -1.0, 1.0]
    d = res.to_dict()
    assert json.loads(json.dumps(d))["passes_completed"] == 4


def test_same_seed_gives_the_same_result() -> None:
    cfg = WipingConfig(passes=2)
    results = []
    for _ in range(2):
        robot = forearm_robot(seed=3)
        results.append(wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), cfg).to_dict())
    assert results[0] == results[1]
    robot = forearm_robot(seed=4)
    assert wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), cfg).to_dict() != results[0]


# ------------------------------------------------------------------------------------- reversals
def test_no_contact_for_three_seconds_reverses() -> None:
    # wiping the bare mattress toward its edge (y = -0.35): past it the cloth finds nothing
    robot = mattress_robot(arm=0.2)
    cfg = WipingConfig(min_z=0.3, passes=2)  # min_z far below: only the timeout can reverse
    res, _, log = judged_wipe(robot, robot.wrench_sensor, (0.0, 1.0, 0.0), cfg)
    first = res.reversals[0]
    assert first["reason"] == "contact_lost"
    in_contact = [c.t for c in res.trace if c.t < first["t"] and np.linalg.norm(c.wrench[:3]) >= 2.5]
    assert first["t"] - max(in_contact) >= 3.0 - 1e-6  # > 3 s without contact (noiseless sensor)
    after = [c for c in res.trace if c.t > first["t"] and c.phase != "retract"]
    # every pass after the first wipes the other way (-y)
    assert first["direction"][1] == 1.0 and all(r["direction"][1] == -1.0 for r in res.reversals[1:])
    # and it came back onto the mattress and wiped the other way
    assert any(np.linalg.norm(log.wrench_at(c.t)[:3]) > 2.5 for c in after)
    assert res.success and at_rest(robot)


def test_reaching_min_z_reverses() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    cfg = WipingConfig(edge_angle=None, passes=1)  # the paper's rules only: roll off the end
    res, _, log = judged_wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), cfg)
    assert [r["reason"] for r in res.reversals] == ["min_z"]
    contact_z = [c.gripper_position[2] for c in res.trace if c.phase == "approach"][-1]
    z = [c.gripper_position[2] for c in res.trace if c.phase in WIPING]
    assert min(z) > contact_z - cfg.max_drop - 0.001  # never commanded below the floor
    assert log.grasp_at(reversal_cycles(res)[0].t)[0] < 0.30  # beyond the forearm's wrist end


def test_pass_length_reverses() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    res, _, log = judged_wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(max_pass_length=0.05, passes=3))
    assert [r["reason"] for r in res.reversals] == ["pass_length"] * 3
    x = [log.grasp_at(c.t)[0] for c in reversal_cycles(res)]
    np.testing.assert_allclose(np.abs(np.diff(x)), 0.05, atol=0.003)


def test_nearing_a_joint_limit_reverses() -> None:
    robot = mattress_robot(arm=0.47)  # the arm extends toward -y, limit 0.52 m
    cfg = WipingConfig(passes=1)
    res = wipe(robot, robot.wrench_sensor, (0.0, -1.0, 0.0), cfg)
    assert [r["reason"] for r in res.reversals] == ["joint_margin"]
    assert res.success
    assert robot.get_status().position("arm") <= robot.spec("arm").upper - cfg.joint_margin + 1e-3


def test_no_surface_below_ends_with_no_contact() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS, config=MockConfig(holding_cloth=True),
                        base_x=0.45, lift=1.0, arm=0.33, wrist_pitch=-1.4)
    res = wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(approach_travel=0.05))
    assert not res.success and res.reason == "no_contact"
    assert res.passes_completed == 0 and all(c.phase == "approach" for c in res.trace)
    assert at_rest(robot)


class UpwardBlip:
    """The robot's sensor, reading ``force`` N more upward force (base frame) between driver
    times ``t0`` and ``t1``: a run of error in the air, as the estimate makes at twice the
    paper's error."""

    def __init__(self, robot: MockStretch, t0: float, t1: float, force: float = 9.0) -> None:
        self.robot, self.t0, self.t1, self.force = robot, t0, t1, force

    def read(self) -> WrenchEstimate | None:
        est = self.robot.wrench_sensor.read()
        if est is None or not self.t0 <= est.t <= self.t1:
            return est
        r = self.robot.kinematics.sensor_to_base(self.robot.get_status())
        w = est.wrench.copy()
        w[:3] += r.T @ np.array([0.0, 0.0, self.force])
        return dataclasses.replace(est, wrench=w, raw=w)


def test_the_approach_confirms_a_touch_at_rest() -> None:
    """A run of error in the air trips the approach; with ``approach_confirm`` the robot stands
    still, sees the mean fall back toward zero and goes on down to the forearm."""
    cfg = WipingConfig(approach_vertical=True, passes=1, duration=20.0)
    blind = forearm_robot(sensor=NOISELESS)
    res, _, log = judged_wipe(blind, UpwardBlip(blind, 3.0, 3.5), (-1.0, 0.0, 0.0), cfg)
    start_z = res.trace[0].gripper_position[2]
    first = [c for c in res.trace if c.phase != "approach"][0]
    assert np.linalg.norm(log.wrench_at(first.t)[:3]) < 0.1  # began in the air
    robot = forearm_robot(sensor=NOISELESS)
    res, truth, log = judged_wipe(robot, UpwardBlip(robot, 3.0, 3.5), (-1.0, 0.0, 0.0),
                                  dataclasses.replace(cfg, approach_confirm=1.0))
    first = [c for c in res.trace if c.phase != "approach"][0]
    assert np.linalg.norm(log.wrench_at(first.t)[:3]) > 2.5  # began on the forearm
    assert first.gripper_position[2] < start_z - 0.03
    assert res.success and min(truth.contact_fraction) > 0.9 and res.unconfirmed_touches >= 1


# ------------------------------------------------------------------------------------- safety
class FailAfter:
    """The robot's sensor, whose camera fails (stops capturing) after ``t`` s of driver time."""

    def __init__(self, robot: MockStretch, t: float) -> None:
        self.robot, self.t = robot, t

    def read(self) -> WrenchEstimate | None:
        if self.robot.now() > self.t:
            self.robot.wrench_sensor.fail()
        return self.robot.wrench_sensor.read()


class Exploding:
    """A wrench source that raises after ``n`` reads."""

    def __init__(self, robot: MockStretch, n: int) -> None:
        self.robot, self.n = robot, n

    def read(self) -> WrenchEstimate | None:
        self.n -= 1
        if self.n < 0:
            raise RuntimeError("camera unplugged")
        return self.robot.wrench_sensor.read()


def test_a_stale_sensor_during_the_wipe_stops_the_robot() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    res = wipe(robot, FailAfter(robot, 8.0), (-1.0, 0.0, 0.0))
    assert not res.success and res.reason == "stale_estimate"
    assert any(c.phase == "wipe" for c in res.trace)  # it was wiping when the camera failed
    assert at_rest(robot)


def test_a_sensor_failed_before_the_start_stops_at_the_tare() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    robot.wrench_sensor.fail()
    robot.sleep(0.5)
    res = wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0))
    assert not res.success and res.reason == "stale_estimate"
    assert res.trace == [] and at_rest(robot)


def test_force_limit_trip_stops_the_robot_and_lifts_the_cloth_off() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    monitor = SafetyMonitor(robot, SafetyConfig(force_limit=3.0))
    # a 2 N approach overshoots past the 3 N limit (latency, debounce, braking)
    res = wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(contact_force=2.0), monitor=monitor)
    assert not res.success and res.reason == "force_limit"
    assert monitor.trip is not None and monitor.trip.reason == "force_limit"
    assert at_rest(robot)
    assert res.backed_off == pytest.approx(0.03, abs=1e-3)
    assert np.linalg.norm(robot.contact_wrench()[:3]) < 0.5  # not left pressing on the limb
    assert res.final_position is not None and res.final_position[2] > res.trace[-1].gripper_position[2] + 0.025


def test_a_contact_force_at_or_above_the_force_limit_is_refused() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    lift = robot.get_status().position("lift")
    with pytest.raises(ValueError, match="force limit"):
        wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(contact_force=5.0),
             monitor=SafetyMonitor(robot, SafetyConfig(force_limit=5.0)))
    with pytest.raises(ValueError, match="approach_force"):
        wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(contact_force=5.0, approach_force=30.0))
    assert robot.get_status().position("lift") == lift and at_rest(robot)


def test_an_exception_in_the_sensor_stops_the_robot() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    monitor = SafetyMonitor(robot)
    res = wipe(robot, Exploding(robot, 200), (-1.0, 0.0, 0.0), monitor=monitor)
    assert not res.success and res.reason == "exception"
    assert "RuntimeError" in res.detail and "camera unplugged" in res.detail
    assert monitor.trip is not None and monitor.trip.reason == "exception"
    assert at_rest(robot)


def test_bad_direction_raises_before_anything_moves() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    before = robot.get_status().positions()
    with pytest.raises(ValueError, match="direction"):
        wipe(robot, robot.wrench_sensor, (0.0, 0.0, 0.0))
    assert robot.get_status().positions() == before


# ------------------------------------------------------------------------------------- options
def test_duration_ends_the_run_normally() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    res = wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(duration=9.0))
    assert res.success and res.reason == "duration"
    assert res.passes_completed == 0 and len(res.contact_fraction) == 1  # one pass, cut short
    assert res.contact_fraction[0] > 0.95 and at_rest(robot)


def test_the_wrist_is_moved_before_the_tare_and_held() -> None:
    robot = MockStretch(seed=0, sensor=NOISELESS, config=MockConfig(holding_cloth=True),
                        base_x=0.45, lift=0.9, arm=0.33, wrist_pitch=-1.0)
    res = wipe(robot, robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(wrist={"wrist_pitch": -1.4}, passes=1))
    assert res.success and res.reversals[0]["reason"] == "edge"
    assert robot.get_status().position("wrist_pitch") == pytest.approx(-1.4)
    assert min(res.contact_fraction) > 0.9


class BaseFrameSource:
    """A wrench source that already gives base-frame estimates (untared)."""

    def __init__(self, robot: MockStretch) -> None:
        from controllers.frames import CompensatedWrench

        self.inner = CompensatedWrench(robot.wrench_sensor, robot, "base")

    def read(self) -> WrenchEstimate | None:
        return self.inner.read()


def test_a_base_frame_source_is_tared_in_the_base_frame() -> None:
    robot = forearm_robot(sensor=NOISELESS)
    src = BaseFrameSource(robot)
    assert np.linalg.norm(src.read().force) > 4.0  # the gripper's pitched weight before the tare
    res, truth, _ = judged_wipe(robot, src, (-1.0, 0.0, 0.0), WipingConfig(passes=1))
    assert res.success and min(res.contact_fraction) > 0.9
    # as well as the sensor-frame source tared by the wiper (0.39 N both), far under the 4 N weight
    ref_robot = forearm_robot(sensor=NOISELESS)
    _, ref, _ = judged_wipe(ref_robot, ref_robot.wrench_sensor, (-1.0, 0.0, 0.0), WipingConfig(passes=1))
    assert truth.force_error < 0.5 and truth.force_error == pytest.approx(ref.force_error, abs=0.02)


def test_the_approach_stop_is_the_configs_pressing_measure() -> None:
    """The approach is a guarded_move whose stop condition is the config's: ||F|| for the
    paper's law, the upward force for a limb, the force along the expected normal with one."""
    from controllers.wiping_approach import approach_condition

    paper = approach_condition(WipingConfig())
    assert paper.magnitude_threshold == 5.0 and paper.force_threshold is None and paper.debounce == 3
    limb = approach_condition(LimbWipingConfig())
    assert (limb.force_axis, limb.force_threshold) == ("z", 5.0)
    prior = approach_condition(LimbWipingConfig(normal_prior=(0.0, 0.6, 0.8), approach_force=4.0))
    assert prior.force_direction == pytest.approx((0.0, 0.6, 0.8)) and prior.force_threshold == 4.0
    f = np.array([3.0, 0.0, 5.0])
    assert paper.force_measure(f) == pytest.approx(math.hypot(3.0, 5.0))
    assert limb.force_measure(f) == 5.0 and prior.force_measure(f) == pytest.approx(4.0)


def test_the_low_pass_steps_over_capture_times() -> None:
    from controllers.low_pass import LowPass

    lp = LowPass(0.1)
    def est(t: float, fz: float) -> WrenchEstimate:
        return WrenchEstimate(t, np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0]), np.eye(6), "base", seq=int(t * 100))

    assert lp(est(0.0, 10.0))[2] == 10.0  # the first passes through
    got = lp(est(0.1, 0.0))[2]
    assert got == pytest.approx(10.0 * math.exp(-1.0))  # one time constant later
    assert lp(est(0.1, 0.0))[2] == pytest.approx(got)  # no time passed: no step
    assert LowPass(0.0)(est(0.0, 3.0))[2] == 3.0
    with pytest.raises(ValueError, match="LowPass.tau"):
        LowPass(-0.1)
