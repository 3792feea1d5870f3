"""The image check's settings (:class:`ImageCheckConfig`): how a frame is measured
(:mod:`estimator.model.image_measures`) and the thresholds :class:`~estimator.model.image_check.ImageChecker`
applies, absolute or derived from the training images' statistics."""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

from estimator.model.image_measures import MIN_TEMPLATE, MIN_THUMB, check_size

__all__ = ["ImageCheckConfig", "check_in"]


def check_in(name: str, value: object, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a float in the interval ``lo..hi`` (open ends as asked), or ValueError naming ``name``."""
    v = check_number(name, value)
    if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ValueError(f"{name} must be in {left}{lo:g}, {hi:g}{right}, got {v:g}")
    return v


@dataclass(frozen=True)
class ImageCheckConfig(ConfigBase):
    """Thresholds and measurement settings of the image check.

    Measurement settings (recorded in :class:`~estimator.model.image_check.ImageStats` by
    :meth:`~estimator.model.image_check.ImageStats.from_images`;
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

    Limits derived from :class:`~estimator.model.image_check.ImageStats` (lo/hi: the ``range_percentile`` and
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
        thumb = check_size(f"{name}.thumb_size", self.thumb_size, MIN_THUMB)
        template = check_size(f"{name}.template_size", self.template_size, MIN_TEMPLATE)
        if template[0] > thumb[0] or template[1] > thumb[1]:
            raise ValueError(f"{name}.template_size {template} must not exceed thumb_size {thumb}")
        object.__setattr__(self, "thumb_size", thumb)
        object.__setattr__(self, "template_size", template)
        dark = check_in(f"{name}.dark_level", self.dark_level, 0.0, 255.0, hi_open=True)
        sat = check_in(f"{name}.saturated_level", self.saturated_level, 0.0, 255.0, lo_open=True)
        if sat <= dark:
            raise ValueError(f"{name}.saturated_level ({sat:g}) must be above dark_level ({dark:g})")
        values = {
            "dark_level": dark,
            "saturated_level": sat,
            "template_std_floor": check_number(f"{name}.template_std_floor", self.template_std_floor, positive=True),
            "max_dark_fraction": check_in(f"{name}.max_dark_fraction", self.max_dark_fraction, 0, 1, lo_open=True),
            "max_saturated_fraction": check_in(
                f"{name}.max_saturated_fraction", self.max_saturated_fraction, 0, 1, lo_open=True
            ),
            "min_texture": check_number(f"{name}.min_texture", self.min_texture, nonneg=True),
            "range_percentile": check_in(f"{name}.range_percentile", self.range_percentile, 0, 50, hi_open=True),
            "fraction_margin": check_in(f"{name}.fraction_margin", self.fraction_margin, 0, 1),
            "brightness_margin": check_in(f"{name}.brightness_margin", self.brightness_margin, 0, 1, hi_open=True),
            "texture_ratio": check_in(f"{name}.texture_ratio", self.texture_ratio, 0, 1),
            "unfamiliar_factor": check_in(
                f"{name}.unfamiliar_factor", self.unfamiliar_factor, 1, math.inf, hi_open=True
            ),
            "min_unfamiliar_distance": check_number(
                f"{name}.min_unfamiliar_distance", self.min_unfamiliar_distance, positive=True
            ),
        }
        for key, v in values.items():
            object.__setattr__(self, key, v)
