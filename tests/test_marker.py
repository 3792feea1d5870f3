"""The overhead-image colour filter that measures the cleaned marker area."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from skills.marker import MarkerColour, cleaned_fraction, marker_mask

BLUE_INK = (200, 60, 40)  # BGR of a blue dry-erase marker
SKIN = (150, 170, 200)


def _limb_image(cleaned_cols: int = 0) -> np.ndarray:
    img = np.full((120, 200, 3), SKIN, np.uint8)
    cv2.rectangle(img, (40, 40), (159, 79), BLUE_INK, -1)  # 120 x 40 px of marker
    if cleaned_cols:
        img[40:80, 40 : 40 + cleaned_cols] = SKIN
    rng = np.random.default_rng(0)
    return cv2.add(img, rng.integers(0, 6, img.shape, dtype=np.uint8))


def test_mask_finds_the_ink_only() -> None:
    m = marker_mask(_limb_image())
    assert m.sum() == 120 * 40
    assert not m[:40].any() and not m[80:].any()


@pytest.mark.parametrize("cols, expected", [(0, 0.0), (30, 0.25), (60, 0.5), (120, 1.0)])
def test_cleaned_fraction(cols: int, expected: float) -> None:
    assert cleaned_fraction(_limb_image(), _limb_image(cols)) == pytest.approx(expected, abs=1e-9)


def test_roi_and_red_ink_wrap_around() -> None:
    roi = np.zeros((120, 200), bool)
    roi[:, :100] = True
    assert cleaned_fraction(_limb_image(), _limb_image(60), roi=roi) == pytest.approx(1.0)  # the roi holds cols 40-99
    red = np.full((20, 20, 3), (30, 30, 220), np.uint8)
    assert marker_mask(red, MarkerColour(h_low=170, h_high=10)).all()


def test_bad_input_raises() -> None:
    with pytest.raises(ValueError, match="only 0 marker pixels"):
        cleaned_fraction(np.full((50, 50, 3), SKIN, np.uint8), np.full((50, 50, 3), SKIN, np.uint8))
    with pytest.raises(ValueError, match="differ in shape"):
        cleaned_fraction(_limb_image(), _limb_image()[:60])
    with pytest.raises(ValueError, match="BGR uint8"):
        marker_mask(np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="h_low"):
        MarkerColour(h_low=200)
