"""Checks of the base-frame vectors the controllers take: finite, the right length, non-zero."""

from __future__ import annotations

import numpy as np

from robot_io import numeric


def check_vector(name: str, value: object, sizes: tuple[int, ...] = (3,)) -> np.ndarray:
    """``value`` as a finite float64 vector of one of ``sizes`` entries, its first three
    entries copied (a 6-vector wrench gives its force), or ValueError naming ``name``."""
    v = np.asarray(value, dtype=np.float64)
    if v.ndim != 1 or v.shape[0] not in sizes:
        raise ValueError(f"{name} must be a vector of length {' or '.join(map(str, sizes))}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v.tolist()}")
    return v[:3].copy()


def unit(name: str, v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1, or ValueError naming ``name`` for a (near) zero vector."""
    n = numeric.norm(v)
    if n < 1e-12:
        raise ValueError(f"{name} must be a non-zero vector")
    return v / n


__all__ = ["check_vector", "unit"]
