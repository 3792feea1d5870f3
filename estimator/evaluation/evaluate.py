"""Evaluate a checkpoint on a split, with the paper's baselines, table and figures.

``vfts-eval`` (:mod:`estimator.cli.evaluate`) runs it from the command line.

What it computes (paper Table I, as the authors' evaluation code computes it):

- VFTS-Net on the split: RMSE_F, RMSE_T (Euclidean over the three axes), per-axis RMSE and
  MAE, the mean force-direction error (:func:`estimator.evaluation.metrics.evaluate_arrays`);
- the Mean-Guesser (the mean of the *training* targets: the checkpoint's ``target_mean``, or the
  training split's mean when the checkpoint has none), the Zero-Guesser, and the Effort Baseline
  when ``--effort-checkpoint`` is given (it needs robot states in the split);
- ``report.md`` (a table like Table I), ``report.csv`` (method, gripper, RMSE_F, RMSE_T and the
  six per-axis RMSEs), ``metrics.json`` (everything), ``predictions.npz`` (pred, true, times);
  the report is :mod:`estimator.evaluation.report`'s;
- figures (PNG, :mod:`estimator.evaluation.figures`): per-axis 2-D histograms of ground truth
  against estimate with a logarithmic colour scale (75 bins, ±10 N and ±2.5 N·m as the
  authors), F/T against time for one session, and estimate/ground-truth force arrows drawn on a
  few frames (image-right = -Fy, image-down = +Fx, the authors' convention).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from robot_io.util.json_safe import json_safe

from estimator.evaluation.figures import draw_force_arrows, plot_ft_vs_time, plot_hist2d
from estimator.evaluation.metrics import constant_predictions, evaluate_arrays, mean_guesser, zero_guesser
from estimator.evaluation.report import GRIPPER_LABEL, far_from_camera, report_row, write_report

__all__ = ["EvalResult", "evaluate_checkpoint", "predict_samples"]


@dataclass
class EvalResult:
    """What :func:`evaluate_checkpoint` returns.

    Attributes:
        rows: one dict per method (``method``, ``gripper``, ``rmse_f_axes`` and ``rmse_t_axes``
            (the paper's Table I form), ``rmse_f`` and ``rmse_t`` (Euclidean), ``rmse_<axis>``).
        metrics: the full :func:`~estimator.evaluation.metrics.evaluate_arrays` dict per method.
        pred, true: the model's estimates and the ground truth on the split (N, 6).
        files: paths written (report, CSV, JSON, figures), empty without ``out_dir``.
        left_out: image paths of the split's samples left out as unreadable (never replaced by
            a neighbour); the report lists them.
        left_out_reasons: for each of ``left_out``, the file that could not be used (the image,
            or its F/T or robot-state file) and why (e.g. an F/T file of the wrong shape or with NaN).
        odd_frames: ``"path: HxW"`` of each evaluated image far from the camera's frame size
            (:data:`~estimator.evaluation.report.CAMERA_FRAME_HW`: a side under half or over twice it); the report counts and
            lists them.
    """

    rows: list[dict[str, Any]]
    metrics: dict[str, dict[str, Any]]
    pred: np.ndarray
    true: np.ndarray
    samples: list[Any] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    left_out: list[str] = field(default_factory=list)
    left_out_reasons: dict[str, str] = field(default_factory=dict)
    odd_frames: list[str] = field(default_factory=list)


def _device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


@torch.no_grad()
def predict_samples(model: torch.nn.Module, samples: Sequence[Any], *, transform: Any = None, efforts: bool = False,
                    batch_size: int = 16, workers: int = 0, device: str = "cpu",
                    notes: dict[str, Any] | None = None) -> tuple[np.ndarray, np.ndarray, list[Any]]:
    """Run ``model`` over ``samples`` -> ``(pred (N, 6), true (N, 6), samples used)``.

    ``efforts=True`` feeds the six efforts (Effort Baseline) instead of the image (no image file
    is read). Unreadable
    samples are left out (the returned samples say which ones were used). A ``notes`` dict gets
    ``"skipped"`` (``"path (reason)"`` of each file found unusable) and ``"frame_sizes"`` (the
    (H, W) in px of each used sample's image as read, in the order of the samples used).
    """
    from torch.utils.data import DataLoader

    from estimator.data.torch_dataset import FTDataset, first_of_each

    dev = _device(device)
    if efforts and transform is None:
        def transform(_img: np.ndarray) -> torch.Tensor:  # noqa: E306 - the image is not used
            return torch.zeros(0)
    ds = FTDataset(list(samples), transform=transform, augment=None, with_efforts=efforts, with_images=not efforts)
    loader = DataLoader(ds, batch_size=batch_size, shuffle=False, num_workers=workers)
    model = model.to(dev).eval()
    preds, trues, used, sizes, skipped = [], [], [], [], []
    for batch in loader:
        x = (batch["efforts"] if efforts else batch["image"]).to(dev).float()
        preds.append(model(x).float().cpu().numpy().astype(np.float64))
        trues.append(batch["wrench"].numpy().astype(np.float64))
        used.extend(batch["sample_index"].tolist())
        sizes.extend(tuple(map(int, hw)) for hw in batch["frame_size"].tolist())
        skipped.extend(part for text in batch["skipped"] for part in text.split(";") if part)
    pred, true = np.concatenate(preds), np.concatenate(trues)
    # A skipped (unreadable) sample was replaced by a later one: keep each sample once.
    first = first_of_each(used)
    if notes is not None:
        notes["skipped"] = skipped
        notes["frame_sizes"] = [sizes[k] for k in first]
    return pred[first], true[first], [ds.samples[used[k]] for k in first]


def _why_left_out(sample: Any, skipped: Sequence[str]) -> str:
    """What made ``sample`` unusable: the ``"path (reason)"`` of its image, F/T or state file."""
    for path in (sample.image_path, sample.ft_path, getattr(sample, "state_path", None)):
        if path is None:
            continue
        for entry in skipped:
            if entry.startswith(f"{path} ("):
                return entry
    return "unreadable"


def evaluate_checkpoint(
    checkpoint: str | os.PathLike[str],
    data: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    split: str = "test",
    out_dir: str | os.PathLike[str] | None = None,
    *,
    effort_checkpoint: str | os.PathLike[str] | None = None,
    train_split: str = "train",
    tolerance: float = 0.05,
    batch_size: int = 16,
    workers: int = 0,
    device: str = "cpu",
    figures: bool = True,
    arrow_frames: int = 4,
    session: str | None = None,
) -> EvalResult:
    """Evaluate ``checkpoint`` on ``<data>/<split>`` with the baselines; write the report when ``out_dir`` is given.

    Args:
        checkpoint: a VFTS-Net checkpoint (this library's, or an authors' state_dict).
        data: dataset root(s).
        split: the split to evaluate on (the held-out test split, normally).
        out_dir: where to write ``report.md``, ``report.csv``, ``metrics.json``,
            ``predictions.npz`` and the figures; None: compute only.
        effort_checkpoint: an Effort Baseline checkpoint to evaluate as well.
        train_split: the split whose targets give the Mean-Guesser when the checkpoint has no
            ``target_mean`` (an authors' file).
        session: the session of the F/T-vs-time figure (default: the one with most samples).
    """
    from estimator.model.checkpoint import load_checkpoint
    from estimator.data.index import scan_dataset, wrench_array
    from estimator.model.preprocess import preprocess

    model, meta = load_checkpoint(checkpoint)
    roots = [data] if isinstance(data, (str, os.PathLike)) else list(data)
    index = scan_dataset(roots, split, tolerance=tolerance)
    samples = list(index.samples)
    import functools

    transform = functools.partial(preprocess, cfg=meta.preprocess)
    notes: dict[str, Any] = {}
    pred, true, used = predict_samples(model, samples, transform=transform, batch_size=batch_size,
                                       workers=workers, device=device, notes=notes)
    gripper = meta.gripper
    metrics: dict[str, dict[str, Any]] = {}
    rows: list[dict[str, Any]] = []

    if meta.target_mean is not None:
        guess, guess_src = np.asarray(meta.target_mean), "checkpoint target_mean (training targets)"
    else:
        guess, guess_src = mean_guesser(wrench_array(scan_dataset(roots, train_split, tolerance=tolerance))), \
            f"mean of split {train_split!r}"
    for name, g in (("Zero-Guesser", zero_guesser()), ("Mean-Guesser", guess)):
        m = evaluate_arrays(constant_predictions(g, len(true)), true)
        metrics[name] = m
        rows.append(report_row(name, gripper, m))
    if effort_checkpoint is not None:
        from estimator.model.effort_baseline import load_effort_checkpoint

        emodel, _ = load_effort_checkpoint(effort_checkpoint)
        with_state = [s for s in used if s.state_path is not None]
        if not with_state:
            raise ValueError(f"split {split!r} has no robot_state files: the Effort Baseline cannot be evaluated")
        ep, et, _ = predict_samples(emodel, with_state, efforts=True, batch_size=max(batch_size, 64),
                                    workers=workers, device=device)
        m = evaluate_arrays(ep, et)
        metrics["Effort Baseline"] = m
        rows.append(report_row("Effort Baseline", gripper, m))
    m = evaluate_arrays(pred, true)
    metrics["VFTS-Net"] = m
    rows.append(report_row("VFTS-Net", gripper, m))
    kept = {s.image_path for s in used}
    left_out = [str(s.image_path) for s in samples if s.image_path not in kept]
    reasons = {str(s.image_path): _why_left_out(s, notes["skipped"]) for s in samples if s.image_path not in kept}
    odd = [f"{s.image_path}: {h}x{w}" for s, (h, w) in zip(used, notes["frame_sizes"]) if far_from_camera(h, w)]
    result = EvalResult(rows=rows, metrics=metrics, pred=pred, true=true, samples=used, left_out=left_out,
                        left_out_reasons=reasons, odd_frames=odd)
    if out_dir is None:
        return result

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    title = f"Force and torque error on split '{split}' ({len(true)} samples, {GRIPPER_LABEL.get(gripper, gripper)})"
    result.files += write_report(rows, out, title, left_out=[f"{p}: {reasons[p]}" for p in left_out], odd_frames=odd)
    info = {"checkpoint": str(checkpoint), "data": [str(r) for r in roots], "split": split, "gripper": gripper,
            "n": int(len(true)), "n_skipped": len(samples) - len(used), "mean_guesser_source": guess_src,
            "mean_guess": np.asarray(guess).tolist(), "checkpoint_step": meta.step,
            "checkpoint_val_loss": meta.val_loss, "metrics": metrics}
    (out / "metrics.json").write_text(json.dumps(json_safe(info), indent=2), encoding="utf-8")
    np.savez(out / "predictions.npz", pred=pred, true=true,
             t_image=np.array([s.t_image for s in used]), session=np.array([s.session for s in used]))
    result.files += [out / "metrics.json", out / "predictions.npz"]
    if figures:
        result.files.append(plot_hist2d(pred, true, out / "hist2d.png", title="VFTS-Net: " + title))
        sessions = [s.session for s in used]
        chosen = session if session is not None else max(set(sessions), key=lambda n: (sessions.count(n), n))
        sel = np.array([n == chosen for n in sessions])
        if sel.any():
            ts = np.array([s.t_image for s in used])[sel]
            order = np.argsort(ts)
            safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in chosen)
            result.files.append(plot_ft_vs_time(ts[order], pred[sel][order], true[sel][order],
                                                out / f"ft_vs_time_{safe}.png", title=f"session {chosen}"))
        import cv2

        picks = np.linspace(0, len(used) - 1, num=min(arrow_frames, len(used))).round().astype(int)
        for k, i in enumerate(dict.fromkeys(picks.tolist())):
            img = cv2.imread(str(used[i].image_path), cv2.IMREAD_COLOR)
            if img is None:
                continue
            p = out / f"arrows_{k}.png"
            cv2.imwrite(str(p), draw_force_arrows(img, pred[i], true[i]))
            result.files.append(p)
    return result
