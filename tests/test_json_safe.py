"""robot_io.util.json_safe: the one clean-up of numpy values and NaN for JSON."""

from __future__ import annotations

import json
import math

import numpy as np

from robot_io.util.json_safe import json_safe


def test_numpy_values_and_nan_become_plain_json() -> None:
    value = {1: np.array([1.0, np.nan]), "b": (np.float32(0.5), np.int64(3), np.bool_(True)), "c": [math.inf, "x", None]}
    got = json_safe(value)
    assert got == {"1": [1.0, None], "b": [0.5, 3, True], "c": [None, "x", None]}
    assert type(got["b"][1]) is int and type(got["b"][2]) is bool and type(got["b"][0]) is float
    json.dumps(got, allow_nan=False)  # strict JSON
