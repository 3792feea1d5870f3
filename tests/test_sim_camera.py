"""Tests of robot_io.sim.camera: the synthetic eye-in-hand gripper image."""

from __future__ import annotations

import numpy as np
import pytest

from robot_io.sim import MockConfig, MockStretch, SimCameraConfig
from robot_io.sim.backgrounds import ENVIRONMENTS
from robot_io.sim.camera import (
    CAMERA_GRIPPERS,
    FORCE_GAIN_PX_PER_N,
    PNEUMATIC_SOFTNESS,
    render_gripper_image,
)
from robot_io.wrench import InvalidWrenchError

ZERO = np.zeros(6)
APERTURE = 0.05  # m
CLEAN = SimCameraConfig(nuisance=False)
PNEUMATIC = SimCameraConfig(gripper="pneumatic", nuisance=False)
#: The moderate load of each component applied alone: 8 N or 0.5 N·m.
MODERATE = [8.0, 8.0, 8.0, 0.5, 0.5, 0.5]
#: Rows and columns of a 640x480 frame that the network's 224x224 crop covers (tendon crop:
#: resize to 366x275, rows [51, 275), columns [59, 283), scaled back by 480 / 275).
CROP = (slice(89, 480), slice(103, 494))


def unit(i: int, value: float) -> np.ndarray:
    w = np.zeros(6)
    w[i] = value
    return w


