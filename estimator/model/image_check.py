"""Flag camera images that VFTS-Net was not trained for, from the image itself.

A network fed a black, blown-out or covered frame, or a view that does not show the gripper,
still outputs a plausible-looking wrench. :class:`ImageChecker` measures a few cheap
statistics on a small thumbnail of each frame (:mod:`estimator.model.image_measures`:
brightness, dark and saturated fractions, texture, and the layout template whose *distance*
from the training views is taken here) and compares them with the range seen in the training
images (:class:`ImageStats`, stored in the checkpoint meta), with the thresholds of
:class:`~estimator.model.image_check_config.ImageCheckConfig`.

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

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import cv2
import numpy as np

from robot_io.util.validation import check_known_keys, check_number

from estimator.model.image_check_config import ImageCheckConfig, check_in
from estimator.model.image_measures import (MIN_TEMPLATE, MIN_THUMB, ImageMeasures, check_image, check_size,
                                            leave_one_out_distances, measure_image, robust_range)

__all__ = [
    "IMAGE_COVERED",
    "IMAGE_DARK",
    "IMAGE_OVEREXPOSED",
    "IMAGE_UNFAMILIAR",
    "REASONS",
    "ImageChecker",
    "ImageLimits",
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
        self.thumb_size = check_size("image stats thumb_size", self.thumb_size, MIN_THUMB)
        self.dark_level = check_in("image stats dark_level", self.dark_level, 0, 255, hi_open=True)
        self.saturated_level = check_in("image stats saturated_level", self.saturated_level, 0, 255, lo_open=True)
        if self.saturated_level <= self.dark_level:
            raise ValueError(
                f"image stats saturated_level ({self.saturated_level:g}) must be above dark_level ({self.dark_level:g})"
            )
        self.range_percentile = check_in("image stats range_percentile", self.range_percentile, 0, 50, hi_open=True)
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
            if a.ndim != 2 or a.shape[0] < MIN_TEMPLATE or a.shape[1] < MIN_TEMPLATE:
                raise ValueError(
                    f"image stats {key} must be a 2-D array of at least {MIN_TEMPLATE}x{MIN_TEMPLATE}, "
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
            check_image(image, c.thumb_size, f"image {i}")
            rows.append(measure_image(image, c.thumb_size, c.template_size, c.dark_level, c.saturated_level))
        if not rows:
            raise ValueError("ImageStats.from_images needs at least one image, got none")
        templates = np.stack([m.template for m in rows]).astype(np.float64)
        mean = templates.mean(axis=0)
        spread = np.maximum(templates.std(axis=0), config.template_std_floor)
        distance = leave_one_out_distances(templates, config.template_std_floor)
        p = config.range_percentile

        def column(key: str) -> tuple[float, float]:
            return robust_range(np.array([getattr(m, key) for m in rows]), p)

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
            distance=robust_range(distance, p),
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
        m = measure_image(check_image(image, thumb), thumb, template, dark, sat)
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
