"""Plain JSON data from what the library's results hold: numpy arrays and scalars, NaN.

``json.dumps`` refuses numpy values, and writes NaN and infinities as tokens that strict JSON
readers reject; results (a skill's metrics, an evaluation's figures) hold both. One function
turns them into data any JSON reader takes, with a missing figure (NaN) as ``null``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def json_safe(value: Any) -> Any:
    """``value`` as plain JSON data, recursively: dicts (keys as strings), lists (from lists,
    tuples and numpy arrays), Python floats, ints and bools (from numpy scalars too), a
    non-finite float (NaN, inf) as None; anything else as it is."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


__all__ = ["json_safe"]
