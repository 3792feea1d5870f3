"""A synthetic eye-in-hand image of the soft gripper, for running camera pipelines in simulation.

:func:`render_gripper_image` draws, with a few OpenCV calls, a *schematic* view of what the
Stretch's fisheye camera above the gripper sees: a vignetted background with mild noise, the
gripper housing at the bottom, and two soft fingers whose tips move with the wrench, as the
flexures of the real gripper bend under load. It is a stand-in so that the image -> estimator ->
controller pipeline can run end to end without a robot; it is not a photorealistic rendering
and a network trained on real frames will not read meaningful forces from it.

How the wrench shows (sensor frame, the authors' image convention: image right = -Fy,
image down = +Fx):

- Fx, Fy move both fingertips by ``FORCE_GAIN_PX_PER_N`` px/N at 640 px width (10 N -> 30 px),
  the middle of each finger by half that (a bent flexure);
- Tz turns the pair of fingertips about their midpoint by ``TWIST_GAIN_RAD_PER_NM`` rad/(N·m),
  positive Tz counter-clockwise as seen in the image;
- Fz slightly changes the apparent size of the fingertips (a push along the camera axis);
- Tx and Ty are not drawn.

Displacements are clipped (``MAX_TIP_SHIFT`` of the image height, ``MAX_TWIST_RAD``) so that
the fingers stay in view under large loads.
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from .wrench import as_wrench

__all__ = [
    "render_gripper_image",
    "HOLDING_KINDS",
    "FORCE_GAIN_PX_PER_N",
    "TWIST_GAIN_RAD_PER_NM",
    "APERTURE_PX_PER_M",
]

#: Things the gripper can be drawn holding (besides None).
HOLDING_KINDS: tuple[str, ...] = ("cloth", "blanket")

#: Fingertip displacement per newton of Fx or Fy (px/N at a 640 px wide image).
FORCE_GAIN_PX_PER_N = 3.0
#: Twist of the fingertip pair per N·m of Tz (rad/(N·m)).
TWIST_GAIN_RAD_PER_NM = 0.8
#: Fingertip gap in pixels per metre of aperture (px/m at a 640 px wide image).
APERTURE_PX_PER_M = 1400.0
#: Largest fingertip shift, as a fraction of the image height.
MAX_TIP_SHIFT = 0.2
#: Largest twist of the fingertip pair (rad).
MAX_TWIST_RAD = 0.6

_NOISE_PAD = 64  # the noise bank is this much larger than the image; frames use shifted windows
_NOISE_MAX = 12  # noise amplitude (grey levels, added)
_MIN_SIZE = 32

_FINGER_BGR = (38, 36, 40)
_FINGER_EDGE_BGR = (70, 70, 76)
_PAD_BGR = (60, 62, 150)  # reddish silicone fingertip pads
_HOUSING_BGR = (30, 30, 32)
_HOLDING_BGR = {"cloth": (190, 120, 40), "blanket": (120, 170, 200)}


def _check_size(name: str, value: object) -> int:
    """Return an image dimension (px) as int, or raise ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an int number of pixels, got {value!r}")
    if value < _MIN_SIZE:
        raise ValueError(f"{name} must be >= {_MIN_SIZE} px, got {value}")
    return int(value)


