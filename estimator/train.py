"""Train VFTS-Net (or the Effort Baseline) the way the paper did, with model selection on validation.

Run::

    python -m estimator.train --config estimator/configs/vfts_tendon.yaml \\
        --set data_roots='[data/final_dataset_held_out_tasks]' --set pretrained=resnet18-f37072fd.pth

or from Python: ``train(load_config(path, {"iterations": 1000}))`` -> :class:`TrainResult`.

What it does (paper Section IV and the authors' training code):

- loss ``mse(F_hat, F) + c * mse(T_hat, T)`` (:func:`wrench_loss`; mean squared error over each
  3-component block, as the authors), ``c`` from the config or ``std(|F|) / std(|T|)`` of the
  training set; Adam with a constant learning rate;
- colour jitter on the training images only, optional horizontal flip (p=0.5, Fy, Tx, Tz negated);
- an iteration-based loop over an endless stream of shuffled epochs (:class:`EpochBatchSampler`),
  sharded by rank under DDP; everything seeded (weights, sampler, augmentation, workers);
- validation every ``val_every`` iterations and at the end, on the *validation* split (a split
  folder, or held-out training sessions), never the test split; ``best.pt`` keeps the weights
  with the lowest validation loss and ``last.pt`` the latest ones with the optimizer state
  (``resume``). The checkpoint meta carries the gripper, the preprocessing, c, the training
  target mean and the 6x6 covariance of the validation residuals ``pred - true`` at that step,
  and statistics of a seeded sample of the raw training frames (at most
  :data:`IMAGE_STATS_MAX_IMAGES`, mirrored too when ``hflip``) for the live image check
  (:mod:`estimator.image_check`); computed once per run with its own RNG, so they do not
  change the training;
- ``metrics.csv`` (and TensorBoard when the ``tensorboard`` package is installed), a text
  progress bar on stderr, ``config.yaml`` in the output folder;
- DDP when started by ``torchrun`` (``WORLD_SIZE > 1``): nccl on CUDA, gloo on the CPU; only
  rank 0 validates and writes. ``amp: true`` uses ``torch.autocast`` + ``GradScaler`` on CUDA.

Output folder layout: ``best.pt``, ``last.pt``, ``metrics.csv``, ``config.yaml``, ``tb/``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import random
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from robot_io.validation import check_output_dir

from .config import TrainConfig, learning_rate_at, load_config, parse_override, resolve_config
from .metrics import evaluate_arrays, residual_covariance

__all__ = [
    "TrainResult",
    "wrench_loss",
    "EpochBatchSampler",
    "TrainAugment",
    "train",
    "main",
    "METRICS_COLUMNS",
    "IMAGE_STATS_MAX_IMAGES",
    "image_stats_of",
]

#: At most this many training frames are read for the image-check statistics (a few hundred
#: spread over the sessions are plenty; reading them takes well under a second per hundred).
IMAGE_STATS_MAX_IMAGES = 256

#: Columns of ``metrics.csv``. ``f_mse``/``t_mse``/``val_rmse_*`` are validation values (empty on
#: rows written only for the training loss); ``time`` is wall seconds since the run (re)started.
METRICS_COLUMNS: tuple[str, ...] = (
    "iteration", "train_loss", "val_loss", "f_mse", "t_mse", "lr", "time", "val_rmse_f", "val_rmse_t",
)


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


class EpochBatchSampler:
    """The batches of one shuffled epoch, for one rank (a DistributedSampler-like shard).

    The permutation of ``range(n)`` depends only on ``(seed, epoch)``; it is padded by wrapping
    to a multiple of ``world_size`` and rank ``r`` takes every ``world_size``-th index from ``r``.
    Incomplete last batches are dropped. ``start_batch`` skips the first batches (to resume in
    the middle of an epoch). Chained over epochs 0, 1, 2, ... it is the endless shuffled stream
    of the training loop; :meth:`batches_per_epoch` converts steps to (epoch, batch).
    """

    def __init__(self, n: int, batch_size: int, seed: int = 0, epoch: int = 0, rank: int = 0,
                 world_size: int = 1, start_batch: int = 0) -> None:
        if n < 1:
            raise ValueError("the training set is empty")
        if not 0 <= rank < world_size:
            raise ValueError(f"rank {rank} must be in [0, world_size={world_size})")
        self.n, self.batch_size, self.seed, self.epoch = int(n), int(batch_size), int(seed), int(epoch)
        self.rank, self.world_size, self.start_batch = int(rank), int(world_size), int(start_batch)
        if self.batches_per_epoch(self.n, self.batch_size, self.world_size) < 1:
            raise ValueError(
                f"the training set has {n} samples, fewer than batch_size {batch_size} x {world_size} process(es)"
            )

    @staticmethod
    def batches_per_epoch(n: int, batch_size: int, world_size: int = 1) -> int:
        """Number of full batches each rank gets per epoch."""
        per_rank = math.ceil(n / world_size)
        return per_rank // batch_size

    def indices(self) -> list[int]:
        """This rank's indices of the epoch, in order (before batching)."""
        g = torch.Generator().manual_seed(self.seed * 1_000_003 + self.epoch)
        perm = torch.randperm(self.n, generator=g).tolist()
        total = math.ceil(self.n / self.world_size) * self.world_size
        perm = (perm * math.ceil(total / self.n))[:total]
        return perm[self.rank :: self.world_size]

    def __iter__(self) -> Iterator[list[int]]:
        idx = self.indices()
        b = self.batch_size
        for i in range(self.start_batch, len(self)):
            yield idx[i * b : (i + 1) * b]

    def __len__(self) -> int:
        return self.batches_per_epoch(self.n, self.batch_size, self.world_size)


