"""Argument checks the wrench filters share."""

from __future__ import annotations

import math

from robot_io.wrench import WrenchEstimate, as_wrench


def check_estimate(estimate: object) -> WrenchEstimate:
    """``estimate`` when it is a :class:`~robot_io.WrenchEstimate` with a finite time and wrench;
    TypeError or ValueError (InvalidWrenchError on NaN/inf) naming the problem else."""
    if not isinstance(estimate, WrenchEstimate):
        raise TypeError(f"expected a WrenchEstimate, got {type(estimate).__name__}")
    t = float(estimate.t)
    if not math.isfinite(t):
        raise ValueError(f"estimate time must be finite, got {estimate.t!r}")
    as_wrench(estimate.wrench, "estimate wrench")  # ValueError (InvalidWrenchError) on NaN/inf
    return estimate


def positive(name: str, value: object) -> float:
    """``value`` as a finite float > 0, or ValueError naming ``name``."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v

