"""ONNX export of VFTS-Net and the checks on a written graph.

:func:`export_onnx` writes the graph (opset 17, a fixed batch of one by default, which runs
faster than a dynamic batch axis: ``benchmarks/bench_live.py`` prints both) that
:class:`~estimator.deployment.backends.OnnxBackend` runs: either the plain network on a
preprocessed ``(1, 3, 224, 224)`` float32 tensor, or with ``frame_size`` the network with its
preprocessing inside, on BGR uint8 camera frames. Every graph is loaded with ONNX Runtime
(:func:`check_onnx_model`) before it replaces anything, since an exporter can write a graph no
runtime loads. ``vfts-export`` (:mod:`estimator.cli.export`) wraps it; the int8 graphs are
:mod:`estimator.deployment.quantize`'s.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path

import numpy as np
import torch

from robot_io.util.validation import check_output_file

from estimator.deployment.onnx_preprocess import crop_first_window, prepend_preprocessing
from estimator.model.checkpoint import load_checkpoint
from estimator.model.net import VFTSNet
from estimator.model.preprocess import PreprocessConfig, preprocess_tensor


class _FramePipeline(torch.nn.Module):
    """Preprocessing (the same :func:`preprocess_tensor` code) followed by VFTS-Net, for export."""

    def __init__(self, model: VFTSNet, cfg: PreprocessConfig) -> None:
        super().__init__()
        self.model, self.cfg = model, cfg

    def forward(self, frames: torch.Tensor) -> torch.Tensor:  # (B, H, W, 3) uint8 BGR
        x = frames.permute(0, 3, 1, 2).to(torch.float32) / 255.0
        return self.model(preprocess_tensor(x, self.cfg))


#: The opset :func:`export_onnx` writes unless told otherwise (ONNX Runtime 1.17+ loads it).
DEFAULT_OPSET = 17


def supported_opsets() -> range:
    """The opsets the installed torch's ONNX exporter writes (7 to 23 for torch 2.9+). Outside
    them the exporter either fails after dumping its graph or writes a graph no runtime loads."""
    try:
        from torch.onnx import _constants

        return range(int(_constants.ONNX_MIN_OPSET), int(_constants.ONNX_MAX_OPSET) + 1)
    except (ImportError, AttributeError):  # a torch that moved its constants: the range torch 2.0 wrote
        return range(7, 18)


def check_opset(opset: object) -> int:
    """``opset`` as an int the exporter writes (:func:`supported_opsets`), or ValueError naming it."""
    ops = supported_opsets()
    if isinstance(opset, bool) or not isinstance(opset, (int, np.integer)) or int(opset) not in ops:
        raise ValueError(f"opset {opset!r} is not one the ONNX exporter writes: give {ops.start} to {ops.stop - 1} "
                         f"(default {DEFAULT_OPSET})")
    return int(opset)


def export_onnx(
    checkpoint: str | os.PathLike[str],
    out: str | os.PathLike[str],
    opset: int = DEFAULT_OPSET,
    dynamic_batch: bool = False,
    frame_size: tuple[int, int] | None = None,
) -> Path:
    """Export a checkpoint's VFTS-Net to ONNX, output ``wrench`` (B, 6).

    Without ``frame_size`` the input is ``image`` (1, 3, crop, crop), preprocessed (crop: the
    checkpoint's ``preprocess.crop_size``, 224 px for the released models). With
    ``frame_size=(H, W)`` the checkpoint's preprocessing goes inside the graph and the input is
    ``frame`` (1, H, W, 3) BGR uint8 straight from the camera: one ONNX Runtime call per frame.
    The preprocessing nodes crop before they resize (:mod:`estimator.deployment.onnx_preprocess`), so they
    convert and resize only about half of a 640x480 frame; a geometry they do not cover is traced from
    :func:`~estimator.model.preprocess.preprocess_tensor` instead.
    The live sensor runs either graph (the plain one after OpenCV preprocessing,
    :func:`~estimator.model.preprocess.preprocess_array`); ``benchmarks/bench_live.py`` times both.
    ``dynamic_batch`` frees the batch size (offline evaluation); live use runs a batch of one.

    The graph is written next to ``out`` and loaded with ONNX Runtime (:func:`check_onnx_model`)
    before it replaces anything at ``out``; a graph that does not load is removed.

    Raises:
        FileNotFoundError: no checkpoint file.
        ValueError: an unreadable checkpoint or one with NaN/inf weights, an opset outside
            :func:`supported_opsets`, a non-positive ``frame_size``, an ``out`` that is a folder or
            whose folder cannot be made, or a graph ONNX Runtime does not load (the message names
            the opset and ONNX Runtime's reason).
    """
    opset = check_opset(opset)
    model, meta = load_checkpoint(checkpoint)
    model.eval()
    final = check_output_file(out, "ONNX output")
    out = final.with_name(final.name + ".partial")  # checked before it replaces anything at ``final``
    crop_first = False
    c = meta.preprocess.crop_size  # the network input is the crop: 224 px for the released models
    if frame_size is None:
        module, dummy, name = model, torch.zeros(1, 3, c, c), "image"
    else:
        h, w = (int(v) for v in frame_size)
        if h < 1 or w < 1:
            raise ValueError(f"frame_size must be positive (H, W), got {frame_size}")
        crop_first = crop_first_window(h, w, meta.preprocess) is not None
        if crop_first:  # the plain graph first; the preprocessing nodes go in front of it after export
            module, dummy, name = model, torch.zeros(1, 3, c, c), "image"
        else:  # geometry the crop-first nodes do not cover (upscaling at a border): trace it
            module, dummy, name = _FramePipeline(model, meta.preprocess).eval(), torch.zeros(1, h, w, 3, dtype=torch.uint8), "frame"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the TorchScript exporter is deprecated in 2.9+; shape checks trace as constants
            torch.onnx.export(
                module,
                (dummy,),
                str(out),
                dynamo=False,
                input_names=[name],
                output_names=["wrench"],
                dynamic_axes={name: {0: "batch"}, "wrench": {0: "batch"}} if dynamic_batch else None,
                opset_version=opset,
            )
        if crop_first:
            import onnx

            onnx.save(prepend_preprocessing(onnx.load(str(out)), meta.preprocess, h, w), str(out))
        check_onnx_model(out, "the exported graph")
    except ValueError as exc:
        out.unlink(missing_ok=True)
        raise graph_refused(opset, exc) from exc
    except BaseException:
        out.unlink(missing_ok=True)
        raise
    os.replace(out, final)
    return final


def graph_refused(opset: int, exc: BaseException) -> ValueError:
    """The error for a written graph that does not load: the opset, the reason, and that the
    output was left as it was (with the default opset as a hint when another was asked for)."""
    hint = f" (the default opset, {DEFAULT_OPSET}, loads)" if opset != DEFAULT_OPSET else ""
    return ValueError(f"opset {opset}: {exc}; nothing was written{hint}")


def _runtime_reason(exc: BaseException) -> str:
    """The first line of an ONNX Runtime or onnx error, without its error-code prefix and the
    temporary path it names, at most 300 characters."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    text = re.sub(r"^\[ONNXRuntimeError\] : \d+ : ", "", text)
    text = re.sub(r"Load model from \S+ failed:\s*", "", text)
    return text[:300]


def check_onnx_model(path: str | os.PathLike[str], what: str | None = None) -> None:
    """Raise ValueError naming ``what`` (default: ``path``) and the reason unless ONNX Runtime
    (or, without it, ``onnx.checker``) loads the model: an exporter can write a graph that no
    runtime loads (e.g. an opset too old for an operator's attributes)."""
    p = Path(path)
    what = what or str(p)
    try:
        import onnxruntime as ort
    except ImportError:
        import onnx

        try:
            onnx.checker.check_model(str(p))
        except Exception as exc:  # noqa: BLE001 - onnx raises several types; the message says which check
            raise ValueError(f"{what} is not a valid ONNX graph ({_runtime_reason(exc)})") from exc
        return
    try:
        ort.InferenceSession(str(p), providers=["CPUExecutionProvider"])
    except Exception as exc:  # noqa: BLE001 - ONNX Runtime raises its own classes
        raise ValueError(f"ONNX Runtime cannot load {what} ({_runtime_reason(exc)})") from exc


def looks_like_onnx(path: str | os.PathLike[str]) -> bool:
    """Whether the file at ``path`` starts as a serialized ONNX model does (its first field,
    ``ir_version``: the protobuf tag byte 0x08, then a small version number): what vfts-export
    writes, so replacing it loses nothing else."""
    try:
        with open(path, "rb") as f:
            head = f.read(2)
    except OSError:
        return False
    return len(head) == 2 and head[0] == 0x08 and 1 <= head[1] <= 64