def dark_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the dark fingers and housing (the background is much brighter)."""
    return img.max(axis=2) < 58


def pad_mask(img: np.ndarray, gripper: str = "tendon") -> np.ndarray:
    b, g, r = (img[..., i].astype(int) for i in range(3))
    if gripper == "tendon":  # reddish silicone pads
        return (r > 120) & (r - b > 60) & (r - g > 60)
    return (r > 180) & (g > 140) & (b < 110)  # yellow pneumatic tips


def pad_centroid(img: np.ndarray, gripper: str = "tendon") -> np.ndarray:
    """(x, y) centroid (px) of the fingertip pads."""
    ys, xs = np.nonzero(pad_mask(img, gripper))
    assert xs.size > 50, "fingertip pads not found"
    return np.array([xs.mean(), ys.mean()])


def pads(img: np.ndarray) -> tuple[tuple[float, float, int], tuple[float, float, int]]:
    """(x, y, area) of the left and the right pad."""
    ys, xs = np.nonzero(pad_mask(img))
    mid = xs.mean()
    out = []
    for sel in (xs < mid, xs >= mid):
        out.append((xs[sel].mean(), ys[sel].mean(), int(sel.sum())))
    return out[0], out[1]


def test_shape_dtype_and_fresh_array() -> None:
    img = render_gripper_image(ZERO, APERTURE)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    assert img.flags.writeable and img.flags.c_contiguous
    img[:] = 0  # must not corrupt any cache
    assert render_gripper_image(ZERO, APERTURE).max() > 100
    small = render_gripper_image(ZERO, APERTURE, width=320, height=240)
    assert small.shape == (240, 320, 3)
    assert render_gripper_image(ZERO, APERTURE, config=CLEAN, width=100, height=77).shape == (77, 100, 3)


def test_fingers_are_dark_and_in_the_lower_half_inside_the_crop() -> None:
    mask = dark_mask(render_gripper_image(ZERO, APERTURE))
    upper, lower = mask[:240], mask[240:]
    assert lower.sum() > 20 * upper.sum()
    assert lower.mean() > 0.05  # two fingers and the housing cover a good part of it
    inside = np.zeros_like(mask)
    inside[CROP] = True
    assert mask[inside].sum() > 0.97 * mask.sum()


def test_deterministic_for_same_arguments() -> None:
    w = np.array([2.0, -1.0, 0.5, 0.01, 0.02, 0.1])
    for cfg in (None, SimCameraConfig(gripper="pneumatic", environment="floor", jpeg_quality=80)):
        for hold in ("cloth", "rigid"):
            a = render_gripper_image(w, APERTURE, holding=hold, seed=3, frame_index=17, config=cfg, wrist_speed=0.1)
            b = render_gripper_image(w, APERTURE, holding=hold, seed=3, frame_index=17, config=cfg, wrist_speed=0.1)
            np.testing.assert_array_equal(a, b)


def test_nuisance_depends_on_seed_and_frame_index_and_drifts_slowly() -> None:
    a = render_gripper_image(ZERO, APERTURE, frame_index=0)
    b = render_gripper_image(ZERO, APERTURE, frame_index=1)
    c = render_gripper_image(ZERO, APERTURE, seed=1)
    far = render_gripper_image(ZERO, APERTURE, frame_index=300)  # 10 s later
    bg = (slice(0, 150), slice(None))  # top band: background only
    assert not np.array_equal(a[bg], b[bg])
    assert not np.array_equal(a[bg], c[bg])
    diff = lambda p, q: np.abs(p[bg].astype(int) - q[bg].astype(int))  # noqa: E731
    assert diff(a, b).max() <= 14  # consecutive frames: sensor noise plus a tiny drift
    assert abs(diff(a, b).mean() - 4) < 2  # ... mostly noise
    # over seconds, or between sessions, the light changes much more than the noise
    assert np.abs(far[bg].astype(float).mean(axis=(0, 1)) - a[bg].astype(float).mean(axis=(0, 1))).max() > 2
    lit = [render_gripper_image(ZERO, APERTURE, seed=s)[bg].reshape(-1, 3).mean(axis=0) for s in range(6)]
    assert np.ptp(np.array(lit)[:, 1]) > 10  # light level between sessions
    cast = [v / v.mean() for v in lit]
    assert np.ptp(np.array(cast), axis=0).max() > 0.02  # colour cast
    # a clean camera has no noise and no drift
    np.testing.assert_array_equal(render_gripper_image(ZERO, APERTURE, config=CLEAN, frame_index=0),
                                  render_gripper_image(ZERO, APERTURE, config=CLEAN, frame_index=99, seed=5))


def test_force_moves_the_fingertips_by_the_documented_convention() -> None:
    rest = pad_centroid(render_gripper_image(ZERO, APERTURE))
    gain = FORCE_GAIN_PX_PER_N
    # +Fx: image down.
    down = pad_centroid(render_gripper_image(np.array([10.0, 0, 0, 0, 0, 0]), APERTURE)) - rest
    assert down[1] == pytest.approx(10 * gain, abs=2.0) and abs(down[0]) < 2.0
    # -Fy: image right.
    right = pad_centroid(render_gripper_image(np.array([0, -10.0, 0, 0, 0, 0]), APERTURE)) - rest
    assert right[0] == pytest.approx(10 * gain, abs=2.0) and abs(right[1]) < 2.0
    assert 40 <= 10 * gain <= 60  # a 10 N load moves the tips by 40-60 px


@pytest.mark.parametrize("gripper", CAMERA_GRIPPERS)
def test_each_component_changes_the_gripper_inside_the_crop_and_not_the_far_background(gripper: str) -> None:
    cfg = SimCameraConfig(gripper=gripper)
    rest = render_gripper_image(ZERO, APERTURE, config=cfg, seed=4, frame_index=33)
    changed = []
    for i, v in enumerate(MODERATE):
        img = render_gripper_image(unit(i, v), APERTURE, config=cfg, seed=4, frame_index=33)
        diff = np.any(img != rest, axis=2)
        np.testing.assert_array_equal(img[:120], rest[:120])  # the far background is untouched
        inside = diff[CROP].sum()
        assert inside > 150, (gripper, i, inside)
        assert inside == diff.sum()  # every change is inside the network's crop
        changed.append(np.abs(img[CROP].astype(int) - rest[CROP].astype(int)).sum())
        # ... and the opposite load changes the image differently (the sign shows)
        opposite = render_gripper_image(unit(i, -v), APERTURE, config=cfg, seed=4, frame_index=33)
        assert np.any(opposite != img, axis=2).sum() > 100
    # Fz is the least visible force, as in the paper: at an equal 8 N it moves the pads far less
    # than Fx or Fy do (it shows as the fingers' sideways bow and the pads' size)
    rest_c = pad_centroid(rest, gripper)
    moved = [np.linalg.norm(pad_centroid(render_gripper_image(unit(i, 8.0), APERTURE, config=cfg, seed=4,
                                                               frame_index=33), gripper) - rest_c) for i in range(3)]
    assert moved[2] < 0.25 * min(moved[0], moved[1]), moved


def test_each_component_deforms_the_gripper_in_its_own_way() -> None:
    rest = render_gripper_image(ZERO, APERTURE, config=CLEAN)
    (lx, ly, la), (rx, ry, ra) = pads(rest)
    assert ly == pytest.approx(ry, abs=1.0) and la == pytest.approx(ra, rel=0.05)
    imgs = [render_gripper_image(unit(i, v), APERTURE, config=CLEAN) for i, v in enumerate(MODERATE)]
    feats = [pads(im) for im in imgs]
    # Fz (+8 N pulls the tips away from the lens): both pads smaller, hardly moved
    (zl, zr) = feats[2]
    assert zl[2] < la and zr[2] < ra and abs(zl[1] - ly) < 8  # FZ_GAIN_PX_PER_N x 8 N = 6.4 px
    # -Fz: bigger
    push = pads(render_gripper_image(unit(2, -8.0), APERTURE, config=CLEAN))
    assert push[0][2] > la and push[1][2] > ra
    # Tx rocks the pair: the left pad shrinks and rises, the right grows and sinks, and both
    # swing right (image right = -Fy: the way -Fy moves them, as a tip force -Fy makes +Tx)
    (xl, xr) = feats[3]
    assert xl[2] < 0.85 * la and xr[2] > 1.1 * ra and xl[1] < ly - 2 and xr[1] > ry + 2
    assert xl[0] > lx + 4 and xr[0] > rx + 4
    # Ty pitches both tips: both pads swing down the same (as +Fx moves them, a tip force +Fx
    # making +Ty), and foreshorten (their red area shrinks)
    (yl, yr) = feats[4]
    assert yl[1] > ly + 4 and yr[1] > ry + 4 and yl[1] == pytest.approx(yr[1], abs=1.0)
    assert yl[2] < 0.99 * la and yr[2] < 0.99 * ra  # cos(12.5 deg) = 0.976
    # Ty moves only the distal end; Fx moves the middle of the fingers too
    mid_rows = slice(330, 370)
    assert np.array_equal(dark_mask(imgs[4])[mid_rows], dark_mask(rest)[mid_rows]) or (
        np.sum(dark_mask(imgs[4])[mid_rows] != dark_mask(rest)[mid_rows])
        < 0.3 * np.sum(dark_mask(imgs[0])[mid_rows] != dark_mask(rest)[mid_rows])
    )
    # Tz twists counter-clockwise: right tip up, left tip down, sizes equal
    (tl, tr) = feats[5]
    assert tr[1] < tl[1] - 5 and tl[2] == pytest.approx(tr[2], rel=0.1)


def test_a_contacts_force_and_moment_move_the_pads_the_same_way() -> None:
    """A tip force at the grasp centre (L = 0.23 m along the fingers) loads the sensor with the
    force and its moment together: Fx with Ty = L Fx, Fy with Tx = -L Fy. The pair must move the
    pads further than the force alone, never cancel it (the moment cue once swung the tips up
    while the force moved them down, so a network could barely see a contact's Fx)."""
    lever = 0.23
    for config in (CLEAN, PNEUMATIC):
        gripper = config.gripper
        rest = pad_centroid(render_gripper_image(ZERO, APERTURE, config=config), gripper)
        for k, moment, sign in ((0, 4, 1.0), (1, 3, -1.0)):
            force = np.zeros(6)
            force[k] = 4.0
            pair = force.copy()
            pair[moment] = sign * lever * 4.0
            alone = pad_centroid(render_gripper_image(force, APERTURE, config=config), gripper) - rest
            both = pad_centroid(render_gripper_image(pair, APERTURE, config=config), gripper) - rest
            axis = 1 if k == 0 else 0  # Fx: image down; Fy: image left
            assert abs(both[axis]) > 1.3 * abs(alone[axis]) and np.sign(both[axis]) == np.sign(alone[axis]), (
                gripper, k, alone, both)


def test_tz_twists_and_aperture_spreads_the_fingertips() -> None:
    (lx, ly, _), (rx, ry, _) = pads(render_gripper_image(ZERO, APERTURE))
    assert ly == pytest.approx(ry, abs=1.0)
    (_, tly, _), (_, try_, _) = pads(render_gripper_image(np.array([0, 0, 0, 0, 0, 0.3]), APERTURE))
    assert try_ < tly - 5  # counter-clockwise in the image: right tip up, left tip down
    (wlx, _, _), (wrx, _, _) = pads(render_gripper_image(ZERO, 2 * APERTURE))
    assert (wrx - wlx) > (rx - lx) + 30


def test_pneumatic_deflects_more_than_tendon_and_looks_different() -> None:
    load = np.array([6.0, 0, 0, 0, 0, 0])
    tendon = pad_centroid(render_gripper_image(load, APERTURE, config=CLEAN)) - pad_centroid(
        render_gripper_image(ZERO, APERTURE, config=CLEAN))
    pneu = pad_centroid(render_gripper_image(load, APERTURE, config=PNEUMATIC), "pneumatic") - pad_centroid(
        render_gripper_image(ZERO, APERTURE, config=PNEUMATIC), "pneumatic")
    assert pneu[1] == pytest.approx(PNEUMATIC_SOFTNESS * tendon[1], rel=0.1) and pneu[1] > 1.5 * tendon[1]
    a = render_gripper_image(ZERO, APERTURE, config=CLEAN)
    b = render_gripper_image(ZERO, APERTURE, config=PNEUMATIC)
    assert pad_mask(b, "pneumatic").sum() > 300 and pad_mask(b).sum() == 0  # yellow tips, no red pads
    assert np.any(a != b, axis=2)[CROP].mean() > 0.1
    # thicker fingers, centred on the pneumatic crop column (0.534 of the width)
    assert pad_centroid(b, "pneumatic")[0] > pad_centroid(a)[0] + 30


def test_large_loads_saturate_and_stay_in_view() -> None:
    for cfg, gripper in ((CLEAN, "tendon"), (PNEUMATIC, "pneumatic")):
        for sign in (1.0, -1.0):
            huge = sign * np.array([1e4, -1e4, 1e4, 1e3, -1e3, 1e3])
            img = render_gripper_image(huge, APERTURE, config=cfg)
            x, y = pad_centroid(img, gripper)
            assert 40 < x < 600 and 100 < y < 470
            assert dark_mask(img).any() or gripper == "pneumatic"
            # saturated: ten times the load looks the same
            np.testing.assert_array_equal(img, render_gripper_image(10 * huge, APERTURE, config=cfg))
        for i in range(6):  # each component alone stays in the crop
            img = render_gripper_image(unit(i, 1e5), APERTURE, config=cfg)
            rest = render_gripper_image(ZERO, APERTURE, config=cfg)
            diff = np.any(img != rest, axis=2)
            assert diff[CROP].sum() == diff.sum() > 0


def test_holding_draws_a_coloured_object_between_the_fingertips() -> None:
    plain = render_gripper_image(ZERO, APERTURE)
    sizes = {}
    for kind in ("cloth", "blanket", "rigid"):
        img = render_gripper_image(ZERO, APERTURE, holding=kind)
        diff = np.any(img != plain, axis=2)
        ys, xs = np.nonzero(diff)
        assert diff.sum() > 500
        assert 150 < ys.mean() < 360 and 180 < xs.mean() < 420  # between the fingertips
        assert np.ptp(img[diff].astype(int), axis=1).mean() > 30  # coloured, not grey
        sizes[kind] = diff.sum()
    assert sizes["cloth"] < sizes["blanket"]


def test_a_held_fabric_partly_occludes_a_finger_with_nuisance() -> None:
    clean = render_gripper_image(ZERO, APERTURE, holding="blanket", config=CLEAN)
    lower = (slice(335, 430), slice(None))  # the fingers' middles, below the blanket's blob
    assert np.any(clean[lower] != render_gripper_image(ZERO, APERTURE, config=CLEAN)[lower], axis=2).sum() == 0
    covered = []
    for frame in (0, 150):
        on = render_gripper_image(ZERO, APERTURE, holding="blanket", frame_index=frame)
        off = render_gripper_image(ZERO, APERTURE, frame_index=frame)
        covered.append(np.sum(dark_mask(off)[lower] & ~dark_mask(on)[lower]))
        assert covered[-1] > 100  # part of one finger hidden
    assert covered[0] != covered[1]  # the fold drifts


def test_environments_differ_and_are_cached() -> None:
    means, imgs = [], []
    for env in ENVIRONMENTS:
        cfg = SimCameraConfig(environment=env, nuisance=False)
        img = render_gripper_image(ZERO, APERTURE, config=cfg)
        imgs.append(img)
        means.append(img[:150].reshape(-1, 3).mean(axis=0))
        assert img[:150].std() > 3  # textured
        np.testing.assert_array_equal(img, render_gripper_image(ZERO, APERTURE, config=cfg))
    assert len(ENVIRONMENTS) >= 4
    for i in range(len(imgs)):
        for j in range(i):
            d = np.abs(imgs[i][:150].astype(int) - imgs[j][:150].astype(int)).mean()
            assert d > 10, (ENVIRONMENTS[i], ENVIRONMENTS[j], d)
        # the gripper is drawn the same in every environment
        centre = (slice(300, None), slice(200, 440))
        assert dark_mask(imgs[i])[centre].sum() == pytest.approx(dark_mask(imgs[0])[centre].sum(), rel=0.05)


def test_jpeg_option_encodes_like_a_recorder() -> None:
    raw = render_gripper_image(ZERO, APERTURE, frame_index=5)
    q = render_gripper_image(ZERO, APERTURE, frame_index=5, config=SimCameraConfig(jpeg_quality=60))
    assert q.shape == raw.shape and q.dtype == np.uint8
    err = np.abs(q.astype(int) - raw.astype(int)).mean()
    assert 0.3 < err < 6
    hi = render_gripper_image(ZERO, APERTURE, frame_index=5, config=SimCameraConfig(jpeg_quality=95))
    assert np.abs(hi.astype(int) - raw.astype(int)).mean() < err


def test_motion_blur_only_when_moving() -> None:
    rest = render_gripper_image(ZERO, APERTURE, frame_index=3)
    np.testing.assert_array_equal(rest, render_gripper_image(ZERO, APERTURE, frame_index=3, wrist_speed=0.0))
    np.testing.assert_array_equal(rest, render_gripper_image(ZERO, APERTURE, frame_index=3, wrist_speed=0.01))
    env = SimCameraConfig(environment="kitchen")  # sharp tile edges
    still = render_gripper_image(ZERO, APERTURE, frame_index=3, config=env)
    slow = render_gripper_image(ZERO, APERTURE, frame_index=3, config=env, wrist_speed=0.05)
    fast = render_gripper_image(ZERO, APERTURE, frame_index=3, config=env, wrist_speed=0.2)

    def sharpness(img: np.ndarray) -> float:
        g = img[:150].astype(float).mean(axis=2)
        return float(np.abs(np.diff(g, axis=1)).mean())

    assert sharpness(still) > sharpness(slow) > sharpness(fast)
    # the gripper moves with the camera: it stays sharp
    assert np.sum(dark_mask(fast)[300:] != dark_mask(still)[300:]) < 0.01 * dark_mask(still)[300:].sum()  # edges
    np.testing.assert_allclose(pad_centroid(fast), pad_centroid(still), atol=0.3)
    off = SimCameraConfig(environment="kitchen", motion_blur=False)
    blurred_off = render_gripper_image(ZERO, APERTURE, frame_index=3, config=off, wrist_speed=0.2)
    np.testing.assert_array_equal(still, blurred_off)


def test_mock_stretch_renders_with_its_camera_config() -> None:
    cfg = MockConfig(camera=SimCameraConfig(gripper="pneumatic", environment="kitchen"))
    robot = MockStretch(config=cfg)
    frame = robot.get_frame()
    assert frame.image.shape == (480, 640, 3) and frame.image.dtype == np.uint8
    assert pad_mask(frame.image, "pneumatic").sum() > 300
    default = MockStretch().get_frame().image
    assert np.abs(frame.image[:150].astype(int) - default[:150].astype(int)).mean() > 15
    # moving the lift blurs the background of the frames
    clean = MockConfig(camera=SimCameraConfig(environment="kitchen", nuisance=False))
    robot, still = MockStretch(config=clean), MockStretch(config=clean)
    still.sleep(0.6)
    robot.move_by("lift", 0.1, speed=0.1)
    robot.sleep(0.6)  # at 0.1 m/s by now: 6 px of blur
    moving, rest = robot.get_frame(), still.get_frame()
    assert moving.seq == rest.seq
    assert np.abs(np.diff(moving.image[:150].astype(float), axis=1)).mean() < 0.8 * np.abs(
        np.diff(rest.image[:150].astype(float), axis=1)).mean()
    # a mapping of its fields is built into a SimCameraConfig (as from YAML); anything else is refused
    assert MockConfig(camera={"gripper": "pneumatic"}).camera == SimCameraConfig(gripper="pneumatic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="MockConfig.camera: expected a SimCameraConfig"):
        MockConfig(camera="pneumatic")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"gripper": "hard"}, "SimCameraConfig.gripper must be one of tendon, pneumatic"),
        ({"environment": "moon"}, "SimCameraConfig.environment must be one of bed_sheets"),
        ({"nuisance": 1}, "SimCameraConfig.nuisance: expected true or false, got 1"),
        ({"motion_blur": "yes"}, "SimCameraConfig.motion_blur: expected true or false, got 'yes'"),
        ({"jpeg_quality": 0}, "SimCameraConfig.jpeg_quality"),
        ({"jpeg_quality": 101}, "SimCameraConfig.jpeg_quality"),
        ({"jpeg_quality": 90.5}, "SimCameraConfig.jpeg_quality"),
        ({"jpeg_quality": "high"}, "SimCameraConfig.jpeg_quality"),
        ({"jpeg_quality": True}, "SimCameraConfig.jpeg_quality"),
    ],
)
def test_bad_config_values_raise(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SimCameraConfig(**kwargs)


def test_config_from_dict() -> None:
    cfg = SimCameraConfig.from_dict({"gripper": "pneumatic", "environment": "floor", "jpeg_quality": 90})
    assert cfg == SimCameraConfig(gripper="pneumatic", environment="floor", jpeg_quality=90)
    assert SimCameraConfig.from_dict(cfg.to_dict()) == cfg
    assert SimCameraConfig.from_dict({}) == SimCameraConfig()
    with pytest.raises(ValueError, match=r"unknown SimCameraConfig keys: \['colour'\]"):
        SimCameraConfig.from_dict({"colour": "red"})
    with pytest.raises(ValueError, match="needs a mapping"):
        SimCameraConfig.from_dict([("gripper", "tendon")])  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "wrench, match",
    [
        (np.zeros(3), r"wrench_sensor must have shape \(6,\)"),
        (np.array([0, 0, np.nan, 0, 0, 0]), "wrench_sensor holds non-finite values in Fz"),
        (np.array([0, 0, 0, 0, 0, np.inf]), "Tz"),
    ],
)
def test_bad_wrench_raises(wrench: np.ndarray, match: str) -> None:
    with pytest.raises(InvalidWrenchError, match=match):
        render_gripper_image(wrench, APERTURE)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"aperture_m": -0.01}, "aperture_m"),
        ({"aperture_m": float("nan")}, "aperture_m"),
        ({"aperture_m": "wide"}, "aperture_m"),
        ({"width": 0}, "width"),
        ({"height": 480.0}, "height"),
        ({"holding": "towel"}, "holding.*cloth, blanket, rigid.*towel"),
        ({"seed": -1}, "seed"),
        ({"frame_index": 1.5}, "frame_index"),
        ({"config": {"gripper": "tendon"}}, "config must be a SimCameraConfig"),
        ({"wrist_speed": -0.1}, "wrist_speed must be non-negative"),
        ({"wrist_speed": float("inf")}, "wrist_speed must be finite"),
    ],
)
def test_bad_arguments_raise(kwargs: dict, match: str) -> None:
    args = {"aperture_m": APERTURE, **kwargs}
    aperture = args.pop("aperture_m")
    with pytest.raises(ValueError, match=match):
        render_gripper_image(ZERO, aperture, **args)


