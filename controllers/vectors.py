"""Checks of the base-frame vectors the controllers take: finite and the right length
(:func:`robot_io.util.validation.check_vector`, re-exported here), non-zero (:func:`unit`)."""

from __future__ import annotations

import numpy as np

from robot_io.util import numeric
from robot_io.util.validation import check_vector


def unit(name: str, v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1, or ValueError naming ``name`` for a (near) zero vector."""
    n = numeric.norm(v)
    if n < 1e-12:
        raise ValueError(f"{name} must be a non-zero vector")
    return v / n


__all__ = ["check_vector", "unit"]
