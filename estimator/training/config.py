"""Training configuration: a validated dataclass loaded from YAML.

:func:`load_config` reads a YAML file with ``yaml.safe_load`` (then reads strings such as
``"1e-4"``, which YAML 1.1 leaves as text, as floats), applies overrides (``--set key=value`` on the command line, where the
value is parsed the same way, and
dotted keys reach into ``jitter`` and ``preprocess``: ``jitter.hue=0.1``) and validates the
result: an unknown key raises :class:`ValueError` naming it; a value of the wrong type or out of
range raises :class:`ValueError` naming the key, the value and what was expected.

The defaults are the paper's settings (Section IV; the authors' released
configs): ResNet-18, Adam, lr 1e-4, batch 4, 300k
iterations, loss ``mse(F) + c * mse(T)``, colour jitter brightness/contrast/saturation 0.5 and
hue 0, no flip, the bottom-centre crop of the gripper. Shipped configs are in
``estimator/configs/`` (:func:`shipped_config`).

Deliberate difference from the authors: the model is selected on a *validation* split
(``val_split``, or a held-out fraction of the training sessions), never on the test split.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from robot_io.util.config import ConfigBase, check_fields, read_yaml, yaml_load

__all__ = [
    "TrainConfig",
    "JitterConfig",
    "load_config",
    "config_from_dict",
    "parse_override",
    "apply_overrides",
    "shipped_config",
    "shipped_config_names",
    "CONFIG_DIR",
    "AUTHORS_LOSS_WEIGHT_C",
    "MODELS",
    "GRIPPERS",
    "DEVICES",
]

#: Folder of the shipped YAML configs (``estimator/configs/``, the package data of ``estimator``).
CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"
#: The authors' ``LOSS_RATIO`` per gripper (std(|F|) / std(|T|) of their training sets).
AUTHORS_LOSS_WEIGHT_C: dict[str, float] = {"tendon": 5.600968717041305, "pneumatic": 9.293692060212717}
MODELS: tuple[str, ...] = ("vfts", "effort_mlp")
GRIPPERS: tuple[str, ...] = ("tendon", "pneumatic")
DEVICES: tuple[str, ...] = ("auto", "cpu", "cuda")
#: Head dropout of the authors' final configs, per gripper (used when ``dropout`` is not given).
DEFAULT_DROPOUT: dict[str, float] = {"tendon": 0.0, "pneumatic": 0.25}


@dataclass(frozen=True)
class JitterConfig(ConfigBase):
    """Colour jitter of the training images (factors uniform in [1 - x, 1 + x]; hue in [-h, h])."""

    brightness: float = 0.5
    contrast: float = 0.5
    saturation: float = 0.5
    hue: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self)
        for f in fields(self):
            v = getattr(self, f.name)
            if float(v) < 0.0:
                raise ValueError(f"jitter.{f.name}: value {v!r} must be >= 0")
            object.__setattr__(self, f.name, float(v))
        if self.hue != 0.0:
            raise ValueError(
                f"jitter.hue: value {self.hue!r} is not supported (hue jitter is not implemented); the released "
                "model was trained with hue 0 (the authors' 'lighting' transform)"
            )


#: Learning-rate schedules of :attr:`TrainConfig.lr_schedule`.
LR_SCHEDULES: tuple[str, ...] = ("constant", "cosine")


def learning_rate_at(cfg: "TrainConfig", step: int) -> float:
    """The learning rate for optimizer step ``step`` (0-based) of ``cfg.iterations``."""
    if cfg.lr_schedule == "constant":
        return cfg.learning_rate
    frac = min(max(step / max(cfg.iterations, 1), 0.0), 1.0)
    return cfg.learning_rate * (0.05 + 0.95 * 0.5 * (1.0 + math.cos(math.pi * frac)))


@dataclass(frozen=True)
class TrainConfig(ConfigBase):
    """Everything :func:`estimator.cli.train.train` needs. Defaults are the paper's settings.

    Attributes:
        model: ``"vfts"`` (VFTS-Net, ResNet-18 on the image) or ``"effort_mlp"`` (the Effort Baseline).
        gripper: ``"tendon"`` or ``"pneumatic"``; picks the crop (``PreprocessConfig(gripper)``),
            the default dropout and the authors' c in the shipped configs.
        data_roots: dataset roots, each holding ``<split>/<session>/{cam,ft,robot_state}/``.
        train_split: split folder to train on.
        val_split: split folder for validation and model selection; None: hold out
            ``val_fraction`` of the training *sessions* (``split_by_session``). Never the test split.
        val_fraction: fraction of training sessions held out when ``val_split`` is None.
        test_split: the test split's name (used by evaluation only; training refuses to validate on it).
        pair_tolerance: max |t_image - t_ft| (s) when pairing files by timestamp.
        iterations: optimizer steps (paper: 300k).
        batch_size: samples per step and process (paper: 4).
        learning_rate: Adam learning rate (paper: 1e-4), constant unless ``lr_schedule`` says otherwise.
        lr_schedule: ``"constant"`` (the authors') or ``"cosine"``: from ``learning_rate`` down to
            5 % of it at the last iteration along half a cosine (:func:`learning_rate_at`); a
            short run on a CPU gets most of a long run's accuracy from the decay.
        weight_decay: Adam weight decay (authors: 0).
        dropout: head dropout; None: 0.0 for the tendon gripper, 0.25 for the pneumatic one.
        loss_weight_c: c in ``loss = mse(F) + c * mse(T)``; None: std(|F|)/std(|T|) of the
            training set (the authors' computation; their values are in :data:`AUTHORS_LOSS_WEIGHT_C`).
        jitter: colour jitter of training images (authors' "lighting": 0.5, 0.5, 0.5, hue 0).
        hflip: random horizontal flip with p=0.5, negating Fy, Tx, Tz (the paper mentions it; the
            authors' final config does not use it).
        pretrained: local torchvision resnet18 weights file for the ImageNet initialization; None:
            random initialization (nothing is ever downloaded).
        preprocess: extra :class:`~estimator.model.preprocess.PreprocessConfig` fields (the gripper comes
            from ``gripper``); empty: the released model's preprocessing.
        seed: seed of everything (weights, sampler, augmentation, session split).
        workers: DataLoader worker processes (0: load in the main process).
        val_every: validate (and checkpoint) every this many iterations, and at the end.
        val_batch_size: batch size of validation.
        log_every: write a training-loss row to metrics.csv every this many iterations.
        output_dir: folder for ``best.pt``, ``last.pt``, ``metrics.csv``, ``config.yaml``.
        amp: mixed precision (autocast + GradScaler); only on CUDA, ignored on the CPU.
        device: ``"auto"`` (CUDA when available), ``"cpu"`` or ``"cuda"``.
        resume: a ``last.pt`` to continue from (weights, optimizer, step); None: start fresh.
        progress: draw a text progress bar on stderr.
    """

    model: str = "vfts"
    gripper: str = "tendon"
    data_roots: list[str | os.PathLike[str]] = field(default_factory=list)
    train_split: str = "train"
    val_split: str | None = "val"
    val_fraction: float = 0.15
    test_split: str = "test"
    pair_tolerance: float = 0.05
    iterations: int = 300_000
    batch_size: int = 4
    learning_rate: float = 1e-4
    weight_decay: float = 0.0
    lr_schedule: str = "constant"
    dropout: float | None = None
    loss_weight_c: float | None = None
    jitter: JitterConfig = field(default_factory=JitterConfig)
    hflip: bool = False
    pretrained: str | None = None
    preprocess: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    workers: int = 0
    val_every: int = 5000
    val_batch_size: int = 16
    log_every: int = 100
    output_dir: str = "runs/vfts"
    amp: bool = False
    device: str = "auto"
    resume: str | None = None
    progress: bool = True

    def __post_init__(self) -> None:
        check_fields(self)
        if self.model not in MODELS:
            raise ValueError(f"model: value {self.model!r} is not one of {MODELS}")
        if self.gripper not in GRIPPERS:
            raise ValueError(f"gripper: value {self.gripper!r} is not one of {GRIPPERS}")
        if self.device not in DEVICES:
            raise ValueError(f"device: value {self.device!r} is not one of {DEVICES}")
        object.__setattr__(self, "data_roots", [os.fspath(r) for r in self.data_roots])
        for name in ("iterations", "batch_size", "val_every", "val_batch_size", "log_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: value {getattr(self, name)!r} must be >= 1")
        for name in ("seed", "workers"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: value {getattr(self, name)!r} must be >= 0")
        if not 0.0 < self.val_fraction < 1.0:
            raise ValueError(f"val_fraction: value {self.val_fraction!r} must be in (0, 1)")
        if self.pair_tolerance <= 0:
            raise ValueError(f"pair_tolerance: value {self.pair_tolerance!r} must be > 0 (s)")
        if self.learning_rate <= 0:
            raise ValueError(f"learning_rate: value {self.learning_rate!r} must be > 0")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"lr_schedule: value {self.lr_schedule!r} must be one of {', '.join(LR_SCHEDULES)}")
        if self.weight_decay < 0:
            raise ValueError(f"weight_decay: value {self.weight_decay!r} must be >= 0")
        if self.loss_weight_c is not None and self.loss_weight_c <= 0:
            raise ValueError(f"loss_weight_c: value {self.loss_weight_c!r} must be > 0 (or null to compute it)")
        dropout = DEFAULT_DROPOUT[self.gripper] if self.dropout is None else self.dropout
        if not 0.0 <= dropout < 1.0:
            raise ValueError(f"dropout: value {dropout!r} must be in [0, 1)")
        object.__setattr__(self, "dropout", float(dropout))
        for name in ("val_fraction", "pair_tolerance", "learning_rate", "weight_decay"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.loss_weight_c is not None:
            object.__setattr__(self, "loss_weight_c", float(self.loss_weight_c))
        if "gripper" in self.preprocess:
            raise ValueError("preprocess.gripper: set the top-level 'gripper' key instead")
        try:
            self.preprocess_config()
        except (TypeError, ValueError) as exc:
            raise ValueError(f"preprocess: {exc}") from exc
        if self.val_split is not None and self.val_split == self.test_split:
            raise ValueError(
                f"val_split: value {self.val_split!r} is the test split; select models on a validation "
                "split (or set val_split: null to hold out val_fraction of the training sessions)"
            )
        if self.train_split == self.test_split:
            raise ValueError(f"train_split: value {self.train_split!r} is the test split")

    def preprocess_config(self):  # -> PreprocessConfig (imported lazily: it pulls in torch)
        """The :class:`~estimator.model.preprocess.PreprocessConfig` of this run (crop per gripper)."""
        from estimator.model.preprocess import PreprocessConfig

        return PreprocessConfig.from_dict({"gripper": self.gripper, **self.preprocess})

    def resolved_loss_weight_c(self) -> float | None:
        """``loss_weight_c`` as given (None: computed from the training set by the trainer)."""
        return self.loss_weight_c

    def to_yaml(self) -> str:
        """The config as YAML text."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def replace(self, **changes: Any) -> "TrainConfig":
        """A copy with ``changes`` applied (validated)."""
        d = self.to_dict()
        d.update(changes)
        return config_from_dict(d)


def config_from_dict(data: dict[str, Any] | None) -> TrainConfig:
    """A validated :class:`TrainConfig` from a mapping (None: the defaults); unknown keys raise
    ValueError naming them (:func:`robot_io.util.config.from_dict`)."""
    return TrainConfig.from_dict({} if data is None else data)


def parse_override(text: str) -> tuple[str, Any]:
    """``"key=value"`` -> ``(key, yaml.safe_load(value))``; ``"lr"`` without ``=`` raises ValueError."""
    if not isinstance(text, str) or "=" not in text:
        raise ValueError(f"override {text!r} must look like key=value (e.g. iterations=1000)")
    key, _, raw = text.partition("=")
    key = key.strip()
    if not key:
        raise ValueError(f"override {text!r} has an empty key")
    try:
        value = yaml_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ValueError(f"override {text!r}: the value is not valid YAML: {exc}") from exc
    return key, value


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any] | None) -> dict[str, Any]:
    """A copy of ``data`` with ``overrides`` set; a dotted key ``a.b`` sets ``data['a']['b']``."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    for key, value in (overrides or {}).items():
        if "." in key:
            head, _, sub = key.partition(".")
            if head not in ("jitter", "preprocess"):
                raise ValueError(f"unknown config keys: {key} (only jitter.* and preprocess.* take dotted keys)")
            inner = out.get(head)
            inner = {} if inner is None else dict(inner)
            if not isinstance(inner, dict):
                raise ValueError(f"{head}: value {inner!r} is not a mapping, cannot set {key}")
            inner[sub] = value
            out[head] = inner
        else:
            out[key] = value
    return out


def load_config(path: str | os.PathLike[str] | None, overrides: dict[str, Any] | None = None) -> TrainConfig:
    """Read the YAML file at ``path`` (None: the defaults), apply ``overrides`` and validate.

    Relative ``data_roots`` / ``output_dir`` / ``pretrained`` / ``resume`` paths are kept as
    written (relative to the working directory, like the authors' configs).

    Raises:
        FileNotFoundError: no file at ``path``.
        ValueError: not YAML, not a mapping, unknown keys, wrong types or values (each named).
    """
    data = {} if path is None else read_yaml(path, "config")
    try:
        return config_from_dict(apply_overrides(data, overrides))
    except ValueError as exc:
        where = f" in {str(path)!r}" if path is not None else ""
        given = f" with overrides of {', '.join(overrides)}" if overrides else ""
        raise ValueError(f"invalid config{where}{given}: {exc}") from exc


def shipped_config_names() -> list[str]:
    """Names of the configs in ``estimator/configs/`` (without ``.yaml``)."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))


def resolve_config(name_or_path: str | os.PathLike[str]) -> Path:
    """The config file for ``name_or_path``: the path itself when a file is there, else the
    shipped config of that name (``"vfts_tendon"`` or ``"vfts_tendon.yaml"``), from any folder.

    Raises:
        FileNotFoundError: neither a file nor a shipped config's name (the shipped names listed).
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    if p.is_dir():
        raise FileNotFoundError(f"config file {str(p)!r} is a folder, not a file")
    shipped = CONFIG_DIR / f"{p.name.removesuffix('.yaml')}.yaml"
    if p.parent == Path(".") and shipped.is_file():
        return shipped
    raise FileNotFoundError(f"config file not found: {str(p)!r} (shipped configs, usable by name: "
                            f"{', '.join(shipped_config_names())})")


def shipped_config(name: str, overrides: dict[str, Any] | None = None) -> TrainConfig:
    """A shipped config by name (``"vfts_tendon"``, ``"vfts_pneumatic"``, ``"effort_baseline"``)."""
    p = CONFIG_DIR / f"{name.removesuffix('.yaml')}.yaml"
    if not p.is_file():
        raise ValueError(f"no shipped config {name!r}; available: {shipped_config_names()}")
    return load_config(p, overrides)
