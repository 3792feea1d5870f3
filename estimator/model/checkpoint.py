"""One checkpoint file: VFTS-Net weights plus everything needed to use them.

Format (a dict saved with ``torch.save``; it loads with ``weights_only=True`` because it holds
only tensors, dicts, lists, str, int, float, bool and None)::

    {"format": "vfts-checkpoint", "format_version": 1,
     "state_dict": {...VFTSNet keys...}, "meta": {...CheckpointMeta.to_dict()...},
     "optimizer": None or an optimizer state_dict}

:func:`load_checkpoint` also accepts the authors' plain state_dict files
(``checkpoints/vfts_final_model_0/model_<epoch>.pth``), with the released model's defaults as meta.
"""

from __future__ import annotations

import copy
import importlib.metadata
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path

import torch

from robot_io.util.validation import check_known_keys, dataclass_keys

from estimator.model.image_check import ImageStats
from estimator.model.net import VFTSNet, load_state_dict_compat
from estimator.model.preprocess import GRIPPERS, PreprocessConfig
from estimator.model.resnet import read_weights_file

FORMAT_NAME = "vfts-checkpoint"
FORMAT_VERSION = 1

#: The authors' released configs: dropout and the torque loss weight c (``LOSS_RATIO``).
AUTHORS_DEFAULTS: dict[str, dict[str, object]] = {
    "tendon": {"dropout": 0.0, "loss_weight_c": 5.600968717041305, "config_name": "vfts_final_model"},
    "pneumatic": {"dropout": 0.25, "loss_weight_c": 9.293692060212717, "config_name": "vfts_final_model_soft"},
}


def library_version() -> str:
    """The installed ``vfts-skills`` version, or ``"0+unknown"``."""
    try:
        return importlib.metadata.version("vfts-skills")
    except importlib.metadata.PackageNotFoundError:
        return "0+unknown"


@dataclass
class CheckpointMeta:
    """What a checkpoint needs besides its weights.

    Attributes:
        gripper: ``"tendon"`` or ``"pneumatic"``.
        preprocess: the exact input pipeline the weights were trained with.
        dropout: the head's dropout probability (needed to rebuild the model).
        loss_weight_c: torque weight c of the loss ``MSE(F) + c MSE(T)``, or None.
        target_mean: mean training wrench ``[Fx..Tz]`` (N, N·m), or None.
        residual_cov: 6x6 covariance of the validation residuals (N², N·m², mixed), or None.
        library_version: the ``vfts-skills`` version that wrote the file.
        step: optimizer steps taken.
        val_loss: the validation loss of these weights, or None.
        config: the training configuration (plain JSON-like values).
        source: ``"vfts-skills"`` for files this library wrote, ``"authors"`` for a plain authors' state_dict.
        image_stats: statistics of the training images for the live image check
            (:meth:`estimator.model.image_check.ImageStats.to_dict`), or None (authors' files and
            checkpoints written before the check existed: the live sensor then applies the
            absolute check only). Validated on construction and kept as plain values.
    """

    gripper: str
    preprocess: PreprocessConfig
    dropout: float
    loss_weight_c: float | None
    target_mean: list[float] | None
    residual_cov: list[list[float]] | None
    library_version: str
    step: int = 0
    val_loss: float | None = None
    config: dict = field(default_factory=dict)
    source: str = "vfts-skills"
    image_stats: dict | None = None

    def __post_init__(self) -> None:
        if self.gripper not in GRIPPERS:
            raise ValueError(f"gripper must be one of {GRIPPERS}, got {self.gripper!r}")
        if self.preprocess.gripper != self.gripper:
            raise ValueError(
                f"checkpoint gripper {self.gripper!r} differs from its preprocess config's gripper {self.preprocess.gripper!r}"
            )
        if self.target_mean is not None:
            self.target_mean = [float(v) for v in self.target_mean]
            if len(self.target_mean) != 6:
                raise ValueError(f"target_mean needs 6 values [Fx..Tz], got {len(self.target_mean)}")
        if self.residual_cov is not None:
            cov = [[float(v) for v in row] for row in self.residual_cov]
            if len(cov) != 6 or any(len(r) != 6 for r in cov):
                raise ValueError("residual_cov must be 6x6")
            self.residual_cov = cov
        if self.image_stats is not None:
            if not isinstance(self.image_stats, Mapping):
                raise ValueError(f"image_stats must be a mapping or None, got {type(self.image_stats).__name__}")
            self.image_stats = ImageStats.from_dict(self.image_stats).to_dict()  # validated, plain values

    def to_dict(self) -> dict[str, object]:
        """Plain values only (safe for ``weights_only=True`` and JSON)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["preprocess"] = self.preprocess.to_dict()
        d["config"] = dict(self.config)
        d["image_stats"] = copy.deepcopy(self.image_stats)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, object]) -> "CheckpointMeta":
        """Inverse of :meth:`to_dict`; unknown keys raise ValueError naming them (a missing
        ``image_stats``, as in files written before the image check, reads as None)."""
        check_known_keys("checkpoint meta", d, dataclass_keys(cls))
        kw = dict(d)
        pre = kw.get("preprocess")
        if isinstance(pre, Mapping):
            kw["preprocess"] = PreprocessConfig.from_dict(dict(pre))
        return cls(**kw)  # type: ignore[arg-type]

    @classmethod
    def authors_defaults(cls, gripper: str = "tendon") -> "CheckpointMeta":
        """The meta of the authors' released model for ``gripper`` (``source="authors"``)."""
        if gripper not in AUTHORS_DEFAULTS:
            raise ValueError(f"gripper must be one of {GRIPPERS}, got {gripper!r}")
        a = AUTHORS_DEFAULTS[gripper]
        return cls(
            gripper=gripper,
            preprocess=PreprocessConfig(gripper=gripper),
            dropout=float(a["dropout"]),  # type: ignore[arg-type]
            loss_weight_c=float(a["loss_weight_c"]),  # type: ignore[arg-type]
            target_mean=None,
            residual_cov=None,
            library_version=library_version(),
            config={"authors_config": a["config_name"]},
            source="authors",
        )


