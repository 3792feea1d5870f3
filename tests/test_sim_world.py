"""Tests of robot_io.sim (scene, contact, limbs, world): contact forces, limbs, markers, blanket, configuration."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from robot_io.sim.contact import Contact, ContactSphere, GripperState, total_wrench
from robot_io.sim.scene import BLANKET, MATTRESS, LimbConfig, SceneConfig
from robot_io.sim.world import World

R_TIP = 0.012
R_CLOTH = 0.025
ZERO = np.zeros(3)
OPEN = GripperState(0.08, False)
DT = 0.005


def sphere(name: str, center, velocity=ZERO, radius: float = R_TIP) -> ContactSphere:
    return ContactSphere(name, np.asarray(center, float), np.asarray(velocity, float), radius)


def only(contacts: list[Contact], surface: str) -> list[Contact]:
    return [c for c in contacts if c.surface == surface]


@pytest.fixture
def world() -> World:
    return World(SceneConfig())


# ------------------------------------------------------------------ mattress


def test_mattress_static_spring_force_points_up_with_no_torque(world: World) -> None:
    cfg = world.config
    d = 0.004
    c = np.array([0.8, -1.0, cfg.bed_height + R_TIP - d])  # bare mattress, away from limbs and blanket
    contacts = world.step(0.0, DT, [sphere("fingertip_left", c)], OPEN)
    assert len(contacts) == 1 and contacts[0].surface == MATTRESS
    np.testing.assert_allclose(contacts[0].force, [0.0, 0.0, cfg.mattress_stiffness * d], atol=1e-12)
    assert contacts[0].depth == pytest.approx(d)
    np.testing.assert_allclose(contacts[0].point, [c[0], c[1], cfg.bed_height])
    w = total_wrench(contacts, c)
    np.testing.assert_allclose(w[3:], 0.0, atol=1e-12)
    two = world.step(0.0, DT, [sphere("a", c), sphere("b", c + [0.04, 0.0, 0.0])], OPEN)
    assert total_wrench(two, c)[2] == pytest.approx(2 * cfg.mattress_stiffness * d)


def test_no_contact_above_surface_or_off_the_mattress(world: World) -> None:
    h = world.config.bed_height
    assert world.step(0.0, DT, [sphere("a", [0.8, -1.0, h + R_TIP + 1e-4])], OPEN) == []
    assert world.step(0.0, DT, [sphere("a", [0.8, -0.30, h - 0.005])], OPEN) == []  # beside the bed


def test_damping_adds_c_times_approach_speed(world: World) -> None:
    cfg = world.config
    d, v = 0.003, 0.05
    c = [0.8, -1.0, cfg.bed_height + R_TIP - d]
    (f,) = world.step(0.0, DT, [sphere("a", c, [0.0, 0.0, -v])], OPEN)
    assert f.normal_force == pytest.approx(cfg.mattress_stiffness * d + cfg.mattress_damping * v)
    np.testing.assert_allclose(f.force[:2], 0.0, atol=1e-12)
    (g,) = world.step(0.0, DT, [sphere("a", c, [0.0, 0.0, 1.0])], OPEN)  # separating fast: no pull
    assert g.normal_force == 0.0 and np.all(g.force == 0.0)


def test_friction_opposes_sliding_with_mu_times_normal_force(world: World) -> None:
    cfg = world.config
    d = 0.005
    c = [0.8, -1.0, cfg.bed_height + R_TIP - d]
    (f,) = world.step(0.0, DT, [sphere("a", c, [0.05, 0.0, 0.0])], OPEN)
    fn = cfg.mattress_stiffness * d
    assert f.force[0] == pytest.approx(-cfg.mattress_friction * fn)
    assert f.force[1] == pytest.approx(0.0) and f.force[2] == pytest.approx(fn)
    (slow,) = world.step(0.0, DT, [sphere("a", c, [1e-4, 0.0, 0.0])], OPEN)  # regularized below v_eps
    assert slow.force[0] == pytest.approx(-cfg.mattress_friction * fn * 1e-4 / cfg.friction_v_eps)


def test_blanket_raises_the_mattress_surface(world: World) -> None:
    cfg = world.config
    x, y = 0.0, -1.0
    assert world.surface_height(x, y) == pytest.approx(cfg.bed_height + cfg.blanket_thickness)
    assert world.surface_height(0.8, y) == pytest.approx(cfg.bed_height)
    assert world.surface_height(0.8, 0.5) == 0.0  # the floor, off the bed
    (f,) = world.step(0.0, DT, [sphere("a", [x, y, cfg.bed_height + R_TIP])], OPEN)
    assert f.depth == pytest.approx(cfg.blanket_thickness)


# ------------------------------------------------------------------ limbs


def test_limb_top_contact_pushes_up(world: World) -> None:
    cfg = world.config
    x, y = 0.42, -0.50
    top = world.surface_height(x, y)
    fore = cfg.limbs[0]
    assert top > cfg.bed_height + 1.8 * fore.radius_end
    d = 0.002
    contacts = world.step(0.0, DT, [sphere("a", [x, y, top + R_TIP - d])], OPEN)
    (c,) = only(contacts, "forearm")
    assert c.depth == pytest.approx(d, abs=1e-4)  # the top slopes ~3.7 deg (taper + axis tilt)
    assert c.normal_force == pytest.approx(cfg.skin_stiffness * c.depth)
    assert c.force[2] > 0.99 * np.linalg.norm(c.force)
    assert abs(c.force[1]) < 1e-9


def test_limb_side_contact_is_radial_and_outward(world: World) -> None:
    cfg = world.config
    x = 0.42
    fore = cfg.limbs[0]
    s = (fore.start[0] - x) / fore.length
    r = fore.radius_start + (fore.radius_end - fore.radius_start) * s
    z_axis = cfg.bed_height + r  # the axis sits one radius above the mattress
    d = 0.002
    c = np.array([x, -0.50 - r - R_TIP + d, z_axis])  # on the -y side of the forearm
    (con,) = only(world.step(0.0, DT, [sphere("a", c)], OPEN), "forearm")
    assert con.force[1] < 0 and abs(con.force[1]) > 0.99 * np.linalg.norm(con.force)
    assert con.depth == pytest.approx(d, abs=1e-4)
    axis = np.array([fore.end[0] - fore.start[0], 0.0, fore.radius_end - fore.radius_start])
    axis /= np.linalg.norm(axis)
    assert abs(con.normal @ axis) < 0.04  # radial up to the taper angle (~1.8 deg)


def test_cylinder_limb_normal_is_exactly_radial_everywhere() -> None:
    cyl = LimbConfig("arm", (0.6, -0.6), (0.2, -0.6), 0.04, 0.04)
    w = World(SceneConfig(limbs=(cyl,)))
    zc = w.config.bed_height + 0.04
    for phi in np.linspace(-1.2, 1.2, 7):
        n = np.array([0.0, -math.sin(phi), math.cos(phi)])
        c = np.array([0.4, -0.6, zc]) + (0.04 + R_TIP - 0.003) * n
        (con,) = only(w.step(0.0, DT, [sphere("a", c)], OPEN), "arm")
        np.testing.assert_allclose(con.normal, n, atol=1e-12)
        assert con.depth == pytest.approx(0.003)
        np.testing.assert_allclose(con.point, np.array([0.4, -0.6, zc]) + 0.04 * n, atol=1e-12)


def test_limb_end_cap_gives_bounded_continuous_force(world: World) -> None:
    cfg = world.config
    fore = cfg.limbs[0]  # wrist end at x = 0.30
    d = 0.002
    forces = []
    z = world.surface_height(fore.end[0], -0.5) + R_TIP - d
    for x in np.linspace(fore.end[0] + 0.01, fore.end[0] - 0.03, 81):  # slide off the wrist's flat end
        cons = only(world.step(0.0, DT, [sphere("a", [x, -0.5, z])], OPEN), "forearm")
        forces.append(sum((c.force for c in cons), np.zeros(3)))
    forces = np.array(forces)
    assert np.max(np.linalg.norm(forces, axis=1)) <= cfg.skin_stiffness * (d + 1e-3)
    step = 0.04 / 80
    # no jump at the rim: the distance is 1-Lipschitz, so |F| changes by at most k * step
    assert np.max(np.abs(np.diff(np.linalg.norm(forces, axis=1)))) <= cfg.skin_stiffness * step * 1.01
    assert np.linalg.norm(forces[0]) > 2.0 and np.all(forces[-1] == 0.0)
    # pressed into the end face from outside: pushed away along the axis
    z = cfg.bed_height + fore.radius_end
    (cap,) = only(world.step(0.0, DT, [sphere("a", [fore.end[0] - R_TIP + d, -0.5, z])], OPEN), "forearm")
    assert cap.normal @ np.array([-1.0, 0.0, 0.0]) > 0.999
    assert cap.normal_force == pytest.approx(cfg.skin_stiffness * d, rel=1e-2)  # the axis tilts 1.8 deg


# ------------------------------------------------------------------ markers


def wipe_along_forearm(world: World, depth: float, x_from=0.50, x_to=0.36, steps=60) -> list[float]:
    fractions = []
    for i, x in enumerate(np.linspace(x_from, x_to, steps)):
        z = world.surface_height(x, -0.50) + R_CLOTH - depth
        cloth = sphere("cloth", [x, -0.50, z], [-0.05, 0.0, 0.0], R_CLOTH)
        world.step(i * DT, DT, [cloth], GripperState(0.0, False, True, cloth.center, cloth.velocity))
        fractions.append(world.cleaned_fraction("forearm"))
    return fractions


def test_wiping_with_enough_force_cleans_cells_along_the_path(world: World) -> None:
    cfg = world.config
    assert cfg.skin_stiffness * 0.003 > cfg.clean_force_threshold
    fr = wipe_along_forearm(world, 0.003)
    assert all(0.0 <= f <= 1.0 for f in fr)
    assert all(b >= a for a, b in zip(fr, fr[1:]))  # monotone
    assert 0.05 < fr[-1] < 0.6
    cells, grid = world.marker_cells("forearm"), world.cleaned_cells("forearm")
    slack = 0.003  # the contact point sits ~1.4 mm off the sphere's x on the sloping top
    assert np.all(cells[grid][:, 0] >= 0.36 - cfg.wipe_radius - slack)  # only near the path
    assert np.all(cells[grid][:, 0] <= 0.50 + cfg.wipe_radius + slack)
    assert np.all(np.abs(cells[grid][:, 1] + 0.50) <= cfg.wipe_radius + 1e-9)
    mid_row = np.argmin(np.abs(cells[:, 0, 0] - 0.43))
    assert grid[mid_row, cfg.marker_cells_phi // 2]  # the cell on top, mid-path, is clean
    assert world.cleaned_fraction("thigh") == 0.0
    world.reset_markers()
    assert world.cleaned_fraction("forearm") == 0.0


def test_wiping_below_threshold_or_without_cloth_cleans_nothing(world: World) -> None:
    cfg = world.config
    assert cfg.skin_stiffness * 0.001 < cfg.clean_force_threshold
    assert wipe_along_forearm(world, 0.001)[-1] == 0.0
    for x in np.linspace(0.5, 0.36, 30):  # a fingertip pressing hard does not clean
        world.step(0.0, DT, [sphere("fingertip_left", [x, -0.5, world.surface_height(x, -0.5) + R_TIP - 0.004])], OPEN)
    assert world.cleaned_fraction("forearm") == 0.0


def test_coarse_steps_sweep_the_whole_path(world: World) -> None:
    fine = wipe_along_forearm(world, 0.003, steps=60)[-1]
    world.reset_markers()
    coarse = wipe_along_forearm(world, 0.003, steps=4)[-1]  # 4.7 cm per step
    assert coarse == pytest.approx(fine, abs=0.02)


def test_unknown_limb_name_is_a_clear_error(world: World) -> None:
    with pytest.raises(KeyError, match="forearm"):
        world.cleaned_fraction("elbow")


# ------------------------------------------------------------------ blanket


def close_at(world: World, center, t0: float = 0.0) -> list[Contact]:
    """Close the gripper from 30 mm to 5 mm with fingertips beside ``center`` along y."""
    out: list[Contact] = []
    for i, ap in enumerate((0.03, 0.015, 0.005)):
        g = np.asarray(center, float)
        tips = [sphere("fingertip_left", g + [0, ap / 2 + R_TIP, 0]), sphere("fingertip_right", g - [0, ap / 2 + R_TIP, 0])]
        out = world.step(t0 + i * DT, DT, tips, GripperState(ap, True, False, g, ZERO))
    return out


def hold(world: World, t: float, center, velocity=ZERO) -> list[Contact]:
    g = np.asarray(center, float)
    return world.step(t, DT, [], GripperState(0.0, False, False, g, np.asarray(velocity, float)))


def surface_grasp_point(world: World) -> np.ndarray:
    cfg = world.config
    return np.array([cfg.blanket_top_x - 0.04, -0.62, cfg.bed_height + cfg.blanket_thickness + R_TIP - 0.001])


def test_closing_on_the_blanket_band_grasps(world: World) -> None:
    assert not world.blanket_state().ever_grasped
    contacts = close_at(world, surface_grasp_point(world))
    st = world.blanket_state()
    assert st.grasped and st.ever_grasped and st.released_at is None
    assert len(only(contacts, BLANKET)) == 1
    assert len(only(contacts, MATTRESS)) == 2  # fingertips press on the blanket


@pytest.mark.parametrize(
    "offset",
    [[0.0, 0.0, 0.05], [0.3, 0.0, 0.0], [0.0, 0.35, 0.0], [-0.25, 0.0, 0.0]],
    ids=["in-air", "past-edge", "beside-the-bed", "outside-band"],
)
def test_closing_in_the_air_or_off_the_band_grasps_nothing(world: World, offset) -> None:
    contacts = close_at(world, surface_grasp_point(world) + offset)
    assert not world.blanket_state().grasped and only(contacts, BLANKET) == []


def test_already_closed_gripper_pressed_on_blanket_does_not_grasp(world: World) -> None:
    g = surface_grasp_point(world)
    world.step(0.0, DT, [], GripperState(0.0, True, False, g + [0, 0, 0.1], ZERO))  # closed in the air
    tips = [sphere("fingertip_left", g), sphere("fingertip_right", g)]
    world.step(DT, DT, tips, GripperState(0.0, True, False, g, ZERO))
    assert not world.blanket_state().grasped


def test_pull_tension_rises_only_after_slack_then_linearly(world: World) -> None:
    cfg = world.config
    g0 = surface_grasp_point(world)
    close_at(world, g0)
    lift = 0.08
    v = 0.05
    L = world.tether_length
    assert L == pytest.approx(cfg.cover_target_x - cfg.blanket_foot_x + cfg.blanket_slack)
    t, x = 0.0, g0[0]
    horiz, tension_before, x_taut = [], [], None
    anchor_z = cfg.bed_height + cfg.blanket_thickness
    while x < 1.2:
        x += v * DT
        t += DT
        hold(world, t, [x, g0[1], g0[2] + lift], [v, 0.0, 0.0])
        st = world.blanket_state()
        if st.tension > 0.0:
            x_taut = x
            break
        horiz.append(np.hypot(*st.force[:2]))
        tension_before.append(st.tension)
    assert x_taut is not None
    assert max(horiz) < 1.5 and max(tension_before) == 0.0
    assert world.blanket_state().force[2] < 0  # the lifted part hangs from the gripper
    dz = g0[2] + lift - anchor_z
    assert x_taut == pytest.approx(cfg.blanket_foot_x + math.sqrt(L**2 - dz**2), abs=v * DT + 1e-9)
    edge = world.blanket_cover_x()
    assert abs(edge - cfg.cover_target_x) < 0.1  # taut when the edge reaches about the cover line
    # quasi-static: tension = k_tether * stretch
    tensions = []
    for stretch in (0.01, 0.02, 0.03):
        xs = cfg.blanket_foot_x + math.sqrt((L + stretch) ** 2 - dz**2)
        hold(world, t, [xs, g0[1], g0[2] + lift])
        tensions.append(world.blanket_state().tension)
    np.testing.assert_allclose(tensions, [cfg.tether_stiffness * s for s in (0.01, 0.02, 0.03)], rtol=1e-9)
    (b,) = only(hold(world, t, [xs, g0[1], g0[2] + lift]), BLANKET)
    assert b.force[0] < -0.95 * tensions[-1]  # pulls the gripper back toward the foot of the bed
    assert not world.blanket_covers_target()  # still held in the air
    # lower and open: released, lying at the cover line
    hold(world, t, [xs, g0[1], g0[2]])
    world.step(t + DT, DT, [], GripperState(0.05, False, False, np.array([xs, g0[1], g0[2]]), ZERO))
    st = world.blanket_state()
    assert not st.grasped and st.released_at == pytest.approx(t + DT) and st.tension == 0.0
    assert st.edge_x == pytest.approx(edge + xs - x_taut)
    assert world.blanket_covers_target()
    assert only(hold(world, t + 2 * DT, [xs, g0[1], g0[2] + 0.1]), BLANKET) == []


def test_opening_a_little_keeps_the_grasp_and_excess_pull_slips(world: World) -> None:
    cfg = world.config
    g0 = surface_grasp_point(world)
    close_at(world, g0)
    world.step(0.0, DT, [], GripperState(cfg.pinch_aperture + 0.5 * cfg.release_margin, False, False, g0, ZERO))
    assert world.blanket_state().grasped
    far = cfg.blanket_foot_x + world.tether_length + 1.2 * cfg.slip_force / cfg.tether_stiffness
    assert only(hold(world, 1.0, [far, g0[1], g0[2]]), BLANKET) == []
    st = world.blanket_state()
    assert st.slipped and not st.grasped and st.released_at == 1.0


def test_attach_blanket_and_reset(world: World) -> None:
    g = np.array([0.3, -0.4, 0.75])
    world.attach_blanket(g)
    (b,) = only(hold(world, 0.0, g), BLANKET)
    assert b.force[2] < 0 and world.blanket_state().grasped
    world.reset()
    st = world.blanket_state()
    assert not st.grasped and not st.ever_grasped and st.edge_x == world.config.blanket_top_x


# ------------------------------------------------------------------ wrench helper, config


def test_total_wrench_sums_moments() -> None:
    f = np.array([0.0, 0.0, 2.0])
    c = Contact("a", MATTRESS, np.array([1.0, 0.0, 0.0]), f, np.array([0.0, 0.0, 1.0]), 2.0, 0.0)
    w = total_wrench([c, c], np.zeros(3))
    np.testing.assert_allclose(w, [0, 0, 4, 0, -4, 0])
    np.testing.assert_allclose(total_wrench([], [1, 2, 3]), np.zeros(6))


def default_pair_same_name() -> tuple[LimbConfig, ...]:
    return (LimbConfig("x", (0.5, -0.5), (0.3, -0.5), 0.03, 0.03), LimbConfig("x", (0.0, -0.6), (-0.3, -0.6), 0.07, 0.06))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"mattress_stiffness": -1.0}, "mattress_stiffness"),
        ({"skin_stiffness": 0.0}, "skin_stiffness"),
        ({"mattress_damping": -0.1}, "mattress_damping"),
        ({"skin_friction": float("nan")}, "skin_friction"),
        ({"bed_height": 0.0}, "bed_height"),
        ({"wipe_radius": -0.01}, "wipe_radius"),
        ({"marker_cells_s": 0}, "marker_cells_s"),
        ({"blanket_top_x": -0.7}, "blanket_top_x"),
        ({"cover_target_x": 2.0}, "cover_target_x"),
        ({"blanket_length": -1.0}, "blanket_length"),
        ({"blanket_drag_fraction": 1.5}, "blanket_drag_fraction"),
        ({"bed_x_max": -1.0}, "bed_x_max"),
        ({"limbs": (LimbConfig("far", (3.0, -0.5), (2.8, -0.5), 0.03, 0.03),)}, "limbs"),
        ({"limbs": default_pair_same_name()}, "unique"),
    ],
)
def test_scene_config_validation_names_the_field(kwargs, field) -> None:
    with pytest.raises(ValueError, match=field):
        SceneConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs, field",
    [({"radius_start": 0.0}, "radius_start"), ({"end": (0.5, -0.5)}, "differ"), ({"marker_s_max": 1.2}, "marker_s_max")],
)
def test_limb_config_validation(kwargs, field) -> None:
    base = dict(name="fa", start=(0.5, -0.5), end=(0.3, -0.5), radius_start=0.04, radius_end=0.03)
    with pytest.raises(ValueError, match=field):
        LimbConfig(**{**base, **kwargs})


@pytest.mark.parametrize("field, value, why, fine", [
    ("bed_height", 5.0, "[0.2, 0.9] (m: the default start holds the lift 0.2 m above the bed, and the lift reaches 1.1 m",
     0.75),
    ("bed_height", 0.05, "[0.2, 0.9]", 0.45),
    ("mattress_stiffness", 1e9, "[100, 20000] (N/m per contact sphere: stiffer, one 10 ms physics step at 1.5 cm/s "
                                "jumps the force past the 3 N contact threshold", 4000.0),
    ("skin_stiffness", 1.0, "[100, 20000]", 200.0),
    ("tether_stiffness", 1e6, "[10, 20000]", 750.0),
    ("mattress_damping", 1e4, "[0, 200] (N·s/m: more, the damping alone at 1.5 cm/s exceeds the 3 N", 50.0),
    ("skin_damping", 300.0, "[0, 200]", 0.0),
    ("tether_damping", 1e3, "[0, 200]", 20.0),
    ("mattress_friction", 3.0, "[0, 2] (a friction coefficient", 1.0),
    ("blanket_friction", 2.5, "[0, 2]", 0.1),
    ("blanket_mass", 50.0, "[0, 10] (kg", 2.5),
    ("blanket_thickness", 0.02, "pinched to 2 layers (0.04 m), which must stay within pinch_aperture + release_margin "
                                "(0.03 m)", 0.015),
    ("hang_length", 3.0, "(0, 2] (m: the blanket hangs from the gripper by at most the bed's length", 1.0),
])
def test_scene_parameters_outside_what_the_simulator_represents_are_refused(field, value, why, fine) -> None:
    """The message names the parameter, its value, the range and why; the ranges a lab meets pass."""
    with pytest.raises(ValueError) as refused:
        SceneConfig(**{field: value})
    assert f"SceneConfig.{field} = {value:g} is outside what the simulator represents: " in str(refused.value)
    assert why in str(refused.value)
    assert getattr(SceneConfig(**{field: fine}), field) == fine


@pytest.mark.parametrize("radius", [0.005, 0.3])
def test_a_limb_outside_what_the_simulator_represents_is_refused(radius) -> None:
    with pytest.raises(ValueError, match=re.escape(f"LimbConfig('fa').radius_end = {radius:g} is outside what the "
                                                   "simulator represents: [0.01, 0.15] (m: thinner than the gripper's")):
        LimbConfig("fa", (0.5, -0.5), (0.3, -0.5), 0.04, radius)


def test_every_scene_the_randomizations_draw_is_one_the_simulator_represents() -> None:
    """The trials' seeded scenes (SceneConfig.randomized) and bench_scenes' wide ones, at the
    ends of their ranges too, pass the bounds."""
    import runpy
    from pathlib import Path

    heights = [SceneConfig.randomized(np.random.default_rng(seed)).bed_height for seed in range(300)]
    assert 0.55 <= min(heights) < max(heights) <= 0.65  # the bounds did not clip or refuse any
    bench = runpy.run_path(str(Path(__file__).parents[1] / "benchmarks" / "bench_scenes.py"))
    wide = [bench["wide_scene"](np.random.default_rng(seed))[0] for seed in range(300)]
    assert max(sc.mattress_stiffness for sc in wide) > 3000.0 and min(sc.skin_stiffness for sc in wide) < 300.0

    for end in (0, 1):  # every draw at one end of its range
        drawn = {r.name: (r.low, r.high)[end] for r in bench["RANGES"]}
        scene = SceneConfig()
        k = 1.1 if end else 0.9
        limbs = tuple(replace(lb, radius_start=lb.radius_start * k * drawn["limb_scale"],
                              radius_end=lb.radius_end * k * drawn["limb_scale"]) for lb in scene.limbs)
        built = replace(scene, bed_height=drawn["bed_height"], limbs=limbs, mattress_stiffness=drawn["mattress_stiffness"],
                skin_stiffness=drawn["skin_stiffness"], blanket_mass=drawn["blanket_mass"],
                tether_stiffness=300.0 * drawn["blanket_mass"], mattress_friction=drawn["friction"],
                skin_friction=drawn["friction"], blanket_friction=drawn["friction"])
        assert (built.bed_height, built.mattress_stiffness) == (drawn["bed_height"], drawn["mattress_stiffness"])
        assert replace(scene, bed_height=scene.bed_height + (0.05 if end else -0.05)).bed_height != scene.bed_height


def test_bad_step_inputs_raise() -> None:
    w = World()
    with pytest.raises(ValueError, match="dt"):
        w.step(0.0, 0.0, [], OPEN)
    with pytest.raises(ValueError, match="center"):
        ContactSphere("a", np.array([0.0, np.nan, 0.0]), ZERO, 0.01)
    with pytest.raises(ValueError, match="radius"):
        ContactSphere("a", ZERO, ZERO, -0.01)


def test_randomized_is_deterministic_and_bounded() -> None:
    base = SceneConfig()
    a = SceneConfig.randomized(np.random.default_rng(7))
    b = SceneConfig.randomized(np.random.default_rng(7))
    c = SceneConfig.randomized(np.random.default_rng(8))
    assert a == b and a != c
    for cfg in (a, c):
        assert abs(cfg.bed_height - base.bed_height) <= 0.05
        assert abs(cfg.blanket_top_x - base.blanket_top_x) <= 0.05
        for lim, ref in zip(cfg.limbs, base.limbs):
            assert np.all(np.abs(np.subtract(lim.start, ref.start)) <= 0.03)
            assert 0.9 <= lim.radius_start / ref.radius_start <= 1.1
            assert lim.radius_end / ref.radius_end == pytest.approx(lim.radius_start / ref.radius_start)
        assert cfg.mattress_stiffness == base.mattress_stiffness
    soft = SceneConfig(mattress_stiffness=500.0)
    assert SceneConfig.randomized(np.random.default_rng(7), soft).mattress_stiffness == 500.0
    assert soft.randomized(np.random.default_rng(7)) == SceneConfig.randomized(np.random.default_rng(7), soft)
    World(a)  # a randomized scene builds a world
