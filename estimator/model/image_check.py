"""Flag camera images that VFTS-Net was not trained for, from the image itself.

A network fed a black, blown-out or covered frame, or a view that does not show the gripper,
still outputs a plausible-looking wrench. :class:`ImageChecker` measures a few cheap
statistics on a small thumbnail of each frame (``thumb_size``, 80x60 px by default, made by
area averaging; well under 1 ms per 640x480 frame) and compares them with
the range seen in the training images (:class:`ImageStats`, stored in the checkpoint meta).

The measures (all on the grey thumbnail, grey levels 0-255):

- *brightness*: the mean grey level;
- *dark fraction* / *saturated fraction*: the fraction of thumbnail pixels at or below
  ``dark_level`` / at or above ``saturated_level`` (a thumbnail pixel is the mean of an 8x8
  block of a 640x480 frame, so single hot or dead pixels do not count);
- *texture*: mean ``|G1 - G3|`` (grey levels), the difference of two Gaussian blurs of the
  thumbnail (sigma 1 and 3 thumbnail px): the energy of structure 10-50 frame px across, as
  the gripper's edges. A covered lens or a blank/defocused view has almost none, and sensor
  noise (finer than that band) hardly adds to it;
- *distance*: how far the frame's layout is from the training views. A ``template_size``
  (40x30) grey thumbnail is normalized to zero mean and unit standard deviation (so a global
  brightness/contrast change does not move it) and compared pixel by pixel with the mean
  training template, each pixel's difference divided by the spread of that pixel in training
  (floored at ``template_std_floor``): ``distance = sqrt(mean(((t - mean) / spread)**2))``.
  Where the gripper always is, the spread is small, so a view without the gripper is far.

Reason codes, in the order they are tested: :data:`IMAGE_DARK` (mostly near-black, or much
darker than any training image), :data:`IMAGE_OVEREXPOSED` (mostly saturated, or much
brighter), :data:`IMAGE_COVERED` (no texture: covered lens, blank or defocused view),
:data:`IMAGE_UNFAMILIAR` (far from the training views: camera pointed away, a different scene).

Without statistics (an authors' checkpoint has none) only fixed absolute limits apply, which
no usable view of the gripper comes near: mostly near-black, mostly saturated, no texture.
With statistics, each limit is derived from the robust range (percentiles) of the training
images, widened by a margin that covers the training augmentation's colour jitter, and never
looser than the absolute limit. Nothing is tuned to the current synthetic frames: the limits
move with whatever images the model was trained on.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import cv2
import numpy as np

from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_known_keys, check_number

__all__ = [
    "IMAGE_COVERED",
    "IMAGE_DARK",
    "IMAGE_OVEREXPOSED",
    "IMAGE_UNFAMILIAR",
    "REASONS",
    "ImageCheckConfig",
    "ImageChecker",
    "ImageLimits",
    "ImageMeasures",
    "ImageStats",
    "IMAGE_STATS_MAX_IMAGES",
    "default_check",
    "image_stats_of",
]

#: Mostly near-black, or much darker than any training image (camera off, lens cap in the dark).
IMAGE_DARK = "image_dark"
#: Mostly saturated, or much brighter than any training image (blown out, a lamp in view).
IMAGE_OVEREXPOSED = "image_overexposed"
#: Almost no texture (a finger or cloth on the lens, a blank or badly defocused view).
IMAGE_COVERED = "image_covered"
#: Far from the training views (the camera points away from the gripper, another scene).
IMAGE_UNFAMILIAR = "image_unfamiliar"
#: Every reason code :meth:`ImageChecker.check` returns, in the order they are tested.
REASONS: tuple[str, ...] = (IMAGE_DARK, IMAGE_OVEREXPOSED, IMAGE_COVERED, IMAGE_UNFAMILIAR)

_MIN_THUMB = 8  # px, smallest thumbnail side
_MIN_TEMPLATE = 4  # px, smallest template side
_CONTRAST_FLOOR = 1.0  # grey levels: a template's std is floored here before normalizing
_SIGMA_FINE, _SIGMA_COARSE = 1.0, 3.0  # thumbnail px, the texture band (difference of Gaussians)


def _check_size(name: str, value: object, minimum: int) -> tuple[int, int]:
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


def _check_in(name: str, value: object, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a float in the interval ``lo..hi`` (open ends as asked), or ValueError naming it."""
    v = check_number(name, value)
    if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ValueError(f"{name} must be in {left}{lo:g}, {hi:g}{right}, got {v:g}")
    return v