class TrainAugment:
    """Training augmentation ``(image, wrench, generator) -> (image, wrench)``: colour jitter, then
    (when ``hflip``) a horizontal flip with p=0.5 that negates Fy, Tx and Tz."""

    def __init__(self, jitter: Any | None, hflip: bool = False) -> None:
        self.jitter = jitter
        self.hflip = bool(hflip)

    def __call__(self, image: torch.Tensor, wrench: torch.Tensor, generator: torch.Generator | None = None):
        from .augment import hflip as _hflip

        if self.jitter is not None:
            image = self.jitter(image, generator)
        if self.hflip and float(torch.rand(1, generator=generator)) < 0.5:
            image, wrench = _hflip(image, wrench)
        return image, wrench

    def __repr__(self) -> str:
        return f"TrainAugment(jitter={self.jitter!r}, hflip={self.hflip})"


@dataclass
class TrainResult:
    """What :func:`train` returns.

    Attributes:
        best_val_loss: the lowest validation loss seen (``inf`` if no validation ran).
        best_step: the iteration of ``best.pt``.
        step: the last iteration done.
        output_dir, best_path, last_path, metrics_path: where the files are (rank 0 writes them).
        loss_weight_c: the c used.
        history: one dict per metrics.csv row (keys :data:`METRICS_COLUMNS`).
        n_train, n_val: samples in the training and validation sets.
        skipped: training samples the data loader skipped (unreadable files).
        weights_sha256: digest of this process's final model weights (every rank computes its
            own: under DDP they must agree; :func:`weights_digest` of a state_dict gives the same).
    """

    best_val_loss: float
    best_step: int
    step: int
    output_dir: Path
    best_path: Path
    last_path: Path
    metrics_path: Path
    loss_weight_c: float
    history: list[dict[str, Any]] = field(default_factory=list)
    n_train: int = 0
    n_val: int = 0
    skipped: int = 0
    weights_sha256: str = ""


def weights_digest(state_dict: Mapping[str, torch.Tensor]) -> str:
    """SHA-256 of a state_dict's tensors (names and float32 bytes, in key order): equal digests
    mean bit-identical weights, e.g. on every rank of a DDP run and in its checkpoint."""
    import hashlib

    h = hashlib.sha256()
    for name, tensor in state_dict.items():
        h.update(name.encode())
        h.update(tensor.detach().to("cpu", torch.float32).contiguous().numpy().tobytes())
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------
# helpers


