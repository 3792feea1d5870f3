"""Inference backends for VFTS-Net on the robot's CPU: torch eager and ONNX Runtime.

Both take a preprocessed batch ``(B, 3, 224, 224)`` float32 and return ``(B, 6)`` wrenches
(N, N·m). :func:`export_onnx` writes the ONNX file (opset 17, static 1x3x224x224 input by default:
13 ms per frame here against 16 ms with a dynamic batch axis) that :class:`OnnxBackend` runs; the ``vfts-export`` command wraps it. ONNX Runtime is
the optional extra ``onnx``; it is imported only when an ONNX backend is built.
"""

from __future__ import annotations

import argparse
import os
import warnings
from pathlib import Path
from typing import Protocol

import numpy as np
import torch

from .checkpoint import load_checkpoint
from .model import VFTSNet


class Backend(Protocol):
    """Runs VFTS-Net on a preprocessed batch."""

    name: str

    def __call__(self, batch: torch.Tensor) -> np.ndarray:
        """``(B, 3, 224, 224)`` float32 -> ``(B, 6)`` float64 wrenches."""
        ...


class TorchBackend:
    """Eager torch in inference mode, channels-last memory format (about 20 % faster on CPU here).

    ``threads`` is applied with ``torch.set_num_threads``, which holds for the whole process.
    """

    name = "torch"

    def __init__(self, model: VFTSNet, threads: int | None = None, channels_last: bool = True) -> None:
        self.model = model.eval()
        self.channels_last = channels_last
        if channels_last:
            self.model = self.model.to(memory_format=torch.channels_last)
        if threads is not None:
            torch.set_num_threads(int(threads))

    def __call__(self, batch: torch.Tensor) -> np.ndarray:
        x = batch.contiguous(memory_format=torch.channels_last) if self.channels_last else batch
        with torch.inference_mode():
            return self.model(x).double().numpy()


class OnnxBackend:
    """ONNX Runtime, CPU execution provider, fp32.

    ``torch_threads`` (default 1) is applied with ``torch.set_num_threads`` for the process:
    the preprocessing still runs in torch, and torch's OpenMP threads keep spinning after each
    call, competing with ONNX Runtime's own threads on a small CPU (measured here: 24 ms per
    frame with 2 torch threads, 18 ms with 1). Pass None to leave torch's setting alone.
    """

    name = "onnx"

    def __init__(self, path: str | os.PathLike[str], threads: int | None = None, torch_threads: int | None = 1) -> None:
        try:
            import onnxruntime as ort
        except ImportError as exc:
            raise ImportError("the ONNX backend needs onnxruntime: pip install 'vfts-skills[onnx]'") from exc
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"ONNX model not found: {p}")
        opts = ort.SessionOptions()
        if threads is not None:
            opts.intra_op_num_threads = int(threads)
            opts.inter_op_num_threads = 1
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        try:
            self.session = ort.InferenceSession(str(p), opts, providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001 - onnxruntime raises its own exception types
            raise ValueError(f"{p} is not a readable ONNX model: {exc}") from exc
        self.input_name = self.session.get_inputs()[0].name
        if torch_threads is not None:
            torch.set_num_threads(int(torch_threads))

    def __call__(self, batch: torch.Tensor) -> np.ndarray:
        x = np.ascontiguousarray(batch.detach().cpu().numpy(), dtype=np.float32)  # crops are strided views
        return self.session.run(None, {self.input_name: x})[0].astype(np.float64)


def export_onnx(
    checkpoint: str | os.PathLike[str], out: str | os.PathLike[str], opset: int = 17, dynamic_batch: bool = False
) -> Path:
    """Export a checkpoint's VFTS-Net to ONNX: input ``image`` (1,3,224,224), output ``wrench`` (1,6).

    ``dynamic_batch`` makes the batch size free (for offline evaluation); a fixed batch of one
    runs faster live.
    """
    model, _ = load_checkpoint(checkpoint)
    model.eval()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    dummy = torch.zeros(1, 3, 224, 224)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the TorchScript exporter is deprecated in 2.9+
        torch.onnx.export(
            model,
            (dummy,),
            str(out),
            dynamo=False,
            input_names=["image"],
            output_names=["wrench"],
            dynamic_axes={"image": {0: "batch"}, "wrench": {0: "batch"}} if dynamic_batch else None,
            opset_version=opset,
        )
    return out


def make_backend(kind: str, checkpoint: str | os.PathLike[str] | None = None, model: VFTSNet | None = None,
                 onnx_path: str | os.PathLike[str] | None = None, threads: int | None = None) -> Backend:
    """A backend by name (``"torch"`` or ``"onnx"``), from a loaded model or a checkpoint."""
    if kind == "torch":
        if model is None:
            if checkpoint is None:
                raise ValueError("the torch backend needs a model or a checkpoint")
            model, _ = load_checkpoint(checkpoint)
        return TorchBackend(model, threads)
    if kind == "onnx":
        if onnx_path is None:
            raise ValueError("the onnx backend needs onnx_path (export one with vfts-export)")
        return OnnxBackend(onnx_path, threads)
    raise ValueError(f"unknown backend {kind!r}; expected 'torch' or 'onnx'")


def main(argv: list[str] | None = None) -> int:
    """``vfts-export CHECKPOINT OUT.onnx``: export a checkpoint for ONNX Runtime."""
    parser = argparse.ArgumentParser(prog="vfts-export", description="Export a VFTS-Net checkpoint to ONNX.")
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--opset", type=int, default=17)
    parser.add_argument("--dynamic-batch", action="store_true", help="free batch size (slower for one frame)")
    args = parser.parse_args(argv)
    path = export_onnx(args.checkpoint, args.out, args.opset, args.dynamic_batch)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
