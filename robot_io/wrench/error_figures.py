"""The paper's error figures for VFTS-Net, once: the simulated sensor's error, the Kalman
filter's measurement noise and the live sensor's default covariance all derive from them.
Convention (RMS over the axes, as the paper's Table I; Euclidean sqrt(3) larger):
``docs/conventions.md``, "Error figures"."""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_ERROR_FRACTION", "MAX_NOISE_SCALE", "PAPER_AXIS_RMSE", "default_error_std", "paper_error_std"]

#: The largest scale of the simulated sensor's error (times the paper's per-axis error) that a
#: trial, a benchmark or an example runs: 100x is about 170 N RMS, far past where every skill
#: already fails; beyond it the noise overflows the simulation's arithmetic (1e308 does).
MAX_NOISE_SCALE = 100.0

#: VFTS-Net's per-axis RMSE on the paper's test set, ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m), per
#: gripper: the paper's axis-wise table. Its Table I headline is the RMS over the three axes of
#: these (tendon: RMSE_F 1.688 N, RMSE_T 0.185 N·m); the Euclidean RMSE is sqrt(3) larger. The
#: one copy of these figures in the library: the simulated sensor's, the Kalman filter's and the
#: live sensor's default errors all derive from it.
PAPER_AXIS_RMSE: dict[str, tuple[float, float, float, float, float, float]] = {
    "tendon": (1.221, 0.940, 2.484, 0.134, 0.289, 0.040),
    "pneumatic": (0.440, 0.530, 1.219, 0.055, 0.067, 0.019),
}

#: The default simulated error as a fraction of the paper's per-axis error: 1, the error the
#: paper measured, because the skills are judged against the paper's task results at that
#: error (its RMSE is the RMS over the axes: tendon 1.688 N, 0.185 N·m; the Euclidean RMSE of
#: this error is sqrt(3) larger, 2.92 N). ``noise_scale`` 0.577 (1/sqrt(3)) gives the error
#: whose Euclidean RMSE is the paper's headline figure.
DEFAULT_ERROR_FRACTION: float = 1.0


def paper_error_std(gripper: str = "tendon") -> np.ndarray:
    """The paper's per-axis test-set RMSE of VFTS-Net for ``gripper`` (``"tendon"`` or
    ``"pneumatic"``), ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m), as a new float array. The default
    is the tendon gripper, the simulated camera's default gripper and the one whose figures the
    paper's RMSE_F and RMSE_T headline quotes."""
    if gripper not in PAPER_AXIS_RMSE:
        raise ValueError(f"unknown gripper {gripper!r}; expected one of {', '.join(PAPER_AXIS_RMSE)}")
    return np.array(PAPER_AXIS_RMSE[gripper], dtype=np.float64)


def default_error_std(gripper: str = "tendon") -> tuple[float, ...]:
    """The simulated sensor's default per-axis error std for ``gripper`` (N, N·m):
    :data:`DEFAULT_ERROR_FRACTION` of :func:`paper_error_std`."""
    return tuple(float(x) * DEFAULT_ERROR_FRACTION for x in paper_error_std(gripper))
