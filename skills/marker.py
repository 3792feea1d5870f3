"""Cleaned marker area from two overhead images, as the paper measured it (a colour filter).

The paper drew dry-erase marker on a manikin's limb, wiped it, and measured the percentage of
the marker area erased "using a simple color filter applied to images taken by an overhead
camera". :func:`cleaned_fraction` does that: it thresholds the marker colour in HSV in the
``before`` and ``after`` images (inside an optional region of interest) and returns the share
of the marker pixels of ``before`` that are no longer marker-coloured in ``after``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class MarkerColour:
    """An HSV range (OpenCV units: H 0-179, S and V 0-255) of the marker ink.

    The default is a blue/violet dry-erase marker. A range whose ``h_low`` exceeds ``h_high``
    wraps around 180 (for red ink).
    """

    h_low: int = 95
    h_high: int = 140
    s_min: int = 80
    v_min: int = 40

    def __post_init__(self) -> None:
        for name, hi in (("h_low", 179), ("h_high", 179), ("s_min", 255), ("v_min", 255)):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or not 0 <= v <= hi:
                raise ValueError(f"MarkerColour.{name} must be an integer in [0, {hi}], got {v!r}")


def marker_mask(image: np.ndarray, colour: MarkerColour = MarkerColour(), roi: np.ndarray | None = None) -> np.ndarray:
    """Boolean H x W mask of marker-coloured pixels in a BGR uint8 ``image`` (inside ``roi`` if given)."""
    _check_image("image", image)
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    if colour.h_low <= colour.h_high:
        hue = (h >= colour.h_low) & (h <= colour.h_high)
    else:
        hue = (h >= colour.h_low) | (h <= colour.h_high)
    mask = hue & (s >= colour.s_min) & (v >= colour.v_min)
    if roi is not None:
        roi = np.asarray(roi)
        if roi.shape != mask.shape or roi.dtype != bool:
            raise ValueError(f"roi must be a boolean mask of shape {mask.shape}, got {roi.dtype} {roi.shape}")
        mask &= roi
    return mask


def cleaned_fraction(
    before: np.ndarray,
    after: np.ndarray,
    colour: MarkerColour = MarkerColour(),
    roi: np.ndarray | None = None,
    min_marker_pixels: int = 50,
) -> float:
    """Fraction (0..1) of the marker area in ``before`` that is gone in ``after``.

    Both are BGR uint8 images of the same size from the same fixed overhead camera. Raises
    ValueError when ``before`` holds fewer than ``min_marker_pixels`` marker pixels (wrong
    colour range or region), rather than returning a meaningless ratio.
    """
    if before.shape != after.shape:
        raise ValueError(f"before and after images differ in shape: {before.shape} vs {after.shape}")
    m0 = marker_mask(before, colour, roi)
    n0 = int(m0.sum())
    if n0 < min_marker_pixels:
        raise ValueError(
            f"only {n0} marker pixels in the 'before' image (need {min_marker_pixels}); check the colour range and roi"
        )
    m1 = marker_mask(after, colour, roi)
    return float((m0 & ~m1).sum() / n0)


def _check_image(name: str, image: np.ndarray) -> None:
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        shape = getattr(image, "shape", None)
        dtype = getattr(image, "dtype", type(image).__name__)
        raise ValueError(f"{name} must be a BGR uint8 H x W x 3 array, got {dtype} with shape {shape}")
