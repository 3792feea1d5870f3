"""The paper's Effort Baseline: an MLP from the six Stretch motor efforts to the wrench.

``EffortMLP`` is ``Linear(6, 128) - ReLU - Linear(128, 128) - ReLU - Linear(128, 6)`` stored as
``fc_layers`` with the authors' keys (``fc_layers.0``, ``fc_layers.2``, ``fc_layers.4``), so the
authors' effort-baseline state_dict loads into it unchanged. The input is the six efforts in the
authors' loader order :data:`EFFORT_KEYS` (``lift_effort, arm_effort, roll_effort, pitch_effort,
yaw_effort, gripper_effort``) as a robot state holds them, in stretch_body's signs: lift and arm
in N as stretch_body up to 0.3.4 reported them (the motor's force beyond the lift's gravity
feed-forward: negative on the lift while the gripper presses down, positive on the arm while it
is pushed in), the wrist pitch at the 2022 scale, the rest in Dynamixel % (docs/conventions.md;
the simulated Stretch's datasets and real recordings agree). The output is
``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m, sensor frame.

Input standardization: the module holds two buffers, ``input_mean`` and ``input_std`` (shape
(6,)), and computes ``(efforts - input_mean) / input_std`` before the first layer. They default to
0 and 1, i.e. the raw efforts, which is what the authors used. A NaN effort (missing from the robot state)
is replaced by ``input_mean`` (0 after standardization; the authors' loader replaced it by 0). Because the efforts mix N and %,
training a new baseline with the training set's statistics (:meth:`EffortMLP.set_input_stats`,
what :mod:`estimator.training.kinds` does for training) is better conditioned. A state_dict without the two buffers
(the authors' files) loads with them left at 0 and 1.

Checkpoints of this model: :func:`save_effort_checkpoint` / :func:`load_effort_checkpoint`
(a dict with ``state_dict`` and a JSON-like ``meta``; loaded with ``weights_only=True``). A plain
authors' state_dict file is accepted by :func:`load_effort_checkpoint` too.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import torch
from torch import nn

from robot_io import EFFORT_NAMES

__all__ = ["EFFORT_KEYS", "EffortMLP", "save_effort_checkpoint", "load_effort_checkpoint", "EFFORT_CHECKPOINT_FORMAT"]

#: The six efforts in the order the authors fed them to the MLP (the library's EFFORT_NAMES).
EFFORT_KEYS: tuple[str, ...] = EFFORT_NAMES

#: Value of the ``format`` key of the checkpoints written by :func:`save_effort_checkpoint`.
EFFORT_CHECKPOINT_FORMAT = "vfts-skills/effort-mlp/1"

_BUFFERS = ("input_mean", "input_std")


class EffortMLP(nn.Module):
    """Six efforts -> six wrench components, with optional input standardization (see the module doc)."""

    def __init__(self, hidden: int = 128, input_mean: object | None = None, input_std: object | None = None) -> None:
        super().__init__()
        self.fc_layers = nn.Sequential(
            nn.Linear(len(EFFORT_KEYS), hidden),
            nn.ReLU(),
            nn.Linear(hidden, hidden),
            nn.ReLU(),
            nn.Linear(hidden, 6),
        )
        self.register_buffer("input_mean", torch.zeros(len(EFFORT_KEYS)))
        self.register_buffer("input_std", torch.ones(len(EFFORT_KEYS)))
        if input_mean is not None or input_std is not None:
            self.set_input_stats(
                np.zeros(6) if input_mean is None else input_mean,
                np.ones(6) if input_std is None else input_std,
            )

    def set_input_stats(self, mean: object, std: object, min_std: float = 1e-6) -> None:
        """Standardize inputs with ``mean`` and ``std`` (each six values; std below ``min_std`` -> 1)."""
        m = np.asarray(mean, dtype=np.float64)
        s = np.asarray(std, dtype=np.float64)
        if m.shape != (6,) or s.shape != (6,):
            raise ValueError(f"input mean and std must have shape (6,), got {m.shape} and {s.shape}")
        if not (np.isfinite(m).all() and np.isfinite(s).all()):
            raise ValueError("input mean and std must be finite")
        s = np.where(s < min_std, 1.0, s)
        with torch.no_grad():
            self.input_mean.copy_(torch.as_tensor(m, dtype=self.input_mean.dtype))
            self.input_std.copy_(torch.as_tensor(s, dtype=self.input_std.dtype))

    def forward(self, efforts: torch.Tensor) -> torch.Tensor:
        """``efforts`` (B, 6) in :data:`EFFORT_KEYS` order -> wrench (B, 6)."""
        if efforts.ndim != 2 or efforts.shape[1] != len(EFFORT_KEYS):
            raise ValueError(f"efforts must have shape (B, 6) in order {EFFORT_KEYS}, got {tuple(efforts.shape)}")
        x = (efforts.to(self.input_mean.dtype) - self.input_mean) / self.input_std
        # A missing effort (NaN: the robot state lacked it) is read as its training mean.
        x = torch.nan_to_num(x, nan=0.0)
        return self.fc_layers(x)

    def _load_from_state_dict(self, state_dict, prefix, local_metadata, strict, missing_keys, unexpected_keys, error_msgs):  # type: ignore[override]
        # The authors' checkpoints have only fc_layers.*: keep the identity standardization then.
        for name in _BUFFERS:
            state_dict.setdefault(prefix + name, getattr(self, name).detach().clone())
        super()._load_from_state_dict(state_dict, prefix, local_metadata, strict, missing_keys, unexpected_keys, error_msgs)


def save_effort_checkpoint(path: str | os.PathLike[str], model: EffortMLP, meta: Mapping[str, object] | None = None,
                           optimizer_state: Mapping[str, object] | None = None) -> Path:
    """Write ``model`` and ``meta`` (plain Python values: numbers, strings, lists, dicts) to ``path``.

    The file is written to a temporary name and renamed, so a crash never leaves half a file.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    blob: dict[str, object] = {
        "format": EFFORT_CHECKPOINT_FORMAT,
        "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "meta": dict(meta or {}),
    }
    if optimizer_state is not None:
        blob["optimizer_state"] = optimizer_state
    tmp = p.with_name(p.name + ".tmp")
    torch.save(blob, tmp)
    os.replace(tmp, p)
    return p