def test_room_variants_differ_from_the_canonical_look_and_are_deterministic() -> None:
    for env in ENVIRONMENTS:
        canon = render_gripper_image(ZERO, APERTURE, config=SimCameraConfig(environment=env, nuisance=False))
        assert np.array_equal(canon, render_gripper_image(
            ZERO, APERTURE, config=SimCameraConfig(environment=env, nuisance=False, variant=0)))
        rooms = [render_gripper_image(ZERO, APERTURE, config=SimCameraConfig(environment=env, nuisance=False,
                                                                             variant=v)) for v in (1, 2)]
        np.testing.assert_array_equal(rooms[0], render_gripper_image(
            ZERO, APERTURE, config=SimCameraConfig(environment=env, nuisance=False, variant=1)))
        for img in rooms:
            assert np.abs(img[:150].astype(int) - canon[:150].astype(int)).mean() > 5, env
        # the gripper is the same in every room
        centre = (slice(300, None), slice(200, 440))
        assert dark_mask(rooms[0])[centre].sum() == pytest.approx(dark_mask(canon)[centre].sum(), rel=0.05)


@pytest.mark.parametrize("variant", [-1, 1.5, True, "a"])
def test_bad_variant_raises(variant: object) -> None:
    with pytest.raises(ValueError, match="variant"):
        SimCameraConfig(variant=variant)  # type: ignore[arg-type]


