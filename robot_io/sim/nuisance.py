"""The simulated camera's nuisance: what varies between and within sessions besides the wrench.

Nuisance (``SimCameraConfig.nuisance``; deterministic from ``seed`` and ``frame_index``, and
slowly varying over frames as in a real session, periods of several seconds at the camera
rate): light level (about +-15 % between sessions, +-6 % within one), light direction (a
brightness ramp of 1.5-4.5 % across the view whose direction turns), a colour cast (a few % per
channel), a fold of a held cloth or blanket over part of one finger from its outer side (5-20 %
of its length, never the pad; a held ``"rigid"`` block sits between the pads and covers no
finger; :func:`robot_io.sim.camera.render_gripper_image` draws it), and sensor noise (0 to
:data:`NOISE_MAX` grey levels). Without nuisance the frame is noise-free and evenly lit. The
nuisance is kept modest so that the image check's statistics (:mod:`estimator.model.image_check`)
taken over a few sessions cover unseen ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from ..specs import CAMERA_RATE_HZ

__all__ = ["NOISE_MAX", "Nuisance", "add_sensor_noise", "apply_lighting", "nuisance_at"]

#: The sensor noise's amplitude (grey levels, added).
NOISE_MAX = 12
#: How much larger than the image the noise bank is (px); frames use shifted windows of it.
NOISE_PAD = 64


@lru_cache(maxsize=8)
def _noise_bank(seed: int, width: int, height: int) -> np.ndarray:
    """Seeded noise (uint8 in [0, NOISE_MAX], read-only), larger than the image by NOISE_PAD."""
    rng = np.random.default_rng(seed)
    bank = rng.integers(0, NOISE_MAX + 1, size=(height + NOISE_PAD, width + NOISE_PAD, 3), dtype=np.uint8)
    bank.setflags(write=False)
    return bank


def _noise_offset(frame_index: int) -> tuple[int, int]:
    """Window offset (row, col) into the noise bank for a frame; consecutive frames differ."""
    k = frame_index % (NOISE_PAD * NOISE_PAD)
    return (k * 37 + k // NOISE_PAD * 11) % NOISE_PAD, (k * 23 + 5) % NOISE_PAD


def add_sensor_noise(img: np.ndarray, seed: int, frame_index: int) -> np.ndarray:
    """``img`` (BGR uint8) plus the session ``seed``'s sensor noise for frame ``frame_index``
    (0 to :data:`NOISE_MAX` grey levels, saturated at 255)."""
    height, width = img.shape[:2]
    oy, ox = _noise_offset(frame_index)
    noise = _noise_bank(seed, width, height)[oy : oy + height, ox : ox + width]
    return cv2.add(img, np.ascontiguousarray(noise))


@lru_cache(maxsize=64)
def _session_params(seed: int) -> tuple[np.ndarray, ...]:
    """Per-session nuisance constants: (level, cast[3], angle, side, periods[5], phases[5])."""
    rng = np.random.default_rng([seed, 0x5EED])
    level = np.array([rng.uniform(0.87, 1.08)])
    cast = rng.uniform(0.95, 1.05, 3)
    angle = np.array([rng.uniform(0.0, 2 * math.pi)])
    side = np.array([float(rng.integers(0, 2))])
    periods = rng.uniform(6.0, 20.0, 5)  # s
    phases = rng.uniform(0.0, 2 * math.pi, 5)
    return level, cast, angle, side, periods, phases


@dataclass(frozen=True)
class Nuisance:
    """One frame's nuisance: light level, colour cast (per channel), light direction (rad) and
    ramp, the share of a finger a held fabric's fold covers and which finger."""

    level: float
    cast: tuple[float, float, float]
    angle: float
    ramp: float
    occlusion: float  # fraction of the finger length covered by a fold of the held object
    side: int  # which finger the fold covers (0 left, 1 right)


def nuisance_at(seed: int, frame_index: int) -> Nuisance:
    """The nuisance of frame ``frame_index`` of the session ``seed``: the session's constants
    (:func:`_session_params`) drifting slowly with the frame's time at the camera rate."""
    level, cast, angle, side, periods, phases = _session_params(seed)
    t = frame_index / CAMERA_RATE_HZ
    s = np.sin(2 * math.pi * t / periods + phases)
    lvl = float(level[0] * (1.0 + 0.06 * s[0]))
    c = tuple(float(cast[i] * (1.0 + 0.02 * math.sin(2 * math.pi * t / periods[1] + phases[1] + 2.1 * i)))
              for i in range(3))
    return Nuisance(lvl, c, float(angle[0] + 0.6 * s[2]), float(0.03 + 0.015 * s[3]), float(0.13 + 0.08 * s[4]),
                    int(side[0]))


def apply_lighting(img: np.ndarray, n: Nuisance) -> np.ndarray:
    """Light level, direction (a planar ramp) and colour cast, as one gain map (exact for a plane)."""
    h, w = img.shape[:2]
    gx, gy = 5, 4
    xs = np.linspace(-1.0, 1.0, gx, dtype=np.float32)[None, :]
    ys = np.linspace(-1.0, 1.0, gy, dtype=np.float32)[:, None]
    plane = n.level * (1.0 + n.ramp * (math.cos(n.angle) * xs + math.sin(n.angle) * ys))
    small = plane[..., None] * np.asarray(n.cast, np.float32)[None, None, :]
    # Corner-aligned bilinear: map the grid's corners onto the image's corner pixel centres.
    m = np.array([[(gx - 1) / max(w - 1, 1), 0, 0], [0, (gy - 1) / max(h - 1, 1), 0]], np.float64)
    gain = cv2.warpAffine(small.astype(np.float32), m, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                          borderMode=cv2.BORDER_REPLICATE)
    return cv2.multiply(img, gain, dtype=cv2.CV_8U)
