"""The training loop: a model kind trained as the paper did, chosen on the validation split.

Iteration-based, seeded end to end (same seed, same weights, under DDP too); what the run does
and writes is described in ``docs/training.md``. The command line is ``vfts-train``
(:mod:`estimator.cli.train`).
"""

from __future__ import annotations

import math
import os
import random
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch
from torch import nn

from robot_io.util.validation import check_fresh_output_dir

from estimator.training.config import TrainConfig, learning_rate_at, load_config
from estimator.model.image_check import image_stats_of
from estimator.data.index import wrench_array
from estimator.data.loaders import EpochBatchSampler, make_train_loader, make_val_loader
from estimator.training.loss import loss_weight_c, wrench_loss
from estimator.evaluation.metrics import evaluate_arrays, residual_covariance
from estimator.training.kinds import ModelKind, model_kind
from estimator.training.validation_split import split_for_training
from estimator.data.torch_dataset import FTDataset, first_of_each
from estimator.training.log import MetricsLog, Progress, unreadable_line

__all__ = ["TrainResult", "check_inputs", "dist_env", "predict_loader", "train", "weights_digest"]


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


def _seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def _resolve_device(name: str, local_rank: int) -> torch.device:
    if name == "cpu":
        return torch.device("cpu")
    if name == "cuda" or (name == "auto" and torch.cuda.is_available()):
        if not torch.cuda.is_available():
            raise RuntimeError("device: cuda was asked for but torch.cuda.is_available() is False")
        return torch.device("cuda", local_rank)
    return torch.device("cpu")


def dist_env() -> tuple[int, int, int]:
    """``(world_size, rank, local_rank)`` from torchrun's environment (``(1, 0, 0)`` without it)."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local = int(os.environ.get("LOCAL_RANK", str(rank)))
    return world, rank, local


@torch.no_grad()
def predict_loader(model: nn.Module, loader: Any, kind: ModelKind, device: torch.device,
                   amp: bool = False, unreadable: set[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(pred, true)`` (N, 6) float64 of ``model`` (put in eval mode) over ``loader``, each
    sample once: an unreadable sample (which the dataset replaced by its neighbour) is left out,
    so it never counts twice in the validation loss or the residual covariance. ``kind`` says
    which batch entry the model reads; the unreadable files found (path and reason) are added to
    ``unreadable`` when it is given."""
    model.eval()
    preds, trues, used = [], [], []
    for batch in loader:
        if unreadable is not None:
            for entry in batch.get("skipped", ()):
                unreadable.update(p for p in entry.split(";") if p)
        x = kind.batch_input(batch, device)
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


def _load_resume(kind: ModelKind, path: str, cfg: TrainConfig,
                 model: nn.Module) -> tuple[int, dict[str, Any], dict[str, Any] | None]:
    """Load weights from ``path`` into ``model``; return (step, meta.config, optimizer_state)."""
    point = kind.load_for_resume(path, cfg)
    if point.gripper is not None and point.gripper != cfg.gripper:
        raise ValueError(f"resume: {path!r} is for the {point.gripper!r} gripper, the config says {cfg.gripper!r}")
    model.load_state_dict(point.model.state_dict())
    return point.step, point.config, point.optimizer_state


#: The files a training run writes in its ``output_dir``: a folder holding any of them holds
#: an earlier run, which a new run (not ``resume``) replaces only when asked (``overwrite``).
RUN_OUTPUTS = ("best.pt", "last.pt", "metrics.csv", "config.yaml", "train.log")


def _check_output(cfg: TrainConfig, overwrite: bool) -> None:
    """The output folder writable, and not an earlier run's unless ``overwrite`` or ``resume``."""
    check_fresh_output_dir(cfg.output_dir, RUN_OUTPUTS, "output_dir", overwrite=overwrite or bool(cfg.resume),
                           how="--overwrite (train(..., overwrite=True)) or resume=<its last.pt>")


def check_inputs(cfg: TrainConfig, overwrite: bool = False) -> None:
    """What ``vfts-train`` checks before it starts: the data roots and splits hold samples, the
    ``pretrained`` and ``resume`` files exist and the output folder is writable and holds no
    earlier run (:data:`RUN_OUTPUTS`) unless ``overwrite`` or ``resume``. Raises
    FileNotFoundError or ValueError naming the problem (the same errors :func:`train` raises later)."""
    split_for_training(cfg)
    for key in ("pretrained", "resume"):
        path = getattr(cfg, key)
        if path and not Path(path).is_file():
            raise FileNotFoundError(f"{key}: {path} is not a file" if Path(path).exists() else f"{key}: {path} not found")
    if dist_env()[1] == 0:
        _check_output(cfg, overwrite)


