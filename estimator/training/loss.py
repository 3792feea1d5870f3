"""The training loss: ``mse(F) + c * mse(T)``, and the authors' weight ``c`` from a training set.

``c`` puts forces (N) and torques (N·m) on one scale; it is a ratio of spreads of the targets.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

__all__ = ["loss_weight_c", "wrench_loss"]


def wrench_loss(pred: torch.Tensor, target: torch.Tensor, c: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``(loss, f_mse, t_mse)`` with ``loss = f_mse + c * t_mse`` (the authors' loss).

    ``f_mse = mse(pred[:, :3], target[:, :3])`` and ``t_mse = mse(pred[:, 3:], target[:, 3:])``,
    each the mean over the batch and the three components (``F.mse_loss``). The paper writes
    ``||F - F_hat||^2 + c ||T - T_hat||^2``; the per-component mean is that divided by 3.
    """
    if pred.shape != target.shape or pred.ndim != 2 or pred.shape[1] != 6:
        raise ValueError(f"pred and target must both have shape (B, 6), got {tuple(pred.shape)} and {tuple(target.shape)}")
    f_mse = F.mse_loss(pred[:, :3].float(), target[:, :3].float())
    t_mse = F.mse_loss(pred[:, 3:].float(), target[:, 3:].float())
    return f_mse + float(c) * t_mse, f_mse, t_mse


def loss_weight_c(wrenches: np.ndarray) -> float:
    """The authors' force/torque loss weight c = std(|F|) / std(|T|) (dimensionless ratio, N per N·m).

    Exactly as their ``compute_loss_ratio``: take absolute values, pool the three
    force components of all samples into one set and the three torque components into another,
    and divide the (population, ``ddof=0``) standard deviations. It is a ratio of standard
    deviations of *absolute values*, not of variances nor of signed values. The authors' value
    is 5.600968717041305 for their hard-gripper training set.

    Raises:
        ValueError: not an (N, 6) array with N >= 1, a non-finite value, or zero torque spread.
    """
    w = np.asarray(wrenches, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 6 or w.shape[0] < 1:
        raise ValueError(f"wrenches must have shape (N, 6) with N >= 1, got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("wrenches hold non-finite values")
    a = np.abs(w)
    std_f = float(np.std(a[:, :3]))
    std_t = float(np.std(a[:, 3:]))
    if std_t == 0.0:
        raise ValueError("the absolute torques have zero standard deviation: c is undefined")
    return std_f / std_t