def load_effort_checkpoint(path: str | os.PathLike[str]) -> tuple[EffortMLP, dict[str, object]]:
    """``(model in eval mode, meta)`` from a file of :func:`save_effort_checkpoint` or an authors' state_dict.

    Loads with ``weights_only=True``; raises FileNotFoundError / ValueError naming the file (and
    the tensor, for NaN or inf weights).
    """
    from estimator.model.resnet import check_finite, read_weights_file

    blob = read_weights_file(path, "effort baseline checkpoint")
    if isinstance(blob, Mapping) and blob.get("format") == EFFORT_CHECKPOINT_FORMAT:
        state, meta = blob["state_dict"], dict(blob.get("meta") or {})
    elif isinstance(blob, Mapping) and "fc_layers.0.weight" in blob:
        state, meta = blob, {"source": "authors"}
    else:
        raise ValueError(f"{str(path)!r} is not an effort-baseline checkpoint (no fc_layers.0.weight)")
    if not isinstance(state, Mapping):
        raise ValueError(f"{str(path)!r} does not hold a state_dict (got {type(state).__name__})")
    check_finite(state, str(path))
    model = EffortMLP()
    try:
        model.load_state_dict(dict(state), strict=True)
    except RuntimeError as exc:
        raise ValueError(f"{str(path)!r} does not fit EffortMLP (6->128->128->6): {exc}") from exc
    model.eval()
    return model, meta
