"""The kinds of model the trainer trains (``TrainConfig.model``): VFTS-Net and the Effort Baseline.

Each kind says how to build its model, what the dataset must load and which batch entry the
model reads, and how its checkpoints are written and resumed, so the training loop has no
per-kind branches. :data:`MODEL_KINDS` holds one instance of each, by config name.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Mapping, Sequence

import numpy as np
import torch
from torch import nn

from estimator.data.augment import TrainAugment, train_augment
from estimator.data.index import effort_array
from estimator.data.pairing import Sample

if TYPE_CHECKING:
    from estimator.training.config import TrainConfig

__all__ = ["MODEL_KINDS", "EffortBaselineKind", "ModelKind", "ResumePoint", "VFTSNetKind", "model_kind"]


@dataclass(frozen=True)
class ResumePoint:
    """What a checkpoint written by :meth:`ModelKind.save` gives back to resume from.

    Attributes:
        model: the checkpoint's model (its weights go into the model being trained).
        step: the iteration it was written at.
        config: its ``meta.config`` (the training config and ``best_val_loss``, ``best_step``, ...).
        gripper: the gripper it was trained for, or None when the file does not say.
        optimizer_state: the optimizer, scaler and torch RNG states, or None (``best.pt``).
    """

    model: nn.Module
    step: int
    config: dict[str, Any]
    gripper: str | None
    optimizer_state: dict[str, Any] | None


class ModelKind(ABC):
    """How to train one kind of model: its construction, its inputs, its checkpoints.

    Attributes:
        name: the kind's ``TrainConfig.model`` value.
        input_key: the batch entry the model reads (``"image"`` or ``"efforts"``); the dataset
            loads only that (see :attr:`with_images`, :attr:`with_efforts`).
    """

    name: ClassVar[str]
    input_key: ClassVar[str]

    @property
    def with_images(self) -> bool:
        """Whether the dataset reads the images (and the run keeps image-check statistics)."""
        return self.input_key == "image"

    @property
    def with_efforts(self) -> bool:
        """Whether the dataset reads the robot states' efforts."""
        return self.input_key == "efforts"

    @abstractmethod
    def build(self, cfg: TrainConfig) -> nn.Module:
        """A new model for ``cfg`` (draws its initial weights from torch's global RNG)."""

    def build_note(self, cfg: TrainConfig) -> str | None:
        """A line for the training log about how the model was initialized, or None."""
        return None

    @abstractmethod
    def transform(self, cfg: TrainConfig) -> Callable[[np.ndarray], torch.Tensor]:
        """The dataset's image transform: BGR uint8 (H, W, 3) -> the model's image tensor."""

    def augment(self, cfg: TrainConfig) -> TrainAugment | None:
        """The training augmentation, or None (validation never augments)."""
        return None

    def fit_to_data(self, model: nn.Module, samples: Sequence[Sample]) -> None:
        """Set what the model takes from the training samples before training (nothing by default)."""

    def batch_input(self, batch: Mapping[str, Any], device: torch.device) -> torch.Tensor:
        """The model's float32 input of a DataLoader batch, on ``device``."""
        return batch[self.input_key].to(device, non_blocking=True).float()

    @abstractmethod
    def save(self, path: Path, model: nn.Module, cfg: TrainConfig, *, step: int, val_loss: float | None, c: float,
             target_mean: np.ndarray, residual_cov: np.ndarray | None, extra: dict[str, Any],
             optimizer_state: dict[str, Any] | None, image_stats: dict[str, Any] | None = None) -> None:
        """Write a checkpoint of ``model`` at iteration ``step`` to ``path``.

        ``c`` is the loss weight, ``target_mean`` the training set's mean wrench (N, N·m),
        ``residual_cov`` the 6x6 covariance of the validation residuals, ``extra`` what goes into
        ``meta.config`` beside the training config, ``optimizer_state`` what resuming needs
        (None for ``best.pt``) and ``image_stats`` the image check's statistics.
        """

    @abstractmethod
    def load_for_resume(self, path: str, cfg: TrainConfig) -> ResumePoint:
        """The checkpoint at ``path`` to resume ``cfg``'s run from; ValueError where it cannot be."""


