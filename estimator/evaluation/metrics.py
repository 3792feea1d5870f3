"""Error metrics of wrench estimates, as the paper reports them (pure numpy).

All functions take ``(N, 6)`` arrays ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m, estimates first
and ground truth second, and raise :class:`ValueError` naming the problem for a wrong shape, an
empty array or a NaN/inf.

- :func:`rmse_force_axes` / :func:`rmse_torque_axes` are the paper's Table I figures as its
  authors' code computed them (``f_rmse``): the root of the mean squared error over the samples
  *and* the three axes, ``sqrt(1/(3N) * sum ||F_hat - F||^2)``. The paper's text prints the
  formula without the 3 (the Euclidean form below), but its own axis-wise table gives its
  headline figures only as the RMS over axes (tendon VFTS-Net: Fx 1.221, Fy 0.940, Fz 2.484 N,
  RMS over axes 1.688 N, the headline; Euclidean 2.92 N).
- :func:`rmse_force` / :func:`rmse_torque`: the Euclidean form,
  ``RMSE_F = sqrt(1/N * sum ||F_hat - F||^2)``, exactly ``sqrt(3)`` times the RMS over axes.
  Ratios between methods are the same in both forms.
- :func:`rmse_per_axis`, :func:`mae_per_axis`: one value per axis.
- :func:`mean_angle_error`: mean angle (degrees) between the estimated and true force vectors,
  only over samples whose true force is larger than ``min_force`` (1 N by default), where the
  direction is meaningful.
- :func:`mean_guesser` / :func:`zero_guesser`: the paper's constant baselines; the mean guesser
  must be built from the *training* targets and evaluated on the test set.
- :func:`evaluate_arrays`: all of the above in one dict.
"""

from __future__ import annotations

import math

import numpy as np

from robot_io.wrench import WRENCH_AXES

__all__ = [
    "WRENCH_AXES",
    "as_wrench_array",
    "rmse_force",
    "rmse_torque",
    "rmse_force_axes",
    "rmse_torque_axes",
    "rmse_per_axis",
    "mae_per_axis",
    "mean_angle_error",
    "residual_covariance",
    "mean_guesser",
    "zero_guesser",
    "constant_predictions",
    "evaluate_arrays",
]


def as_wrench_array(values: object, name: str = "wrenches") -> np.ndarray:
    """``values`` as a float64 ``(N, 6)`` array with N >= 1, or raise ValueError naming the problem.

    A single wrench of shape ``(6,)`` is accepted as ``(1, 6)``.
    """
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 1 and a.shape == (6,):
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 6:
        raise ValueError(f"{name} must have shape (N, 6) [Fx, Fy, Fz, Tx, Ty, Tz], got shape {a.shape}")
    if a.shape[0] == 0:
        raise ValueError(f"{name} is empty (shape {a.shape}); metrics need at least one sample")
    finite = np.isfinite(a)
    if not finite.all():
        rows, cols = np.nonzero(~finite)
        bad = ", ".join(f"row {r} {WRENCH_AXES[c]}" for r, c in list(zip(rows, cols))[:5])
        more = "" if rows.size <= 5 else f" and {rows.size - 5} more"
        raise ValueError(f"{name} holds non-finite values at {bad}{more}")
    return a


def _pair(pred: object, true: object) -> tuple[np.ndarray, np.ndarray]:
    p = as_wrench_array(pred, "pred")
    t = as_wrench_array(true, "true")
    if p.shape != t.shape:
        raise ValueError(f"pred and true must have the same shape, got {p.shape} and {t.shape}")
    return p, t


def rmse_force(pred: object, true: object) -> float:
    """``sqrt(mean_i ||F_hat_i - F_i||^2)`` in N (the paper's RMSE_F)."""
    p, t = _pair(pred, true)
    return float(np.sqrt(np.mean(np.sum((p[:, :3] - t[:, :3]) ** 2, axis=1))))


def rmse_torque(pred: object, true: object) -> float:
    """``sqrt(mean_i ||T_hat_i - T_i||^2)`` in N·m (the paper's RMSE_T)."""
    p, t = _pair(pred, true)
    return float(np.sqrt(np.mean(np.sum((p[:, 3:] - t[:, 3:]) ** 2, axis=1))))


def rmse_force_axes(pred: object, true: object) -> float:
    """``sqrt(mean over samples and Fx, Fy, Fz of (F_hat - F)^2)`` in N: the paper's Table I
    RMSE_F as its code computed it (``rmse_force / sqrt(3)``)."""
    p, t = _pair(pred, true)
    return float(np.sqrt(np.mean((p[:, :3] - t[:, :3]) ** 2)))


def rmse_torque_axes(pred: object, true: object) -> float:
    """``sqrt(mean over samples and Tx, Ty, Tz of (T_hat - T)^2)`` in N·m: the paper's Table I
    RMSE_T as its code computed it (``rmse_torque / sqrt(3)``)."""
    p, t = _pair(pred, true)
    return float(np.sqrt(np.mean((p[:, 3:] - t[:, 3:]) ** 2)))