def train(config: TrainConfig | str | os.PathLike[str], overrides: dict[str, Any] | None = None,
          *, overwrite: bool = False) -> TrainResult:
    """Train a model as ``config`` says and return a :class:`TrainResult`.

    ``config`` is a :class:`~estimator.training.config.TrainConfig` or a YAML path (with ``overrides``).
    Under ``torchrun`` every rank calls this; rank 0 validates and writes the files. An
    ``output_dir`` that holds an earlier run's files (:data:`RUN_OUTPUTS`) is refused
    (ValueError) unless ``overwrite`` or the config's ``resume``.
    """
    cfg = config if isinstance(config, TrainConfig) else load_config(config, overrides)
    if isinstance(config, TrainConfig) and overrides:
        cfg = config.replace(**overrides)
    world, rank, local_rank = dist_env()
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
        _check_output(cfg, overwrite)
        (out / "config.yaml").write_text(cfg.to_yaml(), encoding="utf-8")
    progress = Progress(cfg.iterations, 0, bool(cfg.progress) and is_main, cfg.log_every,
                        log_path=out / "train.log" if is_main else None)
    if is_main and not cfg.resume:
        (out / "train.log").write_text("", encoding="utf-8")  # a fresh run starts a fresh log
    if cfg.amp and not use_amp:
        progress.message("amp: true is ignored on the CPU (mixed precision runs on CUDA only)")

    _seed_everything(cfg.seed)
    train_samples, val_samples, val_how = split_for_training(cfg)
    train_w = wrench_array(train_samples)
    c = float(cfg.loss_weight_c) if cfg.loss_weight_c is not None else float(loss_weight_c(train_w))
    if not (math.isfinite(c) and c > 0):
        raise ValueError(f"loss weight c computed from the training set is {c}; set loss_weight_c in the config")
    target_mean = train_w.mean(axis=0)

    kind = model_kind(cfg.model)
    transform = kind.transform(cfg)
    train_ds = FTDataset(train_samples, transform=transform, augment=kind.augment(cfg), seed=cfg.seed,
                         with_efforts=kind.with_efforts, with_images=kind.with_images)
    val_ds = FTDataset(val_samples, transform=transform, augment=None, seed=cfg.seed, with_efforts=kind.with_efforts,
                       with_images=kind.with_images)
    progress.message(
        f"training {cfg.model} ({cfg.gripper}) on {len(train_samples)} samples; c = {c:.6g}; device {device}"
        + (f"; {world} processes" if distributed else "")
    )
    progress.message(f"validation: {val_how}")
    image_stats: dict[str, Any] | None = None
    if kind.with_images and is_main:
        image_stats, n_stats = image_stats_of(train_samples, cfg.seed, hflip=bool(cfg.hflip))
        progress.message(
            f"image-check statistics from {n_stats} training frames" if image_stats is not None
            else "no readable training frame for the image-check statistics: "
            "the live sensor will use the absolute check"
        )

    model = kind.build(cfg)
    note = kind.build_note(cfg)
    if note is not None:
        progress.message(note)
    kind.fit_to_data(model, train_samples)
    model.to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay)
    scaler = torch.amp.GradScaler("cuda", enabled=use_amp)

    start_step, best_val, best_step = 0, math.inf, 0
    if cfg.resume:
        start_step, mconf, opt_state = _load_resume(kind, cfg.resume, cfg, model)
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

    log = MetricsLog(out, is_main, append=bool(cfg.resume))
    val_loader = make_val_loader(val_ds, batch_size=cfg.val_batch_size, workers=cfg.workers, pin_memory=pin)
    best_path, last_path = out / "best.pt", out / "last.pt"
    t_start = time.perf_counter()
    val_reported: set[str] = set()  # unreadable validation files already in the log

    def run_validation(step: int, train_loss: float | None) -> None:
        nonlocal best_val, best_step
        if distributed:
            # DDP keeps the parameters equal but each rank's last forward updated its own
            # BatchNorm statistics; take rank 0's (what it saves), as DDP's next forward would
            import torch.distributed as dist

            for buf in model.buffers():
                dist.broadcast(buf, 0)
        if is_main:
            found: set[str] = set()
            pred, true = predict_loader(model, val_loader, kind, device, use_amp, unreadable=found)
            if found - val_reported:
                progress.message(unreadable_line(f"validation at iteration {step}: {len(found - val_reported)} "
                                                 "unreadable validation sample(s) left out", found - val_reported))
                val_reported.update(found)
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
                kind.save(best_path, model, cfg, step=step, val_loss=val_loss, c=c, target_mean=target_mean,
                          residual_cov=cov, extra=extra, optimizer_state=None, image_stats=image_stats)
            opt_state = {"optimizer": optimizer.state_dict(), "scaler": scaler.state_dict() if use_amp else None,
                         "torch_rng": torch.get_rng_state()}
            kind.save(last_path, model, cfg, step=step, val_loss=val_loss, c=c, target_mean=target_mean,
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
            loader = make_train_loader(train_ds, sampler, workers=cfg.workers, seed=cfg.seed * 7919 + epoch * 31 + rank,
                                       pin_memory=pin)
            for batch in loader:
                for entry in batch.get("skipped", ()):
                    epoch_skipped.update(p for p in entry.split(";") if p)
                x = kind.batch_input(batch, device)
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
                new = epoch_skipped - reported
                progress.message(unreadable_line(f"epoch {epoch}: {len(new)} unreadable training sample(s) skipped", new))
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
