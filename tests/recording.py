"""Small sessions in the authors' layout for the dataset tests: sample k encodes k in its files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from estimator.data.layout import EFFORT_NAMES, write_sample

T0 = 1663012345.0  # a new-style epoch time (s)
T0_OLD = 1658111180.8431635  # the old-style example of the authors' data
PERIOD = 0.033  # frame period (s), ~30 fps
FT_DELAY = 0.008  # F/T read this long after the frame (s), as the authors' recorder does
H, W = 12, 16


def image_for(k: int) -> np.ndarray:
    """A flat BGR image whose blue value encodes ``k`` (survives JPEG), red 0, green 128."""
    img = np.zeros((H, W, 3), np.uint8)
    img[..., 0] = (10 * k) % 250
    img[..., 1] = 128
    return img


def wrench_for(k: int) -> np.ndarray:
    """A wrench whose Fx is ``k`` (N)."""
    return np.array([k, -0.5 * k, 1.0, 0.01 * k, -0.02, 0.03], dtype=np.float64)


def state_for(k: int) -> dict[str, float]:
    return {name: float(10 * k + e) for e, name in enumerate(EFFORT_NAMES)} | {"z": 0.75, "gripper": 55.0}


def record(session_dir: Path, n: int, t_start: float, *, style: str = "new", period: float = PERIOD,
           k0: int = 0, state: bool = True) -> list[tuple[Path, Path, Path | None]]:
    """Write ``n`` samples, sample k at ``t_start + k * period`` with its F/T FT_DELAY later."""
    out = []
    for k in range(n):
        t = t_start + k * period
        out.append(write_sample(session_dir, t, image_for(k0 + k), t + FT_DELAY, wrench_for(k0 + k),
                                state_for(k0 + k) if state else None, stem_style=style, write_state=state))
    return out


def k_of(sample) -> int:
    """The k a sample's F/T was written for (its Fx)."""
    return int(round(float(np.load(sample.ft_path)[0])))
