"""The simulated camera's backgrounds: procedural textures of the rooms the gripper works in.

Environments (:data:`ENVIRONMENTS`): procedural textures, generated deterministically once per
(environment, size, variant) and cached: ``"bed_sheets"`` (pale sheet with soft folds),
``"kitchen"`` (white tiles and grout), ``"floor"`` (wooden planks), ``"plaid_blanket"``
(crossing woven bands), ``"carpet"`` (grainy loop pile with flecks), ``"hospital"`` (speckled
linoleum tiles), ``"living_room"`` (a patterned rug). ``SimCameraConfig.variant`` draws another
room of the same kind: its own folds and grain, the pattern scaled by 0.7-1.4 and turned by up
to 30 deg, the colours turned in hue by up to 120 deg and their saturation scaled by 0.6-1.5,
the pattern's contrast about its mean colour scaled by 0.6-1.8. Every background is vignetted
as the fisheye lens darkens its corners, and leaves :data:`~robot_io.sim.nuisance.NOISE_MAX`
grey levels of headroom for the sensor noise added on top.
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from .nuisance import NOISE_MAX

__all__ = ["ALL_ENVIRONMENTS", "ENVIRONMENTS", "RANDOMIZED_ENVIRONMENTS", "background"]

#: Named procedural backgrounds.
ENVIRONMENTS: tuple[str, ...] = ("bed_sheets", "kitchen", "floor", "plaid_blanket", "carpet", "hospital",
                                  "living_room")
#: Backgrounds for domain randomization, not rooms: ``"patterned"`` draws, per variant, bold
#: stripes (any angle), dots or blotches in two random colours at a random scale. Not in
#: :data:`ENVIRONMENTS` (the rooms a default dataset trains and tests on); name it to train on it.
RANDOMIZED_ENVIRONMENTS: tuple[str, ...] = ("patterned",)
#: Every background :class:`~robot_io.sim.camera.SimCameraConfig` accepts.
ALL_ENVIRONMENTS: tuple[str, ...] = ENVIRONMENTS + RANDOMIZED_ENVIRONMENTS


def _smooth_noise(rng: np.random.Generator, width: int, height: int, cells: tuple[int, int]) -> np.ndarray:
    """Smooth random field in about [-1, 1] (float32, height x width) with ``cells`` (nx, ny) bumps."""
    small = rng.standard_normal((cells[1] + 1, cells[0] + 1)).astype(np.float32)
    return np.clip(cv2.resize(small, (width, height), interpolation=cv2.INTER_CUBIC) / 2.0, -1.0, 1.0)


@lru_cache(maxsize=24)
def background(environment: str, width: int, height: int, variant: int = 0) -> np.ndarray:
    """The noise-free background of an environment (BGR uint8, read-only), with a fisheye vignette.

    ``variant`` 0 is the environment's canonical look; any other value draws another instance of
    it: its own folds, tiles and grain, the pattern scaled by 0.7-1.4 and turned by up to 30 deg,
    its colours turned in hue by up to 120 deg and their saturation scaled by 0.6-1.5, and its
    contrast about the mean colour scaled by 0.6-1.8 (log-uniform), as sheets, floors and rugs
    differ between rooms. Sizes in px; the caller checks them (at least 32).

    Raises:
        ValueError: ``environment`` is not one of :data:`ALL_ENVIRONMENTS`.
    """
    if environment not in ALL_ENVIRONMENTS:
        raise ValueError(f"environment must be one of {', '.join(ALL_ENVIRONMENTS)}, got {environment!r}")
    seed = [ALL_ENVIRONMENTS.index(environment), 2024] + ([variant] if variant else [])
    rng = np.random.default_rng(seed)
    y = np.linspace(0.0, 1.0, height, dtype=np.float32)[:, None]
    x = np.linspace(-1.0, 1.0, width, dtype=np.float32)[None, :]
    u = np.arange(width, dtype=np.float32)[None, :] * (640.0 / width)
    v = np.arange(height, dtype=np.float32)[:, None] * (480.0 / height)
    if variant:
        k = float(rng.uniform(0.7, 1.4))
        a = math.radians(float(rng.uniform(-30.0, 30.0)))
        u, v = (k * (math.cos(a) * u - math.sin(a) * v) + 1000.0, k * (math.sin(a) * u + math.cos(a) * v) + 1000.0)
    xs = np.broadcast_to(u, (height, width)).astype(np.float32)
    ys = np.broadcast_to(v, (height, width)).astype(np.float32)
    base = np.empty((height, width, 3), dtype=np.float32)
    if environment == "bed_sheets":
        # A pale sheet, a bit warmer towards the bottom, with soft folds.
        folds = _smooth_noise(rng, width, height, (5, 4))
        strength = 0.5 + 0.5 * _smooth_noise(rng, width, height, (3, 2))
        wrinkle = np.sin((xs * 0.8 + ys * 0.6) / 23.0 + 3.0 * folds) * strength
        shade = 1.0 + 0.05 * folds + 0.035 * wrinkle
        base[..., 0] = (175.0 - 20.0 * y) * shade
        base[..., 1] = (180.0 - 10.0 * y) * shade
        base[..., 2] = (185.0 + 5.0 * y) * shade
    elif environment == "kitchen":
        # White-blue tiles with grey grout, each tile a little different.
        tile = 64.0
        tx, ty = np.floor(xs / tile).astype(np.int32), np.floor(ys / tile).astype(np.int32)
        jitter = rng.uniform(-10, 10, (int(480 / tile) + 2, int(640 / tile) + 2)).astype(np.float32)
        t = jitter[ty % jitter.shape[0], tx % jitter.shape[1]]
        grout = ((xs % tile) < 3.0) | ((ys % tile) < 3.0)
        base[..., 0] = 225.0 + t
        base[..., 1] = 215.0 + t
        base[..., 2] = 200.0 + t
        base[grout] = (120.0, 125.0, 128.0)
        base *= (1.0 + 0.04 * _smooth_noise(rng, width, height, (4, 3)))[..., None]
    elif environment == "floor":
        # Wooden planks: brown boards with grain along them and dark seams.
        plank = 72.0
        row = np.floor(ys / plank).astype(np.int32)
        offset = rng.uniform(0, 640, 16).astype(np.float32)[row % 16]
        colour = rng.uniform(-14, 14, 16).astype(np.float32)[row % 16]
        grain_small = rng.standard_normal((height // 2 + 1, max(2, width // 48))).astype(np.float32)
        grain = cv2.resize(grain_small, (width, height), interpolation=cv2.INTER_LINEAR)
        rings = np.sin(ys / 3.0 + 4.0 * grain) * 0.5 + 0.3 * grain
        seam = ((ys % plank) < 2.5) | (((xs + offset) % 300.0) < 2.5)
        base[..., 0] = 70.0 + colour + 10.0 * rings
        base[..., 1] = 110.0 + colour + 14.0 * rings
        base[..., 2] = 160.0 + colour + 18.0 * rings
        base[seam] = (40.0, 60.0, 85.0)
    elif environment == "plaid_blanket":
        # A woven plaid: crossing bands of two colours over a base colour, with soft folds.
        period = 110.0
        c0, c1, c2 = (rng.uniform(40, 200, 3).astype(np.float32) for _ in range(3))
        bu = (np.abs(((xs % period) / period) - 0.5) < 0.18).astype(np.float32)
        bv = (np.abs(((ys % period) / period) - 0.5) < 0.18).astype(np.float32)
        thin = ((((xs + 0.5 * period) % period) < 6.0) | (((ys + 0.5 * period) % period) < 6.0)).astype(np.float32)
        weave = 0.5 * (bu + bv)
        base[:] = c0 * (1.0 - weave[..., None]) + c1 * weave[..., None]
        base = base * (1.0 - thin[..., None]) + c2 * thin[..., None]
        base *= (1.0 + 0.08 * _smooth_noise(rng, width, height, (5, 4)))[..., None]
    elif environment == "carpet":
        # Loop-pile carpet: one colour with a fine, grainy pile and a few darker flecks.
        colour = rng.uniform(50, 170, 3).astype(np.float32)
        pile = cv2.GaussianBlur(rng.standard_normal((height, width)).astype(np.float32), (0, 0), 0.8)
        flecks = (cv2.GaussianBlur(rng.standard_normal((height, width)).astype(np.float32), (0, 0), 2.0) > 0.45)
        base[:] = colour
        base += (14.0 * pile)[..., None]
        base[flecks] *= 0.6
        base *= (1.0 + 0.05 * _smooth_noise(rng, width, height, (4, 3)))[..., None]
    elif environment == "hospital":
        # Speckled linoleum in large pale tiles with thin seams.
        tile = 150.0
        speck = rng.random((height, width)) < 0.04
        base[..., 0] = 185.0
        base[..., 1] = 200.0
        base[..., 2] = 190.0
        base[speck] = (110.0, 120.0, 115.0)
        base[((xs % tile) < 1.5) | ((ys % tile) < 1.5)] = (150.0, 160.0, 155.0)
        base *= (1.0 + 0.03 * _smooth_noise(rng, width, height, (3, 3)))[..., None]
    elif environment == "patterned":
        # domain randomization: bold stripes at any angle, dots, or blotches, in two random colours
        kind = int(rng.integers(0, 3))
        period = float(rng.uniform(30.0, 150.0))
        angle = float(rng.uniform(0.0, math.pi))
        c0, c1 = rng.uniform(15, 240, 3).astype(np.float32), rng.uniform(15, 240, 3).astype(np.float32)
        if kind == 0:  # stripes
            s_ = (math.cos(angle) * xs + math.sin(angle) * ys) / period
            m = np.clip((np.abs((s_ % 1.0) - 0.5) - 0.25) * 8.0 + 0.5, 0.0, 1.0)
        elif kind == 1:  # dots on a lattice
            dx, dy = (xs % period) - period / 2, (ys % period) - period / 2
            m = np.clip((np.hypot(dx, dy) - 0.3 * period) / 4.0 + 0.5, 0.0, 1.0)
        else:  # blotches: thresholded smooth noise
            cells = (max(2, int(640 / period)), max(2, int(480 / period)))
            m = np.clip(_smooth_noise(rng, width, height, cells) * 6.0 + 0.5, 0.0, 1.0)
        m = m[..., None]
        base[:] = c0 * m + c1 * (1.0 - m)
        base += (5.0 * cv2.GaussianBlur(rng.standard_normal((height, width)).astype(np.float32), (0, 0), 1.0))[..., None]
    else:  # living_room: a patterned rug
        fuzz = cv2.GaussianBlur(rng.standard_normal((height, width)).astype(np.float32), (0, 0), 1.2)
        diamonds = np.abs(((xs + ys) % 96.0) - 48.0) + np.abs(((xs - ys) % 96.0) - 48.0)
        m = (np.clip((diamonds - 40.0) / 12.0, 0.0, 1.0))[..., None]
        a = np.array([120.0, 70.0, 150.0], np.float32)  # plum
        b = np.array([150.0, 185.0, 190.0], np.float32)  # sand
        base[:] = a * m + b * (1.0 - m)
        base += (6.0 * fuzz)[..., None]
        base *= (1.0 + 0.06 * _smooth_noise(rng, width, height, (3, 3)))[..., None]
    if variant:
        base = _recolour(base, math.radians(float(rng.uniform(-120.0, 120.0))), float(rng.uniform(0.6, 1.5)),
                         float(rng.uniform(0.85, 1.1)))
        # rooms differ in how strongly their pattern stands out (a faded sheet, a bold rug)
        mean = base.mean(axis=(0, 1), keepdims=True)
        base = mean + math.exp(float(rng.uniform(math.log(0.6), math.log(1.8)))) * (base - mean)
    r2 = x * x * (width / height) ** 2 / 1.8 + ((y - 0.5) * 2.0) ** 2 / 1.8
    vignette = np.clip(1.0 - 0.45 * r2, 0.35, 1.0)
    base *= vignette[..., None]
    out = np.clip(base, 0, 255 - NOISE_MAX).astype(np.uint8)
    out.setflags(write=False)
    return out


def _recolour(bgr: np.ndarray, hue: float, saturation: float, gain: float) -> np.ndarray:
    """Turn the colours of a float BGR image in hue by ``hue`` (rad) about the grey axis, scale
    their saturation and their brightness (a linear map on the opponent-colour plane)."""
    grey = bgr.mean(axis=2, keepdims=True)
    chroma = bgr - grey
    # an orthonormal basis of the plane orthogonal to grey (1, 1, 1)
    e1 = np.array([1.0, -1.0, 0.0], np.float32) / math.sqrt(2.0)
    e2 = np.array([1.0, 1.0, -2.0], np.float32) / math.sqrt(6.0)
    a, b = chroma @ e1, chroma @ e2
    c, s = math.cos(hue), math.sin(hue)
    a2, b2 = saturation * (c * a - s * b), saturation * (s * a + c * b)
    return gain * (grey + a2[..., None] * e1 + b2[..., None] * e2)