def _config_blob(cfg: TrainConfig, extra: dict[str, Any]) -> dict[str, Any]:
    return {"train_config": cfg.to_dict(), **extra}


def _no_image(image: np.ndarray) -> torch.Tensor:
    """The Effort Baseline ignores the image: skip the preprocessing (an empty tensor)."""
    return torch.zeros(0)


class VFTSNetKind(ModelKind):
    """VFTS-Net: a ResNet-18 on the preprocessed camera image, optionally from ImageNet weights."""

    name = "vfts"
    input_key = "image"

    def build(self, cfg: TrainConfig) -> nn.Module:
        """VFTS-Net with ``cfg.dropout``; its backbone from the local file ``cfg.pretrained`` when given."""
        from estimator.model.net import VFTSNet

        if cfg.pretrained:
            return VFTSNet.from_torchvision_backbone(cfg.pretrained, dropout=float(cfg.dropout))
        return VFTSNet(dropout=float(cfg.dropout))

    def build_note(self, cfg: TrainConfig) -> str | None:
        """Where the backbone's weights came from (and a hint when they are random)."""
        return (f"backbone: ImageNet weights from {cfg.pretrained}" if cfg.pretrained else
                "backbone: random initialization (pretrained: null). The paper fine-tuned from ImageNet: set "
                "pretrained to a local torchvision resnet18 file (resnet18-f37072fd.pth from torchvision's "
                "model zoo; nothing is downloaded here)")

    def transform(self, cfg: TrainConfig) -> Callable[[np.ndarray], torch.Tensor]:
        """The released model's preprocessing with ``cfg``'s settings."""
        from estimator.model.preprocess import preprocess

        return functools.partial(preprocess, cfg=cfg.preprocess_config())

    def augment(self, cfg: TrainConfig) -> TrainAugment | None:
        """Colour jitter, then the mirror flip when ``cfg.hflip``."""
        return train_augment(cfg.jitter, cfg.hflip)

    def save(self, path: Path, model: nn.Module, cfg: TrainConfig, *, step: int, val_loss: float | None, c: float,
             target_mean: np.ndarray, residual_cov: np.ndarray | None, extra: dict[str, Any],
             optimizer_state: dict[str, Any] | None, image_stats: dict[str, Any] | None = None) -> None:
        """A :func:`~estimator.model.checkpoint.save_checkpoint` file with a full :class:`~estimator.model.checkpoint.CheckpointMeta`."""
        from estimator.model.checkpoint import CheckpointMeta, library_version, save_checkpoint

        meta = CheckpointMeta(
            gripper=cfg.gripper, preprocess=cfg.preprocess_config(), dropout=float(cfg.dropout),
            loss_weight_c=float(c), target_mean=target_mean.tolist(),
            residual_cov=None if residual_cov is None else residual_cov.tolist(),
            library_version=library_version(), step=int(step),
            val_loss=None if val_loss is None else float(val_loss), config=_config_blob(cfg, extra),
            image_stats=image_stats,
        )
        save_checkpoint(path, model, meta, optimizer_state)  # type: ignore[arg-type]

    def load_for_resume(self, path: str, cfg: TrainConfig) -> ResumePoint:
        """A VFTS-Net checkpoint trained with ``cfg``'s dropout."""
        from estimator.model.checkpoint import load_checkpoint, load_optimizer_state

        loaded, m = load_checkpoint(path)
        opt = load_optimizer_state(path)
        if abs(m.dropout - float(cfg.dropout)) > 1e-12:
            raise ValueError(f"resume: {path!r} was trained with dropout {m.dropout}, the config says {cfg.dropout}")
        return ResumePoint(model=loaded, step=int(m.step), config=dict(m.config), gripper=m.gripper,
                           optimizer_state=opt)


