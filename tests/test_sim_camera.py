"""Tests of robot_io.sim_camera: the synthetic eye-in-hand gripper image."""

from __future__ import annotations

import numpy as np
import pytest

from robot_io.sim_camera import FORCE_GAIN_PX_PER_N, render_gripper_image
from robot_io.wrench import InvalidWrenchError

ZERO = np.zeros(6)
APERTURE = 0.05  # m


def dark_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the dark fingers and housing (the background is much brighter)."""
    return img.max(axis=2) < 58


def pad_centroid(img: np.ndarray) -> np.ndarray:
    """(x, y) centroid (px) of the reddish fingertip pads."""
    b, g, r = (img[..., i].astype(int) for i in range(3))
    ys, xs = np.nonzero((r > 120) & (r - b > 60) & (r - g > 60))
    assert xs.size > 50, "fingertip pads not found"
    return np.array([xs.mean(), ys.mean()])


def test_shape_dtype_and_fresh_array() -> None:
    img = render_gripper_image(ZERO, APERTURE)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    assert img.flags.writeable and img.flags.c_contiguous
    img[:] = 0  # must not corrupt any cache
    assert render_gripper_image(ZERO, APERTURE).max() > 100
    small = render_gripper_image(ZERO, APERTURE, width=320, height=240)
    assert small.shape == (240, 320, 3)


def test_fingers_are_dark_and_in_the_lower_half() -> None:
    mask = dark_mask(render_gripper_image(ZERO, APERTURE))
    upper, lower = mask[:240], mask[240:]
    assert lower.sum() > 20 * upper.sum()
    assert lower.mean() > 0.05  # two fingers and the housing cover a good part of it


def test_deterministic_for_same_arguments() -> None:
    w = np.array([2.0, -1.0, 0.5, 0.01, 0.02, 0.1])
    a = render_gripper_image(w, APERTURE, holding="cloth", seed=3, frame_index=17)
    b = render_gripper_image(w, APERTURE, holding="cloth", seed=3, frame_index=17)
    np.testing.assert_array_equal(a, b)


def test_background_noise_depends_on_seed_and_frame_index() -> None:
    a = render_gripper_image(ZERO, APERTURE, frame_index=0)
    b = render_gripper_image(ZERO, APERTURE, frame_index=1)
    c = render_gripper_image(ZERO, APERTURE, seed=1)
    bg = (slice(0, 150), slice(None))  # top band: background only
    assert not np.array_equal(a[bg], b[bg])
    assert not np.array_equal(a[bg], c[bg])
    # ... and the noise is mild.
    assert np.abs(a[bg].astype(int) - b[bg].astype(int)).max() <= 12


def test_force_moves_the_fingertips_by_the_documented_convention() -> None:
    rest = pad_centroid(render_gripper_image(ZERO, APERTURE))
    gain = FORCE_GAIN_PX_PER_N
    # +Fx: image down.
    down = pad_centroid(render_gripper_image(np.array([10.0, 0, 0, 0, 0, 0]), APERTURE)) - rest
    assert down[1] == pytest.approx(10 * gain, abs=2.0) and abs(down[0]) < 2.0
    # -Fy: image right.
    right = pad_centroid(render_gripper_image(np.array([0, -10.0, 0, 0, 0, 0]), APERTURE)) - rest
    assert right[0] == pytest.approx(10 * gain, abs=2.0) and abs(right[1]) < 2.0
    assert 20 <= 10 * gain <= 40  # a 10 N load moves the tips by 20-40 px


def test_force_changes_the_fingertip_region_and_not_the_far_background() -> None:
    a = render_gripper_image(ZERO, APERTURE)
    b = render_gripper_image(np.array([0.0, 8.0, 0, 0, 0, 0]), APERTURE)
    tips = (slice(200, 330), slice(150, 450))
    changed = np.any(a[tips] != b[tips], axis=2).mean()
    assert changed > 0.03
    np.testing.assert_array_equal(a[:100], b[:100])


def test_tz_twists_and_aperture_spreads_the_fingertips() -> None:
    def pad_xs(img: np.ndarray) -> tuple[float, float, float, float]:
        b, g, r = (img[..., i].astype(int) for i in range(3))
        ys, xs = np.nonzero((r > 120) & (r - b > 60) & (r - g > 60))
        mid = xs.mean()
        left, right = xs < mid, xs >= mid
        return xs[left].mean(), ys[left].mean(), xs[right].mean(), ys[right].mean()

    lx, ly, rx, ry = pad_xs(render_gripper_image(ZERO, APERTURE))
    assert ly == pytest.approx(ry, abs=1.0)
    _, tly, _, try_ = pad_xs(render_gripper_image(np.array([0, 0, 0, 0, 0, 0.3]), APERTURE))
    assert try_ < tly - 5  # counter-clockwise in the image: right tip up, left tip down
    wlx, _, wrx, _ = pad_xs(render_gripper_image(ZERO, 2 * APERTURE))
    assert (wrx - wlx) > (rx - lx) + 30


def test_holding_draws_a_coloured_blob() -> None:
    plain = render_gripper_image(ZERO, APERTURE)
    for kind in ("cloth", "blanket"):
        img = render_gripper_image(ZERO, APERTURE, holding=kind)
        diff = np.any(img != plain, axis=2)
        ys, xs = np.nonzero(diff)
        assert diff.sum() > 500
        assert 150 < ys.mean() < 360 and 180 < xs.mean() < 420  # between the fingertips
        assert np.ptp(img[diff].astype(int), axis=1).mean() > 30  # coloured, not grey
    cloth = render_gripper_image(ZERO, APERTURE, holding="cloth")
    blanket = render_gripper_image(ZERO, APERTURE, holding="blanket")
    assert np.any(cloth != plain, axis=2).sum() < np.any(blanket != plain, axis=2).sum()


def test_large_loads_stay_in_view() -> None:
    img = render_gripper_image(np.array([1e4, -1e4, 1e4, 0, 0, 1e3]), APERTURE)
    assert pad_centroid(img)[1] < 480 and dark_mask(img).any()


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
        ({"holding": "towel"}, "holding.*cloth, blanket.*towel"),
        ({"seed": -1}, "seed"),
        ({"frame_index": 1.5}, "frame_index"),
    ],
)
def test_bad_arguments_raise(kwargs: dict, match: str) -> None:
    args = {"aperture_m": APERTURE, **kwargs}
    aperture = args.pop("aperture_m")
    with pytest.raises(ValueError, match=match):
        render_gripper_image(ZERO, aperture, **args)