def test_the_randomized_background_is_named_only_and_differs_per_variant() -> None:
    """``"patterned"`` (domain randomization) renders a new bold pattern per variant; it is not
    one of the rooms a default dataset uses."""
    from robot_io.sim.backgrounds import ALL_ENVIRONMENTS, RANDOMIZED_ENVIRONMENTS

    assert "patterned" in RANDOMIZED_ENVIRONMENTS and "patterned" not in ENVIRONMENTS
    assert set(ALL_ENVIRONMENTS) == set(ENVIRONMENTS) | set(RANDOMIZED_ENVIRONMENTS)
    imgs = [render_gripper_image(ZERO, APERTURE, config=SimCameraConfig(environment="patterned", variant=v, nuisance=False))
            for v in (1, 2, 3)]
    for i, img in enumerate(imgs):
        assert img[:150].std() > 10  # bold
        for other in imgs[:i]:
            assert np.abs(img[:150].astype(int) - other[:150].astype(int)).mean() > 10
    with pytest.raises(ValueError, match="environment"):
        SimCameraConfig(environment="patternd")


def test_render_sensitivity_benchmark_reports_each_component_and_contact_loads(capsys) -> None:
    """benchmarks/render_sensitivity.py: every component changes the crop, the grasp centre sits
    ahead of the sensor along the fingers, and the contact rows compare a load with its parts."""
    import runpy
    from pathlib import Path

    ns = runpy.run_path(str(Path(__file__).resolve().parents[1] / "benchmarks" / "render_sensitivity.py"))
    r = ns["grasp_centre_lever"]()
    assert 0.1 < r[2] < 0.4 and abs(r[0]) < 0.05 and abs(r[1]) < 0.05  # m, along the fingers
    assert ns["main"](["--crop", "64"]) == 0
    out = capsys.readouterr().out
    per_unit = {line.split()[0]: float(line.split("|")[-1]) for line in out.splitlines()
                if len(line.split()) > 1 and line.split()[1] == "alone"}
    assert set(per_unit) == {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"} and min(per_unit.values()) > 0
    assert out.count("contact") == 1 and "smallest together / larger part" in out
    worst = float(out.split("smallest together / larger part:")[1].split()[0])
    assert worst >= 1.0  # a contact's force and moment add in the image; they never cancel
