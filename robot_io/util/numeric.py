"""numpy's results on tiny inputs, bit for bit, without numpy's per-call overhead.

The controllers average three numbers or take the norm of one 3-vector on every control cycle;
``np.mean`` and ``np.linalg.norm`` spend far longer dispatching than computing there. These give
the same float (the same operations in the same order), so results and logs do not change.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

# Below this length numpy sums a 1-D float64 array in order from 0.0; from it on, pairwise.
_IN_ORDER_BELOW = 8


def mean(values: Sequence[float]) -> float:
    """``float(np.mean(values))`` for a non-empty sequence of floats (the sum in order from 0.0,
    divided by the count, as numpy does below 8 values; numpy itself from there on)."""
    n = len(values)
    if n >= _IN_ORDER_BELOW:
        return float(np.mean(values))
    total = 0.0
    for v in values:
        total += v
    return total / n


def mean_rows(rows: Sequence[np.ndarray]) -> np.ndarray:
    """``np.mean(rows, axis=0)`` for a non-empty sequence of float64 vectors of one shape."""
    n = len(rows)
    if n >= _IN_ORDER_BELOW:
        return np.mean(rows, axis=0)
    total = 0.0 + rows[0]
    for v in rows[1:]:
        total += v
    return total / n


def norm(v: np.ndarray) -> float:
    """``float(np.linalg.norm(v))`` for a 1-D float64 array (numpy's ``sqrt(v.dot(v))``)."""
    return math.sqrt(v.dot(v))