class EffortBaselineKind(ModelKind):
    """The paper's Effort Baseline: an MLP on the six motor efforts, standardized with the training set's."""

    name = "effort_mlp"
    input_key = "efforts"

    def build(self, cfg: TrainConfig) -> nn.Module:
        """A new :class:`~estimator.model.effort_baseline.EffortMLP`."""
        from estimator.model.effort_baseline import EffortMLP

        return EffortMLP()

    def transform(self, cfg: TrainConfig) -> Callable[[np.ndarray], torch.Tensor]:
        """No image is read: an empty tensor."""
        return _no_image

    def fit_to_data(self, model: nn.Module, samples: Sequence[Sample]) -> None:
        """Standardize the inputs with the efforts' mean and spread over ``samples`` (NaN-aware);
        ValueError when an effort is missing from every sample (no robot states)."""
        eff = effort_array(samples)
        if np.isnan(eff).all(axis=0).any():
            missing = [n for n, m in zip(("lift", "arm", "roll", "pitch", "yaw", "gripper"), np.isnan(eff).all(axis=0)) if m]
            raise ValueError(f"the training samples have no {', '.join(missing)} effort (no robot_state files?): "
                             "the Effort Baseline needs robot states")
        model.set_input_stats(np.nanmean(eff, axis=0), np.nanstd(eff, axis=0))  # type: ignore[operator]

    def save(self, path: Path, model: nn.Module, cfg: TrainConfig, *, step: int, val_loss: float | None, c: float,
             target_mean: np.ndarray, residual_cov: np.ndarray | None, extra: dict[str, Any],
             optimizer_state: dict[str, Any] | None, image_stats: dict[str, Any] | None = None) -> None:
        """A :func:`~estimator.model.effort_baseline.save_effort_checkpoint` file (``image_stats`` is not kept)."""
        from estimator.model.checkpoint import library_version
        from estimator.model.effort_baseline import save_effort_checkpoint

        meta = {
            "gripper": cfg.gripper, "loss_weight_c": float(c), "target_mean": target_mean.tolist(),
            "residual_cov": None if residual_cov is None else residual_cov.tolist(),
            "library_version": library_version(), "step": int(step),
            "val_loss": None if val_loss is None else float(val_loss), "config": _config_blob(cfg, extra),
            "source": "vfts-skills",
        }
        save_effort_checkpoint(path, model, meta, optimizer_state)  # type: ignore[arg-type]

    def load_for_resume(self, path: str, cfg: TrainConfig) -> ResumePoint:
        """An Effort Baseline checkpoint, with its optimizer state when it has one."""
        from estimator.model.effort_baseline import load_effort_checkpoint
        from estimator.model.resnet import read_weights_file

        loaded, meta = load_effort_checkpoint(path)
        blob = read_weights_file(path, "resume checkpoint")
        opt = blob.get("optimizer_state") if isinstance(blob, dict) else None
        return ResumePoint(model=loaded, step=int(meta.get("step", 0)), config=dict(meta.get("config") or {}),
                           gripper=meta.get("gripper"), optimizer_state=opt)  # type: ignore[arg-type]


#: One instance of each kind, by its ``TrainConfig.model`` name (``estimator.training.config.MODELS``).
MODEL_KINDS: Mapping[str, ModelKind] = MappingProxyType({k.name: k for k in (VFTSNetKind(), EffortBaselineKind())})


def model_kind(name: str) -> ModelKind:
    """The :class:`ModelKind` of a ``TrainConfig.model`` value; ValueError naming the known ones."""
    try:
        return MODEL_KINDS[name]
    except KeyError:
        raise ValueError(f"model: value {name!r} is not one of {tuple(MODEL_KINDS)}") from None