@dataclass(frozen=True)
class ImageCheckConfig(ConfigBase):
    """Thresholds and measurement settings of the image check.

    Measurement settings (recorded in :class:`ImageStats` by :meth:`ImageStats.from_images`;
    a checker with statistics measures live frames with the recorded values, so that training
    and live frames are measured alike):

    Attributes:
        thumb_size: ``(width, height)`` of the thumbnail every measure is taken on (px, >= 8).
            80x60 keeps the check well under 1 ms per 640x480 frame and averages 8x8 blocks,
            so sensor noise and single dead pixels do not count.
        template_size: ``(width, height)`` of the layout template for the distance (px, >= 4,
            at most ``thumb_size``). 40x30 is coarse enough that a camera mount a few pixels
            off is not "unfamiliar", fine enough that the gripper's place in the image shows.
        dark_level: a thumbnail pixel at or below this grey level (0-255) is near-black.
            20 sits above a webcam's black level plus dark noise, well below a dim view.
        saturated_level: a thumbnail pixel at or above this grey level is saturated (250:
            an 8x8 block that is all but clipped).
        template_std_floor: floor of each template pixel's training spread, in units of the
            frame's own grey-level standard deviation (> 0). 0.2 keeps a clean, static training
            set (a pixel that never changed) from flagging any small lighting change; a whole
            frame off by this much everywhere has distance 1.

    Absolute limits (always applied; alone when there are no statistics), set where no usable
    view of the gripper comes:

    Attributes:
        max_dark_fraction: more than this fraction (0-1] of near-black pixels is
            ``image_dark`` (0.9: a frame nine tenths black shows nothing to read a force from).
        max_saturated_fraction: more than this fraction (0-1] of saturated pixels is
            ``image_overexposed`` (0.5: half the view clipped).
        min_texture: texture (grey levels, mean difference of Gaussians) below this is
            ``image_covered`` (0.5: a uniform frame with sensor noise of sigma 25 grey levels
            scores about 0.4; a view of the gripper scores several grey levels).

    Limits derived from :class:`ImageStats` (lo/hi: the ``range_percentile`` and
    ``100 - range_percentile`` percentiles of the training images):

    Attributes:
        range_percentile: percentile (%) in [0, 50) for the robust training range (0.5: a few
            odd training frames do not widen the range).
        fraction_margin: dark/saturated fraction above ``hi + fraction_margin`` (fraction) is
            flagged, capped at the absolute limit (0.3: nearly a third of the view newly black
            or clipped).
        brightness_margin: fraction in [0, 1): brightness below ``(1 - m) lo`` is
            ``image_dark``, above ``hi + m (255 - hi)`` is ``image_overexposed``. 0.6 puts the
            limits beyond the training colour jitter (brightness factor 0.5-1.5 by default),
            which the model was trained on, with a margin.
        texture_ratio: texture below ``texture_ratio * lo`` is ``image_covered`` (never below
            ``min_texture``). 0.2: brightness and contrast jitter of 0.5 each can lower the
            texture to 0.25 lo in training, this is below that.
        unfamiliar_factor: distance above ``unfamiliar_factor * hi`` is ``image_unfamiliar``
            (>= 1; 2.0: twice the distance that all but the farthest 0.5 % of training frames
            stay within, each measured against the other training frames).
        min_unfamiliar_distance: the distance limit is never below this (> 0; 1.0: a small or
            very uniform training set has a tiny ``hi``, and live frames always differ a bit).
    """

    thumb_size: tuple[int, int] = (80, 60)
    template_size: tuple[int, int] = (40, 30)
    dark_level: float = 20.0
    saturated_level: float = 250.0
    template_std_floor: float = 0.2
    max_dark_fraction: float = 0.9
    max_saturated_fraction: float = 0.5
    min_texture: float = 0.5
    range_percentile: float = 0.5
    fraction_margin: float = 0.3
    brightness_margin: float = 0.6
    texture_ratio: float = 0.2
    unfamiliar_factor: float = 2.0
    min_unfamiliar_distance: float = 1.0

    def __post_init__(self) -> None:
        check_fields(self)
        name = "ImageCheckConfig"
        thumb = _check_size(f"{name}.thumb_size", self.thumb_size, _MIN_THUMB)
        template = _check_size(f"{name}.template_size", self.template_size, _MIN_TEMPLATE)
        if template[0] > thumb[0] or template[1] > thumb[1]:
            raise ValueError(f"{name}.template_size {template} must not exceed thumb_size {thumb}")
        object.__setattr__(self, "thumb_size", thumb)
        object.__setattr__(self, "template_size", template)
        dark = _check_in(f"{name}.dark_level", self.dark_level, 0.0, 255.0, hi_open=True)
        sat = _check_in(f"{name}.saturated_level", self.saturated_level, 0.0, 255.0, lo_open=True)
        if sat <= dark:
            raise ValueError(f"{name}.saturated_level ({sat:g}) must be above dark_level ({dark:g})")
        values = {
            "dark_level": dark,
            "saturated_level": sat,
            "template_std_floor": check_number(f"{name}.template_std_floor", self.template_std_floor, positive=True),
            "max_dark_fraction": _check_in(f"{name}.max_dark_fraction", self.max_dark_fraction, 0, 1, lo_open=True),
            "max_saturated_fraction": _check_in(
                f"{name}.max_saturated_fraction", self.max_saturated_fraction, 0, 1, lo_open=True
            ),
            "min_texture": check_number(f"{name}.min_texture", self.min_texture, nonneg=True),
            "range_percentile": _check_in(f"{name}.range_percentile", self.range_percentile, 0, 50, hi_open=True),
            "fraction_margin": _check_in(f"{name}.fraction_margin", self.fraction_margin, 0, 1),
            "brightness_margin": _check_in(f"{name}.brightness_margin", self.brightness_margin, 0, 1, hi_open=True),
            "texture_ratio": _check_in(f"{name}.texture_ratio", self.texture_ratio, 0, 1),
            "unfamiliar_factor": _check_in(
                f"{name}.unfamiliar_factor", self.unfamiliar_factor, 1, math.inf, hi_open=True
            ),
            "min_unfamiliar_distance": check_number(
                f"{name}.min_unfamiliar_distance", self.min_unfamiliar_distance, positive=True
            ),
        }
        for key, v in values.items():
            object.__setattr__(self, key, v)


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