class _Progress:
    """A small text progress bar on stderr (a line per ``log_every`` when stderr is not a tty)."""

    def __init__(self, total: int, start: int, enabled: bool, log_every: int) -> None:
        self.total, self.start, self.enabled, self.log_every = total, start, enabled, log_every
        self.t0 = time.perf_counter()
        self.last_draw = 0.0
        self.tty = sys.stderr.isatty()

    def update(self, step: int, loss: float, extra: str = "") -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        done = step - self.start
        rate = done / max(now - self.t0, 1e-9)
        eta = (self.total - step) / rate if rate > 0 else float("inf")
        frac = step / self.total
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        text = f"[{bar}] {step}/{self.total} loss {loss:.4g} {rate:.2f} it/s eta {_fmt_time(eta)}{extra}"
        if self.tty:
            if now - self.last_draw >= 0.2 or step == self.total:
                sys.stderr.write("\r" + text + "\x1b[K")
                sys.stderr.flush()
                self.last_draw = now
        elif step % self.log_every == 0 or step == self.total:
            sys.stderr.write(text + "\n")
            sys.stderr.flush()

    def message(self, text: str) -> None:
        if self.enabled:
            sys.stderr.write(("\n" if self.tty else "") + text + "\n")
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _fmt_time(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(s)
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def _seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def _worker_init_fn(worker_id: int) -> None:
    # DataLoader seeds torch in each worker from its generator; seed numpy and random from it too.
    s = torch.initial_seed() % 2**32
    np.random.seed(s)
    random.seed(s)


def _resolve_device(name: str, local_rank: int) -> torch.device:
    if name == "cpu":
        return torch.device("cpu")
    if name == "cuda" or (name == "auto" and torch.cuda.is_available()):
        if not torch.cuda.is_available():
            raise RuntimeError("device: cuda was asked for but torch.cuda.is_available() is False")
        return torch.device("cuda", local_rank)
    return torch.device("cpu")


def _dist_env() -> tuple[int, int, int]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local = int(os.environ.get("LOCAL_RANK", str(rank)))
    return world, rank, local


class _MetricsLog:
    """metrics.csv (appending on resume) and, when importable, TensorBoard."""

    def __init__(self, out: Path, enabled: bool, append: bool) -> None:
        self.path = out / "metrics.csv"
        self.enabled = enabled
        self.rows: list[dict[str, Any]] = []
        self.tb = None
        if not enabled:
            return
        fresh = not (append and self.path.is_file())
        self.fh = open(self.path, "w" if fresh else "a", newline="", encoding="utf-8")
        self.writer = csv.DictWriter(self.fh, fieldnames=list(METRICS_COLUMNS))
        if fresh:
            self.writer.writeheader()
        try:  # needs the optional `tensorboard` package
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(log_dir=str(out / "tb"))
        except Exception:
            self.tb = None

    def write(self, row: dict[str, Any]) -> None:
        full = {k: row.get(k, "") for k in METRICS_COLUMNS}
        self.rows.append(full)
        if not self.enabled:
            return
        self.writer.writerow({k: ("" if v is None else v) for k, v in full.items()})
        self.fh.flush()
        if self.tb is not None:
            step = int(row["iteration"])
            for k in ("train_loss", "val_loss", "f_mse", "t_mse", "lr", "val_rmse_f", "val_rmse_t"):
                v = row.get(k)
                if v not in (None, ""):
                    self.tb.add_scalar(("val/" if k != "train_loss" and k != "lr" else "train/") + k, float(v), step)

    def close(self) -> None:
        if self.enabled:
            self.fh.close()
            if self.tb is not None:
                self.tb.close()


def _batch_input(batch: dict[str, Any], model_kind: str, device: torch.device) -> torch.Tensor:
    key = "efforts" if model_kind == "effort_mlp" else "image"
    return batch[key].to(device, non_blocking=True).float()


@torch.no_grad()
def predict_loader(model: nn.Module, loader: Any, model_kind: str, device: torch.device,
                   amp: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(pred, true)`` (N, 6) float64 of ``model`` (put in eval mode) over ``loader``, each
    sample once: an unreadable sample (which the dataset replaced by its neighbour) is left out,
    so it never counts twice in the validation loss or the residual covariance."""
    from .data import first_of_each

    model.eval()
    preds, trues, used = [], [], []
    for batch in loader:
        x = _batch_input(batch, model_kind, device)
        with torch.autocast(device.type, dtype=torch.float16, enabled=amp and device.type == "cuda"):
            out = model(x)
        preds.append(out.float().cpu().numpy().astype(np.float64))
        trues.append(batch["wrench"].numpy().astype(np.float64))
        used.extend(batch["sample_index"].tolist() if "sample_index" in batch else
                    range(len(used), len(used) + len(out)))
    if not preds:
        return np.zeros((0, 6)), np.zeros((0, 6))
    keep = first_of_each(used)
    return np.concatenate(preds)[keep], np.concatenate(trues)[keep]


def _build_model(cfg: TrainConfig) -> nn.Module:
    if cfg.model == "effort_mlp":
        from .effort_baseline import EffortMLP

        return EffortMLP()
    from .model import VFTSNet

    if cfg.pretrained:
        return VFTSNet.from_torchvision_backbone(cfg.pretrained, dropout=float(cfg.dropout))
    return VFTSNet(dropout=float(cfg.dropout))


def _save(path: Path, model: nn.Module, cfg: TrainConfig, *, step: int, val_loss: float | None, c: float,
          target_mean: np.ndarray, residual_cov: np.ndarray | None, extra: dict[str, Any],
          optimizer_state: dict[str, Any] | None, image_stats: dict[str, Any] | None = None) -> None:
    config_blob = {"train_config": cfg.to_dict(), **extra}
    if cfg.model == "effort_mlp":
        from .checkpoint import library_version
        from .effort_baseline import save_effort_checkpoint

        meta = {
            "gripper": cfg.gripper, "loss_weight_c": float(c), "target_mean": target_mean.tolist(),
            "residual_cov": None if residual_cov is None else residual_cov.tolist(),
            "library_version": library_version(), "step": int(step),
            "val_loss": None if val_loss is None else float(val_loss), "config": config_blob,
            "source": "vfts-skills",
        }
        save_effort_checkpoint(path, model, meta, optimizer_state)  # type: ignore[arg-type]
        return
    from .checkpoint import CheckpointMeta, library_version, save_checkpoint

    meta = CheckpointMeta(
        gripper=cfg.gripper, preprocess=cfg.preprocess_config(), dropout=float(cfg.dropout),
        loss_weight_c=float(c), target_mean=target_mean.tolist(),
        residual_cov=None if residual_cov is None else residual_cov.tolist(),
        library_version=library_version(), step=int(step),
        val_loss=None if val_loss is None else float(val_loss), config=config_blob, image_stats=image_stats,
    )
    save_checkpoint(path, model, meta, optimizer_state)  # type: ignore[arg-type]


def image_stats_of(samples: Sequence[Any], seed: int, hflip: bool = False,
                   max_images: int = IMAGE_STATS_MAX_IMAGES) -> tuple[dict[str, Any] | None, int]:
    """Image-check statistics (:meth:`~estimator.image_check.ImageStats.to_dict`) of the raw
    camera frames of a seeded sample of ``samples``, and how many frames were read.

    At most ``max_images`` samples are drawn without replacement with their own generator
    (``numpy.random.default_rng(seed)``; the global RNGs are untouched, so training is not
    changed). Frames are read as the dataset reads them (``cv2.imread``, BGR uint8), before
    any preprocessing or augmentation; with ``hflip`` each frame's mirror image is added too,
    since the model is trained on flipped frames. Unreadable or too small frames are skipped;
    ``(None, 0)`` when none is readable.
    """
    import cv2

    from .image_check import ImageCheckConfig, ImageStats

    if not samples or max_images < 1:
        return None, 0
    rng = np.random.default_rng(int(seed))
    picked = rng.choice(len(samples), size=min(len(samples), int(max_images)), replace=False)
    thumb_w, thumb_h = ImageCheckConfig().thumb_size
    images: list[np.ndarray] = []
    n_read = 0
    for i in np.sort(picked):
        image = cv2.imread(str(samples[int(i)].image_path), cv2.IMREAD_COLOR)
        if image is None or image.ndim != 3 or image.shape[1] < thumb_w or image.shape[0] < thumb_h:
            continue
        n_read += 1
        images.append(image)
        if hflip:
            images.append(cv2.flip(image, 1))
    if not images:
        return None, 0
    return ImageStats.from_images(images).to_dict(), n_read


def _load_resume(path: str, cfg: TrainConfig, model: nn.Module) -> tuple[int, dict[str, Any], dict[str, Any] | None]:
    """Load weights from ``path`` into ``model``; return (step, meta.config, optimizer_state)."""
    if cfg.model == "effort_mlp":
        from .effort_baseline import load_effort_checkpoint
        from .resnet import read_weights_file

        loaded, meta = load_effort_checkpoint(path)
        blob = read_weights_file(path, "resume checkpoint")
        opt = blob.get("optimizer_state") if isinstance(blob, dict) else None
        step, mconf, gripper = int(meta.get("step", 0)), dict(meta.get("config") or {}), meta.get("gripper")
    else:
        from .checkpoint import load_checkpoint, load_optimizer_state

        loaded, m = load_checkpoint(path)
        opt = load_optimizer_state(path)
        step, mconf, gripper = int(m.step), dict(m.config), m.gripper
        if abs(m.dropout - float(cfg.dropout)) > 1e-12:
            raise ValueError(f"resume: {path!r} was trained with dropout {m.dropout}, the config says {cfg.dropout}")
    if gripper is not None and gripper != cfg.gripper:
        raise ValueError(f"resume: {path!r} is for the {gripper!r} gripper, the config says {cfg.gripper!r}")
    model.load_state_dict(loaded.state_dict())
    return step, mconf, opt


def _make_loader(dataset: Any, batch_sampler: Any, cfg: TrainConfig, seed: int, pin: bool) -> Any:
    from torch.utils.data import DataLoader

    return DataLoader(
        dataset,
        batch_sampler=batch_sampler,
        num_workers=cfg.workers,
        worker_init_fn=_worker_init_fn if cfg.workers > 0 else None,
        generator=torch.Generator().manual_seed(seed),
        pin_memory=pin,
    )


def _val_loader(dataset: Any, cfg: TrainConfig, pin: bool) -> Any:
    from torch.utils.data import DataLoader

    return DataLoader(dataset, batch_size=cfg.val_batch_size, shuffle=False, num_workers=cfg.workers,
                      worker_init_fn=_worker_init_fn if cfg.workers > 0 else None, pin_memory=pin)


#: Largest share of the training split's samples that validation may take when it holds out
#: whole sessions (``val_split: null``); more leaves too little to train on.
MAX_VAL_SHARE = 0.5


def _split_samples(cfg: TrainConfig) -> tuple[list[Any], list[Any], str]:
    from .data import scan_dataset, split_by_session

    if not cfg.data_roots:
        raise ValueError("data_roots is empty: give at least one dataset root (--set data_roots='[path]')")
    train_index = scan_dataset(cfg.data_roots, cfg.train_split, tolerance=cfg.pair_tolerance)
    if cfg.val_split is None:
        hint = (f"record more sessions, or move some sessions to a 'val' folder beside '{cfg.train_split}' and "
                "set val_split: val")
        try:
            train_samples, val_samples = split_by_session(train_index, val_fraction=cfg.val_fraction, seed=cfg.seed)
        except ValueError as exc:
            raise ValueError(f"cannot hold out validation sessions from split {cfg.train_split!r}: "
                             f"{str(exc).split(';')[0]}; {hint}") from exc
        n_sessions = len({s.session for s in train_index.samples})
        n_val_sessions = len({s.session for s in val_samples})
        share = len(val_samples) / max(1, len(train_index.samples))
        if share > MAX_VAL_SHARE:
            raise ValueError(
                f"holding out whole sessions for validation would leave too little to train on: {n_val_sessions} "
                f"of {n_sessions} '{cfg.train_split}' sessions, {share:.0%} of the samples (val_fraction "
                f"{cfg.val_fraction:g} asks for {cfg.val_fraction:.0%}); {hint}")
        how = (f"{n_val_sessions} of {n_sessions} '{cfg.train_split}' sessions, {share:.0%} of its samples, held out "
               f"for val_fraction {cfg.val_fraction:g} (seed {cfg.seed})")
    else:
        try:
            val_index = scan_dataset(cfg.data_roots, cfg.val_split, tolerance=cfg.pair_tolerance)
        except (FileNotFoundError, ValueError) as exc:
            raise ValueError(
                f"validation split {cfg.val_split!r} could not be read ({exc}); set val_split: null to hold out "
                f"val_fraction of the training sessions instead"
            ) from exc
        train_samples, val_samples = list(train_index.samples), list(val_index.samples)
        how = f"split '{cfg.val_split}'"
    if not train_samples:
        raise ValueError(f"no training samples in split {cfg.train_split!r} under {cfg.data_roots}")
    if not val_samples:
        raise ValueError(f"no validation samples ({how}) under {cfg.data_roots}")
    train_sessions = {s.session for s in train_samples}
    overlap = train_sessions & {s.session for s in val_samples}
    if cfg.val_split is None and overlap:
        raise AssertionError(f"sessions in both training and validation sets: {sorted(overlap)[:5]}")
    return list(train_samples), list(val_samples), how


def check_inputs(cfg: TrainConfig) -> None:
    """What ``vfts-train`` checks before it starts: the data roots and splits hold samples and
    the output folder is writable. Raises FileNotFoundError or ValueError naming the problem
    (the same errors :func:`train` raises later)."""
    _split_samples(cfg)
    if _dist_env()[1] == 0:
        check_output_dir(cfg.output_dir, "output_dir")


# ---------------------------------------------------------------------------------------------


def train(config: TrainConfig | str | os.PathLike[str], overrides: dict[str, Any] | None = None) -> TrainResult:
    """Train a model as ``config`` says and return a :class:`TrainResult`.

    ``config`` is a :class:`~estimator.config.TrainConfig` or a YAML path (with ``overrides``).
    Under ``torchrun`` every rank calls this; rank 0 validates and writes the files.
    """
    cfg = config if isinstance(config, TrainConfig) else load_config(config, overrides)
    if isinstance(config, TrainConfig) and overrides:
        cfg = config.replace(**overrides)
    from .data import FTDataset, loss_weight_c as compute_c, wrench_array

    world, rank, local_rank = _dist_env()
    distributed = world > 1
    device = _resolve_device(cfg.device, local_rank if distributed else 0)
    if distributed:
        import torch.distributed as dist

        if not dist.is_initialized():
            dist.init_process_group(backend="nccl" if device.type == "cuda" else "gloo")
        if device.type == "cuda":
            torch.cuda.set_device(device)
    is_main = rank == 0
    use_amp = bool(cfg.amp) and device.type == "cuda"
    pin = device.type == "cuda"

    out = Path(cfg.output_dir)
    if is_main:
        check_output_dir(out, "output_dir")
        (out / "config.yaml").write_text(cfg.to_yaml(), encoding="utf-8")
    progress = _Progress(cfg.iterations, 0, bool(cfg.progress) and is_main, cfg.log_every)
    if cfg.amp and not use_amp:
        progress.message("amp: true is ignored on the CPU (mixed precision runs on CUDA only)")

    _seed_everything(cfg.seed)
    train_samples, val_samples, val_how = _split_samples(cfg)
    train_w = wrench_array(train_samples)
    c = float(cfg.loss_weight_c) if cfg.loss_weight_c is not None else float(compute_c(train_w))
    if not (math.isfinite(c) and c > 0):
        raise ValueError(f"loss weight c computed from the training set is {c}; set loss_weight_c in the config")
    target_mean = train_w.mean(axis=0)

    want_efforts = cfg.model == "effort_mlp"
    images = cfg.model == "vfts"
    transform = _transform_for(cfg) if images else _no_image
    augment = TrainAugment(_jitter_for(cfg), cfg.hflip) if images else None
    train_ds = FTDataset(train_samples, transform=transform, augment=augment, seed=cfg.seed, with_efforts=want_efforts,
                         with_images=images)
    val_ds = FTDataset(val_samples, transform=transform, augment=None, seed=cfg.seed, with_efforts=want_efforts,
                       with_images=images)
    progress.message(
        f"training {cfg.model} ({cfg.gripper}) on {len(train_samples)} samples, validating on "
        f"{len(val_samples)} ({val_how}); c = {c:.6g}; device {device}" + (f"; {world} processes" if distributed else "")
    )
    image_stats: dict[str, Any] | None = None
    if cfg.model == "vfts" and is_main:
        image_stats, n_stats = image_stats_of(train_samples, cfg.seed, hflip=bool(cfg.hflip))
        progress.message(
            f"image-check statistics from {n_stats} training frames" if image_stats is not None
            else "no readable training frame for the image-check statistics: "
            "the live sensor will use the absolute check"
        )

    model = _build_model(cfg)
    if cfg.model == "vfts":
        progress.message(
            f"backbone: ImageNet weights from {cfg.pretrained}" if cfg.pretrained else
            "backbone: random initialization (pretrained: null). The paper fine-tuned from ImageNet: set "
            "pretrained to a local torchvision resnet18 file (resnet18-f37072fd.pth from torchvision's "
            "model zoo; nothing is downloaded here)")
    if want_efforts:
        eff = _efforts_of(train_samples)
        if np.isnan(eff).all(axis=0).any():
            missing = [n for n, m in zip(("lift", "arm", "roll", "pitch", "yaw", "gripper"), np.isnan(eff).all(axis=0)) if m]
            raise ValueError(f"the training samples have no {', '.join(missing)} effort (no robot_state files?): "
                             "the Effort Baseline needs robot states")
        model.set_input_stats(np.nanmean(eff, axis=0), np.nanstd(eff, axis=0))  # type: ignore[operator]
    model.to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay)
    scaler = torch.amp.GradScaler("cuda", enabled=use_amp)

    start_step, best_val, best_step = 0, math.inf, 0
    if cfg.resume:
        start_step, mconf, opt_state = _load_resume(cfg.resume, cfg, model)
        best_val = float(mconf.get("best_val_loss", math.inf))
        best_step = int(mconf.get("best_step", 0))
        if opt_state is not None:
            optimizer.load_state_dict(opt_state["optimizer"])
            if opt_state.get("scaler") and use_amp:
                scaler.load_state_dict(opt_state["scaler"])
            if opt_state.get("torch_rng") is not None:
                torch.set_rng_state(opt_state["torch_rng"])
        progress.message(f"resumed from {cfg.resume} at iteration {start_step}")
    progress.start = start_step

    net: nn.Module = model
    if distributed:
        from torch.nn.parallel import DistributedDataParallel as DDP

        net = DDP(model, device_ids=[device.index] if device.type == "cuda" else None)

    log = _MetricsLog(out, is_main, append=bool(cfg.resume))
    val_loader = _val_loader(val_ds, cfg, pin)
    best_path, last_path = out / "best.pt", out / "last.pt"
    t_start = time.perf_counter()

    def run_validation(step: int, train_loss: float | None) -> None:
        nonlocal best_val, best_step
        if distributed:
            # DDP keeps the parameters equal but each rank's last forward updated its own
            # BatchNorm statistics; take rank 0's (what it saves), as DDP's next forward would
            import torch.distributed as dist

            for buf in model.buffers():
                dist.broadcast(buf, 0)
        if is_main:
            pred, true = predict_loader(model, val_loader, cfg.model, device, use_amp)
            m = evaluate_arrays(pred, true)
            val_loss = m["f_mse"] + c * m["t_mse"]
            cov = residual_covariance(pred, true)
            row = {"iteration": step, "train_loss": train_loss, "val_loss": val_loss, "f_mse": m["f_mse"],
                   "t_mse": m["t_mse"], "lr": optimizer.param_groups[0]["lr"],
                   "time": round(time.perf_counter() - t_start, 3), "val_rmse_f": m["rmse_f"], "val_rmse_t": m["rmse_t"]}
            log.write(row)
            improved = val_loss < best_val
            if improved:
                best_val, best_step = float(val_loss), step
            extra = {"best_val_loss": best_val, "best_step": best_step, "n_train": len(train_samples),
                     "n_val": len(val_samples), "val": val_how, "val_rmse_f": m["rmse_f"], "val_rmse_t": m["rmse_t"]}
            if improved:
                _save(best_path, model, cfg, step=step, val_loss=val_loss, c=c, target_mean=target_mean,
                      residual_cov=cov, extra=extra, optimizer_state=None, image_stats=image_stats)
            opt_state = {"optimizer": optimizer.state_dict(), "scaler": scaler.state_dict() if use_amp else None,
                         "torch_rng": torch.get_rng_state()}
            _save(last_path, model, cfg, step=step, val_loss=val_loss, c=c, target_mean=target_mean,
                  residual_cov=cov, extra=extra, optimizer_state=opt_state, image_stats=image_stats)
            progress.message(
                f"iteration {step}: val loss {val_loss:.5g} (RMSE_F {m['rmse_f']:.4g} N, RMSE_T {m['rmse_t']:.4g} N·m)"
                + (" best" if improved else f"; best {best_val:.5g} at {best_step}")
            )
        if distributed:
            import torch.distributed as dist

            dist.barrier()
        model.train()

    bpe = EpochBatchSampler.batches_per_epoch(len(train_ds), cfg.batch_size, world)
    if bpe < 1:
        raise ValueError(f"the training set has {len(train_ds)} samples, fewer than batch_size {cfg.batch_size} x {world}")
    step = start_step
    epoch, start_batch = divmod(step, bpe)
    run_sum, run_n = 0.0, 0
    epoch_skipped: set[str] = set()  # unreadable training files, from the batches (workers included)
    reported: set[str] = set()
    model.train()
    try:
        while step < cfg.iterations:
            train_ds.set_epoch(epoch)
            sampler = EpochBatchSampler(len(train_ds), cfg.batch_size, cfg.seed, epoch, rank, world, start_batch)
            loader = _make_loader(train_ds, sampler, cfg, cfg.seed * 7919 + epoch * 31 + rank, pin)
            for batch in loader:
                for entry in batch.get("skipped", ()):
                    epoch_skipped.update(p for p in entry.split(";") if p)
                x = _batch_input(batch, cfg.model, device)
                y = batch["wrench"].to(device, non_blocking=True).float()
                with torch.autocast(device.type, dtype=torch.float16, enabled=use_amp):
                    out_ = net(x)
                loss, f_mse, t_mse = wrench_loss(out_, y, c)
                if not torch.isfinite(loss):
                    raise FloatingPointError(f"the training loss is {loss.item()} at iteration {step + 1}")
                optimizer.zero_grad(set_to_none=True)
                scaler.scale(loss).backward()
                for group in optimizer.param_groups:
                    group["lr"] = learning_rate_at(cfg, step)
                scaler.step(optimizer)
                scaler.update()
                step += 1
                run_sum += float(loss.detach())
                run_n += 1
                progress.update(step, run_sum / run_n)
                if step % cfg.log_every == 0 and step % cfg.val_every != 0 and step != cfg.iterations:
                    log.write({"iteration": step, "train_loss": run_sum / run_n, "lr": optimizer.param_groups[0]["lr"],
                               "time": round(time.perf_counter() - t_start, 3)})
                    run_sum, run_n = 0.0, 0
                if step % cfg.val_every == 0 or step == cfg.iterations:
                    run_validation(step, run_sum / run_n if run_n else None)
                    run_sum, run_n = 0.0, 0
                if step >= cfg.iterations:
                    break
            if epoch_skipped - reported:
                new = sorted(epoch_skipped - reported)
                progress.message(f"epoch {epoch}: {len(new)} unreadable training sample(s) skipped: "
                                 + "; ".join(new[:5]) + (f"; and {len(new) - 5} more" if len(new) > 5 else ""))
                reported |= epoch_skipped
            epoch += 1
            start_batch = 0
        if start_step >= cfg.iterations and is_main and not last_path.is_file():
            run_validation(step, None)
    finally:
        progress.close()
        log.close()
    if distributed:
        import torch.distributed as dist

        dist.destroy_process_group()
    return TrainResult(
        best_val_loss=best_val, best_step=best_step, step=step, output_dir=out, best_path=best_path,
        last_path=last_path, metrics_path=log.path, loss_weight_c=c, history=list(log.rows),
        n_train=len(train_samples), n_val=len(val_samples), skipped=len(reported | epoch_skipped),
        weights_sha256=weights_digest(model.state_dict()),
    )


def _transform_for(cfg: TrainConfig) -> Any:
    import functools

    from .preprocess import preprocess

    return functools.partial(preprocess, cfg=cfg.preprocess_config())


def _jitter_for(cfg: TrainConfig) -> Any | None:
    from .augment import ColorJitter

    j = cfg.jitter
    if j.brightness == 0 and j.contrast == 0 and j.saturation == 0 and j.hue == 0:
        return None
    return ColorJitter(brightness=j.brightness, contrast=j.contrast, saturation=j.saturation, hue=j.hue)


def _efforts_of(samples: Sequence[Any]) -> np.ndarray:
    """The efforts (N, 6) of ``samples`` (NaN where missing), for the Effort Baseline's standardization."""
    from .data import efforts_from_state, read_robot_state

    rows = [efforts_from_state(read_robot_state(s.state_path) if s.state_path is not None else None) for s in samples]
    return np.stack(rows)


def _no_image(image: np.ndarray) -> torch.Tensor:
    """The Effort Baseline ignores the image: skip the preprocessing (an empty tensor)."""
    return torch.zeros(0)


def _parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    from .config import shipped_config_names

    ap = argparse.ArgumentParser(
        prog="vfts-train",
        description="Train VFTS-Net or the Effort Baseline (model selection on a validation split).",
        epilog=f"shipped configs, usable by name from any folder: {', '.join(shipped_config_names())}. "
               "A short run to try the pipeline: vfts-train --config vfts_synthetic "
               "--set data_roots='[data/synth_tendon]' --set iterations=50 --set output_dir=runs/try",
    )
    ap.add_argument("--config", required=True,
                    help="a shipped config's name (e.g. vfts_tendon) or a YAML file path")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key; VALUE is parsed as YAML (repeatable; dotted keys for jitter.*)")
    return ap.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point ``vfts-train``."""
    args = _parse_args(argv)
    try:
        overrides = dict(parse_override(s) for s in args.overrides)
        cfg = load_config(resolve_config(args.config), overrides)
        check_inputs(cfg)
    except (ValueError, FileNotFoundError) as exc:
        print(f"vfts-train: {exc}", file=sys.stderr)
        return 2
    result = train(cfg)
    if _dist_env()[1] == 0:
        print(f"best validation loss {result.best_val_loss:.6g} at iteration {result.best_step}; "
              f"checkpoints in {result.output_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
