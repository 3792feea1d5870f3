"""What the image check measures on one camera frame (:class:`ImageMeasures`).

The measures, all on a small grey thumbnail of the frame (80x60 px by default, made by area
averaging; well under 1 ms per 640x480 frame), grey levels 0-255:

- *brightness*: the mean grey level;
- *dark fraction* / *saturated fraction*: the fraction of thumbnail pixels at or below
  ``dark_level`` / at or above ``saturated_level`` (a thumbnail pixel is the mean of an 8x8
  block of a 640x480 frame, so single hot or dead pixels do not count);
- *texture*: mean ``|G1 - G3|`` (grey levels), the difference of two Gaussian blurs of the
  thumbnail (sigma 1 and 3 thumbnail px): the energy of structure 10-50 frame px across, as
  the gripper's edges. A covered lens or a blank/defocused view has almost none, and sensor
  noise (finer than that band) hardly adds to it;
- *template*: a ``template_size`` (40x30) grey thumbnail normalized to zero mean and unit
  standard deviation (so a global brightness/contrast change does not move it), from which
  :mod:`estimator.model.image_check` computes the frame's *distance* from the training views:
  each pixel's difference from the mean training template divided by the spread of that pixel
  in training (floored at ``template_std_floor``), ``distance = sqrt(mean(((t - mean) / spread)**2))``.
  Where the gripper always is, the spread is small, so a view without the gripper is far.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["MIN_TEMPLATE", "MIN_THUMB", "ImageMeasures", "check_image", "check_size", "leave_one_out_distances",
           "measure_image", "robust_range", "thumbnail"]

#: The smallest thumbnail side (px).
MIN_THUMB = 8
#: The smallest template side (px).
MIN_TEMPLATE = 4
_CONTRAST_FLOOR = 1.0  # grey levels: a template's std is floored here before normalizing
_SIGMA_FINE, _SIGMA_COARSE = 1.0, 3.0  # thumbnail px, the texture band (difference of Gaussians)


def check_size(name: str, value: object, minimum: int) -> tuple[int, int]:
    """``value`` as ``(width, height)`` ints >= ``minimum`` px, or ValueError naming ``name``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise ValueError(f"{name} must be (width, height) in px, got {value!r}")
    items = tuple(value)
    if len(items) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, np.integer)) for v in items):
        raise ValueError(f"{name} must be two ints (width, height) in px, got {value!r}")
    w, h = int(items[0]), int(items[1])
    if w < minimum or h < minimum:
        raise ValueError(f"{name} must be at least {minimum}x{minimum} px, got {w}x{h}")
    return w, h


@dataclass(frozen=True)
class ImageMeasures:
    """The statistics of one frame (see the module docstring).

    Attributes:
        brightness: mean grey level of the thumbnail (0-255).
        dark_fraction: fraction (0-1) of thumbnail pixels at or below the dark level.
        saturated_fraction: fraction (0-1) of thumbnail pixels at or above the saturated level.
        texture: mean absolute difference of Gaussians (grey levels).
        template: the normalized layout template, float32 ``(height, width)`` (zero mean, unit std).
    """

    brightness: float
    dark_fraction: float
    saturated_fraction: float
    texture: float
    template: np.ndarray


def check_image(image: object, thumb_size: tuple[int, int], what: str = "image") -> np.ndarray:
    """``image`` as a BGR uint8 (H, W, 3) array at least as large as the thumbnail
    (``thumb_size``: width, height in px), or ValueError naming ``what``."""
    if not isinstance(image, np.ndarray):
        raise ValueError(f"{what} must be a numpy array (BGR uint8, H x W x 3), got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise ValueError(f"{what} must be uint8 (BGR, 0-255), got dtype {image.dtype}")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"{what} must have shape (H, W, 3) (BGR), got {image.shape}")
    h, w = image.shape[:2]
    if w < thumb_size[0] or h < thumb_size[1]:
        raise ValueError(f"{what} is {w}x{h} px, smaller than the {thumb_size[0]}x{thumb_size[1]} px thumbnail")
    return image


def thumbnail(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``image`` shrunk to ``size`` (width, height) px by area averaging.

    Halves with ``INTER_AREA`` while the image is at least twice the target (OpenCV's fast
    path for a factor of 2: 640x480 -> 80x60 in about 0.1 ms instead of 0.25 ms for one direct
    ``INTER_AREA`` resize), then resizes the rest of the way. The result is the mean of each
    block, within one grey level of a direct ``INTER_AREA`` resize.
    """
    w, h = size
    out = image
    while out.shape[1] >= 2 * w and out.shape[0] >= 2 * h:
        out = cv2.resize(out, (out.shape[1] // 2, out.shape[0] // 2), interpolation=cv2.INTER_AREA)
    if out.shape[1] != w or out.shape[0] != h:
        out = cv2.resize(out, (w, h), interpolation=cv2.INTER_AREA)
    return out


def measure_image(image: np.ndarray, thumb_size: tuple[int, int], template_size: tuple[int, int],
                  dark_level: float, saturated_level: float) -> ImageMeasures:
    """The :class:`ImageMeasures` of a BGR uint8 frame already checked with :func:`check_image`;
    the sizes are ``(width, height)`` in px, the levels grey levels (0-255)."""
    thumb = thumbnail(image, thumb_size)
    grey8 = cv2.cvtColor(thumb, cv2.COLOR_BGR2GRAY)
    n = grey8.size
    dark = np.count_nonzero(grey8 <= dark_level) / n
    sat = np.count_nonzero(grey8 >= saturated_level) / n
    grey = grey8.astype(np.float32)
    fine = cv2.GaussianBlur(grey, (0, 0), _SIGMA_FINE)
    coarse = cv2.GaussianBlur(grey, (0, 0), _SIGMA_COARSE)
    texture = float(cv2.norm(fine, coarse, cv2.NORM_L1)) / n
    template = cv2.resize(grey, template_size, interpolation=cv2.INTER_AREA)
    mean, std = cv2.meanStdDev(template)
    template = (template - float(mean[0, 0])) / max(float(std[0, 0]), _CONTRAST_FLOOR)
    return ImageMeasures(float(grey.mean()), float(dark), float(sat), texture, template)


def leave_one_out_distances(templates: np.ndarray, floor: float) -> np.ndarray:
    """Each template's distance from the mean and spread of the *other* templates, shape (n,).

    In-sample distances are biased low (a frame pulls the mean towards itself and widens the
    spread where it is odd), so the training range would understate how far a new frame of
    the same kind lands. Leaving each frame out makes the range that of unseen frames. With a
    single template there is nothing to leave it out of: its distance is 0.
    """
    n = templates.shape[0]
    if n < 2:
        return np.zeros(n)
    s1 = templates.sum(axis=0)
    s2 = np.square(templates).sum(axis=0)
    mean_o = (s1 - templates) / (n - 1)
    var_o = np.maximum((s2 - np.square(templates)) / (n - 1) - np.square(mean_o), 0.0)
    z = (templates - mean_o) / np.maximum(np.sqrt(var_o), floor)
    return np.sqrt(np.mean(z * z, axis=(1, 2)))


def robust_range(values: np.ndarray, percentile: float) -> tuple[float, float]:
    """``(lo, hi)``: the ``percentile`` and ``100 - percentile`` percentiles (%) of ``values``."""
    lo, hi = np.percentile(values, [percentile, 100.0 - percentile])
    return float(lo), float(hi)