def save_checkpoint(
    path: str | os.PathLike[str], model: VFTSNet, meta: CheckpointMeta, optimizer_state: dict | None = None
) -> None:
    """Write weights, meta and (optionally) the optimizer state to ``path`` in one file.

    The file is written to a temporary name and renamed, so a crash never leaves a half file.
    """
    if not isinstance(model, VFTSNet):
        raise TypeError(f"save_checkpoint expects a VFTSNet, got {type(model).__name__}")
    if abs(model.dropout - float(meta.dropout)) > 1e-12:
        raise ValueError(f"meta.dropout {meta.dropout} differs from the model's dropout {model.dropout}")
    payload = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "meta": meta.to_dict(),
        "optimizer": optimizer_state,
    }
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, p)


def _read(path: str | os.PathLike[str]) -> object:
    return read_weights_file(path, "checkpoint")


def _is_ours(obj: object) -> bool:
    return isinstance(obj, Mapping) and obj.get("format") == FORMAT_NAME


def load_checkpoint(path: str | os.PathLike[str], gripper: str | None = None) -> tuple[VFTSNet, CheckpointMeta]:
    """Load a checkpoint (this library's format, or an authors' plain state_dict) on the CPU.

    Args:
        path: the file.
        gripper: for an authors' state_dict, which released model it is (``"tendon"`` when None);
            for this library's files it must be None or equal to the stored gripper.

    Returns:
        ``(model, meta)``; the model is in eval mode. For an authors' file, ``meta`` holds the released
        model's defaults and ``meta.source == "authors"``.

    Raises:
        FileNotFoundError: no such file.
        ValueError: the file is unreadable ("not a readable checkpoint"), of an unknown format
            version, or its keys/shapes do not match VFTS-Net (the message names the file).
    """
    obj = _read(path)
    src = str(path)
    if _is_ours(obj):
        assert isinstance(obj, Mapping)
        version = obj.get("format_version")
        if version != FORMAT_VERSION:
            raise ValueError(f"checkpoint {src!r} has format_version {version!r}; this library reads {FORMAT_VERSION}")
        try:
            meta = CheckpointMeta.from_dict(obj["meta"])  # type: ignore[arg-type]
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"checkpoint {src!r} has invalid meta: {exc}") from exc
        if gripper is not None and gripper != meta.gripper:
            raise ValueError(f"checkpoint {src!r} is for the {meta.gripper!r} gripper, not {gripper!r}")
        state = obj.get("state_dict")
    elif isinstance(obj, Mapping):
        meta = CheckpointMeta.authors_defaults(gripper or "tendon")
        state = obj
    else:
        raise ValueError(f"checkpoint {src!r} holds a {type(obj).__name__}, not a state_dict or a vfts checkpoint")
    model = VFTSNet(dropout=meta.dropout)
    load_state_dict_compat(model, state, src)  # type: ignore[arg-type]
    model.eval()
    return model, meta


def load_optimizer_state(path: str | os.PathLike[str]) -> dict | None:
    """The optimizer state saved with the checkpoint (to resume training), or None (also for authors' files)."""
    obj = _read(path)
    if not _is_ours(obj):
        return None
    opt = obj.get("optimizer")  # type: ignore[union-attr]
    return None if opt is None else dict(opt)