def _check_int(name: str, value: object) -> int:
    """Return ``value`` as int, or raise ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an int, got {value!r}")
    return int(value)


@lru_cache(maxsize=8)
def _background(width: int, height: int) -> np.ndarray:
    """The noise-free background (BGR uint8, read-only): a vertical gradient with a fisheye vignette."""
    y = np.linspace(0.0, 1.0, height, dtype=np.float32)[:, None]
    x = np.linspace(-1.0, 1.0, width, dtype=np.float32)[None, :]
    r2 = x * x * (width / height) ** 2 / 1.8 + ((y - 0.5) * 2.0) ** 2 / 1.8
    vignette = np.clip(1.0 - 0.45 * r2, 0.35, 1.0)
    base = np.empty((height, width, 3), dtype=np.float32)
    # A pale bed sheet, a bit warmer towards the bottom of the image.
    base[..., 0] = (175.0 - 20.0 * y) * vignette
    base[..., 1] = (180.0 - 10.0 * y) * vignette
    base[..., 2] = (185.0 + 5.0 * y) * vignette
    out = np.clip(base, 0, 255 - _NOISE_MAX).astype(np.uint8)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=8)
def _noise_bank(seed: int, width: int, height: int) -> np.ndarray:
    """Seeded noise (uint8 in [0, _NOISE_MAX], read-only), larger than the image by _NOISE_PAD."""
    rng = np.random.default_rng(seed)
    bank = rng.integers(0, _NOISE_MAX + 1, size=(height + _NOISE_PAD, width + _NOISE_PAD, 3), dtype=np.uint8)
    bank.setflags(write=False)
    return bank


def _noise_offset(frame_index: int) -> tuple[int, int]:
    """Window offset (row, col) into the noise bank for a frame; consecutive frames differ."""
    k = frame_index % (_NOISE_PAD * _NOISE_PAD)
    return (k * 37 + k // _NOISE_PAD * 11) % _NOISE_PAD, (k * 23 + 5) % _NOISE_PAD


def _finger_centreline(base: np.ndarray, tip: np.ndarray, shift: np.ndarray, n: int = 7) -> np.ndarray:
    """Points (px) of a bent finger from ``base`` to ``tip``; the middle moves by half ``shift``.

    A quadratic Bezier whose control point is the unloaded midpoint moved by ``shift / 2`` and
    whose end is ``tip`` (already shifted): a flexure clamped at the base and loaded at the tip.
    """
    s = np.linspace(0.0, 1.0, n)[:, None]
    rest_tip = tip - shift
    ctrl = 0.5 * (base + rest_tip) + 0.5 * shift
    return (1 - s) ** 2 * base + 2 * (1 - s) * s * ctrl + s**2 * tip


def render_gripper_image(
    wrench_sensor: np.ndarray,
    aperture_m: float,
    *,
    width: int = 640,
    height: int = 480,
    holding: str | None = None,
    seed: int = 0,
    frame_index: int = 0,
) -> np.ndarray:
    """Draw a schematic eye-in-hand image of the soft gripper under a given wrench.

    A stand-in so that camera pipelines run end to end in simulation, not a photorealistic
    rendering (see the module docstring for how each wrench component shows). The same
    arguments always give the same image.

    Args:
        wrench_sensor: ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m) in the sensor frame, the force the
            world applies to the gripper. Fx moves the fingertips down the image, Fy to the left
            (image right = -Fy), Tz twists them.
        aperture_m: fingertip gap (m), >= 0; drawn at ``APERTURE_PX_PER_M`` px/m (640 px width).
        width: image width (px), >= 32.
        height: image height (px), >= 32.
        holding: None, ``"cloth"`` or ``"blanket"``: draws a coloured blob between the fingertips.
        seed: seed of the background noise (int).
        frame_index: frame number (int); it moves the background noise from frame to frame.

    Returns:
        A fresh BGR uint8 image of shape (height, width, 3).

    Raises:
        InvalidWrenchError: ``wrench_sensor`` is not 6 finite numbers (a ValueError).
        ValueError: any other argument is out of range or of the wrong type.
    """
    w = as_wrench(wrench_sensor, "wrench_sensor")
    if isinstance(aperture_m, bool) or not isinstance(aperture_m, (int, float, np.integer, np.floating)):
        raise ValueError(f"aperture_m must be a number in m, got {aperture_m!r}")
    aperture = float(aperture_m)
    if not math.isfinite(aperture) or aperture < 0.0:
        raise ValueError(f"aperture_m must be a finite gap >= 0 m, got {aperture}")
    width = _check_size("width", width)
    height = _check_size("height", height)
    if holding is not None and holding not in HOLDING_KINDS:
        raise ValueError(f"holding must be None or one of {', '.join(HOLDING_KINDS)}, got {holding!r}")
    seed = _check_int("seed", seed)
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    frame_index = _check_int("frame_index", frame_index)

    # Background: gradient + a window of the seeded noise bank that moves with frame_index.
    oy, ox = _noise_offset(frame_index)
    noise = _noise_bank(seed, width, height)[oy : oy + height, ox : ox + width]
    img = cv2.add(_background(width, height), np.ascontiguousarray(noise))

    sx = width / 640.0
    sy = height / 480.0
    scale = min(sx, sy)
    cx = 0.467 * width  # the released model's crop is centred ~21 px left of the image centre
    fx, fy, fz, _, _, tz = w

    # Fingertip displacement (px): image right = -Fy, image down = +Fx; clipped to stay in view.
    max_shift = MAX_TIP_SHIFT * height
    gain = FORCE_GAIN_PX_PER_N * scale
    shift = np.array([np.clip(-gain * fy, -max_shift, max_shift), np.clip(gain * fx, -max_shift, max_shift)])
    twist = float(np.clip(TWIST_GAIN_RAD_PER_NM * tz, -MAX_TWIST_RAD, MAX_TWIST_RAD))

    half_gap = 0.5 * min(APERTURE_PX_PER_M * aperture * sx, 0.8 * width)
    tip_y = 0.56 * height
    base_y = 0.90 * height
    base_half = 0.07 * width
    mid = np.array([cx, tip_y]) + shift
    c, s = math.cos(twist), math.sin(twist)
    # Image y points down, so a counter-clockwise turn on screen is (x, y) -> (x c + y s, -x s + y c).
    offsets = [np.array([-half_gap, 0.0]), np.array([half_gap, 0.0])]
    tips = [mid + np.array([o[0] * c + o[1] * s, -o[0] * s + o[1] * c]) for o in offsets]
    bases = [np.array([cx - base_half, base_y]), np.array([cx + base_half, base_y])]

    # Gripper housing: a dark rounded body entering from the bottom edge.
    cv2.ellipse(
        img,
        (int(round(cx)), int(round(1.02 * height))),
        (int(round(0.17 * width)), int(round(0.17 * height))),
        0.0,
        180.0,
        360.0,
        _HOUSING_BGR,
        -1,
        cv2.LINE_AA,
    )

    finger_w = max(3, int(round(26 * scale)))
    pad_r = max(2, int(round(15 * scale * float(np.clip(1.0 + 0.01 * fz, 0.8, 1.2)))))

    if holding is not None:
        centre = 0.5 * (tips[0] + tips[1]) + np.array([0.0, -0.02 * height])
        if holding == "cloth":
            axes = (max(4, int(round(half_gap + 20 * scale))), max(3, int(round(28 * scale))))
        else:
            axes = (max(6, int(round(half_gap + 70 * scale))), max(4, int(round(60 * scale))))
        angle = -math.degrees(twist)
        cv2.ellipse(
            img,
            (int(round(centre[0])), int(round(centre[1]))),
            axes,
            angle,
            0.0,
            360.0,
            _HOLDING_BGR[holding],
            -1,
            cv2.LINE_AA,
        )

    for base, tip in zip(bases, tips):
        line = np.round(_finger_centreline(base, tip, shift)).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [line], False, _FINGER_EDGE_BGR, finger_w + max(2, int(round(4 * scale))), cv2.LINE_AA)
        cv2.polylines(img, [line], False, _FINGER_BGR, finger_w, cv2.LINE_AA)
        cv2.circle(img, (int(round(tip[0])), int(round(tip[1]))), pad_r, _PAD_BGR, -1, cv2.LINE_AA)

    if holding == "cloth":
        # The cloth is pinched between the pads: draw its middle over the fingers.
        centre = 0.5 * (tips[0] + tips[1])
        cv2.ellipse(
            img,
            (int(round(centre[0])), int(round(centre[1]))),
            (max(3, int(round(max(half_gap - pad_r, 4)))), max(2, int(round(10 * scale)))),
            -math.degrees(twist),
            0.0,
            360.0,
            _HOLDING_BGR["cloth"],
            -1,
            cv2.LINE_AA,
        )
    return img
