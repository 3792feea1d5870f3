"""One check for numeric settings, shared by every config and controller argument."""

from __future__ import annotations

import math
import numbers


def check_number(name: str, value: object, *, positive: bool = False, nonneg: bool = False) -> float:
    """Return ``value`` as a finite float, or raise ValueError naming ``name``.

    ``positive`` requires > 0, ``nonneg`` >= 0. Booleans are refused (``True`` is not a length).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    if positive and not v > 0:
        raise ValueError(f"{name} must be positive, got {v}")
    if nonneg and v < 0:
        raise ValueError(f"{name} must be non-negative, got {v}")
    return v