def _check_image(image: object, thumb_size: tuple[int, int], what: str = "image") -> np.ndarray:
    """``image`` as a BGR uint8 (H, W, 3) array at least as large as the thumbnail, or ValueError."""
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


def _thumbnail(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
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


def _measure(image: np.ndarray, thumb_size: tuple[int, int], template_size: tuple[int, int],
             dark_level: float, saturated_level: float) -> ImageMeasures:
    """The :class:`ImageMeasures` of a checked BGR uint8 frame."""
    thumb = _thumbnail(image, thumb_size)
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


def _leave_one_out_distances(templates: np.ndarray, floor: float) -> np.ndarray:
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


def _range(values: np.ndarray, percentile: float) -> tuple[float, float]:
    lo, hi = np.percentile(values, [percentile, 100.0 - percentile])
    return float(lo), float(hi)


_RANGE_KEYS = ("brightness", "dark_fraction", "saturated_fraction", "texture", "distance")
_ARRAY_KEYS = ("template_mean", "template_spread")


@dataclass
class ImageStats:
    """Statistics of the training images, the reference of :class:`ImageChecker`.

    Build with :meth:`from_images`; store with :meth:`to_dict` (plain lists and floats, e.g.
    in :class:`~estimator.model.checkpoint.CheckpointMeta`'s ``image_stats``).

    Attributes:
        n_images: how many images they were computed from.
        thumb_size, dark_level, saturated_level: the measurement settings used (see
            :class:`ImageCheckConfig`); live frames are measured with the same.
        range_percentile: the percentile (%) of the ranges below.
        brightness, dark_fraction, saturated_fraction, texture, distance: ``(lo, hi)`` robust
            range of each measure over the images (units as in :class:`ImageMeasures`;
            distance dimensionless, each image's distance from the mean and spread of the
            others, so the range is that of frames not in the statistics).
        template_mean: mean normalized template, float ``(h, w)`` (``template_size`` reversed).
        template_spread: per-pixel standard deviation of the templates, floored at
            ``template_std_floor``, same shape (> 0).
    """

    n_images: int
    thumb_size: tuple[int, int]
    dark_level: float
    saturated_level: float
    range_percentile: float
    brightness: tuple[float, float]
    dark_fraction: tuple[float, float]
    saturated_fraction: tuple[float, float]
    texture: tuple[float, float]
    distance: tuple[float, float]
    template_mean: np.ndarray
    template_spread: np.ndarray

    def __post_init__(self) -> None:
        if isinstance(self.n_images, bool) or not isinstance(self.n_images, (int, np.integer)) or self.n_images < 1:
            raise ValueError(f"image stats n_images must be an int >= 1, got {self.n_images!r}")
        self.n_images = int(self.n_images)
        self.thumb_size = _check_size("image stats thumb_size", self.thumb_size, _MIN_THUMB)
        self.dark_level = _check_in("image stats dark_level", self.dark_level, 0, 255, hi_open=True)
        self.saturated_level = _check_in("image stats saturated_level", self.saturated_level, 0, 255, lo_open=True)
        if self.saturated_level <= self.dark_level:
            raise ValueError(
                f"image stats saturated_level ({self.saturated_level:g}) must be above dark_level ({self.dark_level:g})"
            )
        self.range_percentile = _check_in("image stats range_percentile", self.range_percentile, 0, 50, hi_open=True)
        for key in _RANGE_KEYS:
            value = getattr(self, key)
            if isinstance(value, (str, bytes)) or not isinstance(value, Iterable) or len(tuple(value)) != 2:
                raise ValueError(f"image stats {key} must be a (lo, hi) pair, got {value!r}")
            lo, hi = (check_number(f"image stats {key}", v) for v in value)
            if lo > hi:
                raise ValueError(f"image stats {key} range is reversed: lo {lo:g} > hi {hi:g}")
            setattr(self, key, (lo, hi))
        arrays = []
        for key in _ARRAY_KEYS:
            try:
                a = np.array(getattr(self, key), dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"image stats {key} must be a 2-D array of numbers: {exc}") from exc
            if a.ndim != 2 or a.shape[0] < _MIN_TEMPLATE or a.shape[1] < _MIN_TEMPLATE:
                raise ValueError(
                    f"image stats {key} must be a 2-D array of at least {_MIN_TEMPLATE}x{_MIN_TEMPLATE}, "
                    f"got shape {a.shape}"
                )
            if not np.all(np.isfinite(a)):
                raise ValueError(f"image stats {key} holds non-finite values")
            a.setflags(write=False)
            setattr(self, key, a)
            arrays.append(a)
        if arrays[0].shape != arrays[1].shape:
            raise ValueError(
                f"image stats template_mean {arrays[0].shape} and template_spread {arrays[1].shape} differ in shape"
            )
        if not np.all(arrays[1] > 0):
            raise ValueError("image stats template_spread must be > 0 everywhere")
        th, tw = arrays[0].shape
        if tw > self.thumb_size[0] or th > self.thumb_size[1]:
            raise ValueError(f"image stats template ({tw}x{th}) is larger than its thumbnail {self.thumb_size}")

    @property
    def template_size(self) -> tuple[int, int]:
        """``(width, height)`` of the layout template (px)."""
        h, w = self.template_mean.shape
        return int(w), int(h)

    @classmethod
    def from_images(cls, images: Iterable[np.ndarray], config: ImageCheckConfig = ImageCheckConfig()) -> "ImageStats":
        """Statistics of ``images`` (BGR uint8 (H, W, 3) arrays, e.g. training frames before preprocessing).

        A few hundred frames spread over the training sessions are plenty; the cost is about
        0.2 ms per 640x480 frame plus reading it. Include every kind of view the model was
        trained on (e.g. mirrored frames when training flipped images), since anything outside
        these statistics' range is flagged.

        Raises:
            ValueError: ``images`` is empty, or an image is not BGR uint8 of shape (H, W, 3) at
                least ``config.thumb_size`` large (the message names its index).
        """
        if not isinstance(config, ImageCheckConfig):
            raise ValueError(f"config must be an ImageCheckConfig, got {type(config).__name__}")
        c = config
        rows = []
        for i, image in enumerate(images):
            _check_image(image, c.thumb_size, f"image {i}")
            rows.append(_measure(image, c.thumb_size, c.template_size, c.dark_level, c.saturated_level))
        if not rows:
            raise ValueError("ImageStats.from_images needs at least one image, got none")
        templates = np.stack([m.template for m in rows]).astype(np.float64)
        mean = templates.mean(axis=0)
        spread = np.maximum(templates.std(axis=0), config.template_std_floor)
        distance = _leave_one_out_distances(templates, config.template_std_floor)
        p = config.range_percentile

        def column(key: str) -> tuple[float, float]:
            return _range(np.array([getattr(m, key) for m in rows]), p)

        return cls(
            n_images=len(rows),
            thumb_size=config.thumb_size,
            dark_level=config.dark_level,
            saturated_level=config.saturated_level,
            range_percentile=p,
            brightness=column("brightness"),
            dark_fraction=column("dark_fraction"),
            saturated_fraction=column("saturated_fraction"),
            texture=column("texture"),
            distance=_range(distance, p),
            template_mean=mean,
            template_spread=spread,
        )

    def to_dict(self) -> dict[str, object]:
        """Plain ints, floats and lists only (safe for JSON and ``torch.load(weights_only=True)``)."""
        d: dict[str, object] = {
            "n_images": self.n_images,
            "thumb_size": list(self.thumb_size),
            "dark_level": self.dark_level,
            "saturated_level": self.saturated_level,
            "range_percentile": self.range_percentile,
        }
        for key in _RANGE_KEYS:
            d[key] = [float(v) for v in getattr(self, key)]
        for key in _ARRAY_KEYS:
            d[key] = np.asarray(getattr(self, key), dtype=np.float64).tolist()
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> "ImageStats":
        """Inverse of :meth:`to_dict`; an unknown or missing key raises ValueError naming it."""
        if not isinstance(data, Mapping):
            raise ValueError(f"image stats must be a mapping, got {type(data).__name__}")
        known = [f.name for f in fields(cls)]
        check_known_keys("image stats", data, known)
        missing = [k for k in known if k not in data]
        if missing:
            raise ValueError(f"image stats lack keys: {missing}")
        return cls(**{k: data[k] for k in known})  # type: ignore[arg-type]

    def check(self, image: np.ndarray, config: ImageCheckConfig = ImageCheckConfig()) -> str | None:
        """A reason code for ``image`` (see :data:`REASONS`) or None when it looks like training.

        A convenience for one-off calls; keep an :class:`ImageChecker` for a stream of frames.
        """
        return ImageChecker(self, config).check(image)


@dataclass(frozen=True)
class ImageLimits:
    """The limits a checker applies (units as in :class:`ImageMeasures`; None: not checked).

    Attributes:
        max_dark_fraction, max_saturated_fraction: fractions (0-1) above which a frame is
            ``image_dark`` / ``image_overexposed``.
        min_texture: texture (grey levels) below which it is ``image_covered``.
        min_brightness, max_brightness: mean grey levels outside which it is ``image_dark`` /
            ``image_overexposed`` (statistics only).
        max_distance: distance above which it is ``image_unfamiliar`` (statistics only).
    """

    max_dark_fraction: float
    max_saturated_fraction: float
    min_texture: float
    min_brightness: float | None = None
    max_brightness: float | None = None
    max_distance: float | None = None


class ImageChecker:
    """Flags frames unlike the training images (or, without statistics, plainly unusable ones).

    Args:
        stats: the training images' statistics (``ImageStats.from_dict(meta.image_stats)``),
            or None for the absolute limits alone.
        config: the thresholds. With ``stats``, the measurement settings (thumbnail and
            template sizes, dark and saturated levels) are the ones recorded in ``stats``.

    Attributes:
        limits: the :class:`ImageLimits` in force (log them next to a flag to see why).

    It holds no state that changes, so one checker can serve several threads.
    """

    def __init__(self, stats: ImageStats | None = None, config: ImageCheckConfig = ImageCheckConfig()) -> None:
        if stats is not None and not isinstance(stats, ImageStats):
            raise ValueError(f"stats must be ImageStats or None, got {type(stats).__name__}")
        if not isinstance(config, ImageCheckConfig):
            raise ValueError(f"config must be an ImageCheckConfig, got {type(config).__name__}")
        self.stats = stats
        self.config = config
        c = config
        if stats is None:
            self._settings = (c.thumb_size, c.template_size, c.dark_level, c.saturated_level)
            self.limits = ImageLimits(c.max_dark_fraction, c.max_saturated_fraction, c.min_texture)
            return
        self._settings = (stats.thumb_size, stats.template_size, stats.dark_level, stats.saturated_level)
        b_lo, b_hi = stats.brightness
        m = c.brightness_margin
        self.limits = ImageLimits(
            max_dark_fraction=min(c.max_dark_fraction, stats.dark_fraction[1] + c.fraction_margin),
            max_saturated_fraction=min(c.max_saturated_fraction, stats.saturated_fraction[1] + c.fraction_margin),
            min_texture=max(c.min_texture, c.texture_ratio * stats.texture[0]),
            min_brightness=(1.0 - m) * b_lo,
            max_brightness=b_hi + m * (255.0 - b_hi),
            max_distance=max(c.min_unfamiliar_distance, c.unfamiliar_factor * stats.distance[1]),
        )

    def measure(self, image: np.ndarray) -> tuple[ImageMeasures, float | None]:
        """``(measures, distance)`` of a BGR uint8 (H, W, 3) frame; distance is None without stats.

        Raises:
            ValueError: ``image`` is not BGR uint8 of shape (H, W, 3) at least the thumbnail's size.
        """
        thumb, template, dark, sat = self._settings
        m = _measure(_check_image(image, thumb), thumb, template, dark, sat)
        if self.stats is None:
            return m, None
        z = (m.template - self.stats.template_mean) / self.stats.template_spread
        return m, float(np.sqrt(np.mean(z * z)))

    def check(self, image: np.ndarray) -> str | None:
        """A reason code (:data:`REASONS`) for a BGR uint8 (H, W, 3) frame, or None when usable.

        Tested in this order, the first that fails is returned: dark fraction (``image_dark``),
        saturated fraction (``image_overexposed``), texture (``image_covered``), brightness
        below / above the training range (``image_dark`` / ``image_overexposed``), distance
        (``image_unfamiliar``). So a dim frame without texture (a finger on the lens) is
        ``image_covered``, a mostly black one ``image_dark``.

        Raises:
            ValueError: ``image`` is not BGR uint8 of shape (H, W, 3) at least the thumbnail's size.
        """
        m, distance = self.measure(image)
        lim = self.limits
        if m.dark_fraction > lim.max_dark_fraction:
            return IMAGE_DARK
        if m.saturated_fraction > lim.max_saturated_fraction:
            return IMAGE_OVEREXPOSED
        if m.texture < lim.min_texture:
            return IMAGE_COVERED
        if lim.min_brightness is not None and m.brightness < lim.min_brightness:
            return IMAGE_DARK
        if lim.max_brightness is not None and m.brightness > lim.max_brightness:
            return IMAGE_OVEREXPOSED
        if lim.max_distance is not None and distance is not None and distance > lim.max_distance:
            return IMAGE_UNFAMILIAR
        return None


def default_check(image: np.ndarray, config: ImageCheckConfig = ImageCheckConfig()) -> str | None:
    """The absolute check alone (no training statistics): ``image_dark``, ``image_overexposed``,
    ``image_covered`` or None, for a BGR uint8 (H, W, 3) frame. Raises ValueError on a bad image."""
    return ImageChecker(None, config).check(image)


#: At most this many training frames are read for the image-check statistics (a few hundred
#: spread over the sessions are plenty; reading them takes well under a second per hundred).
IMAGE_STATS_MAX_IMAGES = 256


def image_stats_of(samples: Sequence[Any], seed: int, hflip: bool = False,
                   max_images: int = IMAGE_STATS_MAX_IMAGES) -> tuple[dict[str, Any] | None, int]:
    """Image-check statistics (:meth:`~estimator.model.image_check.ImageStats.to_dict`) of the raw
    camera frames of a seeded sample of ``samples``, and how many frames were read.

    At most ``max_images`` samples are drawn without replacement with their own generator
    (``numpy.random.default_rng(seed)``; the global RNGs are untouched, so training is not
    changed). Frames are read as the dataset reads them (``cv2.imread``, BGR uint8), before
    any preprocessing or augmentation; with ``hflip`` each frame's mirror image is added too,
    since the model is trained on flipped frames. Unreadable or too small frames are skipped;
    ``(None, 0)`` when none is readable.
    """
    if not samples or max_images < 1:
        return None, 0
    rng = np.random.default_rng(int(seed))
    picked = rng.choice(len(samples), size=min(len(samples), int(max_images)), replace=False)
    thumb_w, thumb_h = ImageCheckConfig().thumb_size
    images: list[np.ndarray] = []
    n_read = 0
    for i in np.sort(picked):
        image = cv2.imread(str(samples[int(i)].image_path), cv2.IMREAD_COLOR)
        if image is None or image.ndim != 3 or image.shape[1] < thumb_w or image.shape[0] < thumb_h:
            continue
        n_read += 1
        images.append(image)
        if hflip:
            images.append(cv2.flip(image, 1))
    if not images:
        return None, 0
    return ImageStats.from_images(images).to_dict(), n_read