def rmse_per_axis(pred: object, true: object) -> np.ndarray:
    """RMSE of each of the six components, shape (6,) (N for forces, N·m for torques)."""
    p, t = _pair(pred, true)
    return np.sqrt(np.mean((p - t) ** 2, axis=0))


def mae_per_axis(pred: object, true: object) -> np.ndarray:
    """Mean absolute error of each of the six components, shape (6,)."""
    p, t = _pair(pred, true)
    return np.mean(np.abs(p - t), axis=0)


def _angles_deg(pred: np.ndarray, true: np.ndarray, min_force: float) -> np.ndarray:
    fp, ft = pred[:, :3], true[:, :3]
    nt = np.linalg.norm(ft, axis=1)
    npred = np.linalg.norm(fp, axis=1)
    keep = nt > min_force
    if not keep.any():
        return np.zeros(0)
    cos = np.einsum("ij,ij->i", fp[keep], ft[keep]) / (np.maximum(npred[keep], 1e-12) * nt[keep])
    # A zero estimate has no direction: count it as 90 degrees (cos = 0), not as a division by zero.
    cos = np.where(npred[keep] > 1e-12, cos, 0.0)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def mean_angle_error(pred: object, true: object, min_force: float = 1.0) -> float:
    """Mean angle (degrees) between estimated and true force vectors where ``||F_true|| > min_force`` N.

    A zero estimate counts as 90°. Returns NaN when no sample has a true force above ``min_force``.
    """
    if not (isinstance(min_force, (int, float)) and math.isfinite(min_force) and min_force >= 0):
        raise ValueError(f"min_force must be a finite number >= 0 (N), got {min_force!r}")
    p, t = _pair(pred, true)
    ang = _angles_deg(p, t, float(min_force))
    return float(ang.mean()) if ang.size else float("nan")


def residual_covariance(pred: object, true: object) -> np.ndarray:
    """Covariance (6x6, ddof=1) of the residuals ``pred - true``; for one sample, its outer product."""
    p, t = _pair(pred, true)
    r = p - t
    if r.shape[0] < 2:
        return np.outer(r[0], r[0])
    return np.atleast_2d(np.cov(r, rowvar=False))


def mean_guesser(train_targets: object) -> np.ndarray:
    """The Mean-Guesser baseline: the mean wrench of the *training* targets, shape (6,)."""
    return as_wrench_array(train_targets, "train_targets").mean(axis=0)


def zero_guesser() -> np.ndarray:
    """The Zero-Guesser baseline: always ``[0, 0, 0, 0, 0, 0]``."""
    return np.zeros(6)


def constant_predictions(guess: object, n: int) -> np.ndarray:
    """``guess`` (shape (6,)) repeated ``n`` times: the predictions of a constant baseline, (n, 6)."""
    g = as_wrench_array(guess, "guess")
    if g.shape[0] != 1:
        raise ValueError(f"guess must be one wrench of shape (6,), got shape {np.shape(guess)}")
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    return np.repeat(g, int(n), axis=0)


def evaluate_arrays(pred: object, true: object, min_force: float = 1.0) -> dict[str, object]:
    """All metrics of ``pred`` against ``true`` as a JSON-serializable dict.

    Keys: ``n``, ``rmse_f_axes`` (N) and ``rmse_t_axes`` (N·m) (the paper's Table I form, RMS
    over samples and axes), ``rmse_f`` (N) and ``rmse_t`` (N·m) (the Euclidean form, sqrt(3)
    times larger), ``rmse_axis`` and ``mae_axis`` (dicts by axis
    name), ``f_mse`` / ``t_mse`` (mean squared error per component, the training loss blocks),
    ``angle_error_deg`` (NaN when no sample qualifies), ``angle_min_force`` and ``n_angle``
    (samples with ``||F_true|| > min_force``).
    """
    p, t = _pair(pred, true)
    err2 = (p - t) ** 2
    ang = _angles_deg(p, t, float(min_force))
    return {
        "n": int(p.shape[0]),
        "rmse_f_axes": rmse_force_axes(p, t),
        "rmse_t_axes": rmse_torque_axes(p, t),
        "rmse_f": rmse_force(p, t),
        "rmse_t": rmse_torque(p, t),
        "rmse_axis": dict(zip(WRENCH_AXES, rmse_per_axis(p, t).tolist())),
        "mae_axis": dict(zip(WRENCH_AXES, mae_per_axis(p, t).tolist())),
        "f_mse": float(err2[:, :3].mean()),
        "t_mse": float(err2[:, 3:].mean()),
        "angle_error_deg": float(ang.mean()) if ang.size else float("nan"),
        "angle_min_force": float(min_force),
        "n_angle": int(ang.size),
    }
