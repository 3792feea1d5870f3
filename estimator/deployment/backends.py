"""Inference backends for VFTS-Net on the robot's CPU: torch eager and ONNX Runtime.

Both take a preprocessed batch ``(B, 3, 224, 224)`` float32 and return ``(B, 6)`` wrenches
(N, N·m); an ONNX model exported with its preprocessing inside takes BGR uint8 camera frames
instead (:meth:`OnnxBackend.run_frames`). The ONNX graphs come from
:func:`~estimator.deployment.export.export_onnx` (fp32) or
:func:`~estimator.deployment.quantize.export_onnx_int8` (int8), both behind ``vfts-export``;
:class:`OnnxBackend` runs either unchanged. ONNX Runtime is the optional extra ``onnx``; it is
imported only when an ONNX backend is built.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Protocol

import numpy as np
import torch

from estimator.deployment.int8_cpu import cpu_mismatch
from estimator.model.checkpoint import load_checkpoint
from estimator.model.net import VFTSNet


class Backend(Protocol):
    """Runs VFTS-Net on a preprocessed batch."""

    name: str

    def __call__(self, batch: torch.Tensor | np.ndarray) -> np.ndarray:
        """``(B, 3, 224, 224)`` float32 (a tensor or a numpy array) -> ``(B, 6)`` float64 wrenches."""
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

    def __call__(self, batch: torch.Tensor | np.ndarray) -> np.ndarray:
        if isinstance(batch, np.ndarray):
            batch = torch.from_numpy(batch)
        x = batch.contiguous(memory_format=torch.channels_last) if self.channels_last else batch
        with torch.inference_mode():
            return self.model(x).double().numpy()


class OnnxBackend:
    """ONNX Runtime, CPU execution provider; fp32 or int8 (QDQ) graphs from ``vfts-export``.

    ``torch_threads`` (default 1) is applied with ``torch.set_num_threads`` for the process:
    torch's OpenMP threads keep spinning for a while after each torch call and would compete
    with ONNX Runtime's own threads on a small CPU, should anything else in the process run
    torch (the live sensor's own path does not). Pass None to leave torch's setting alone.

    An int8 graph from ``vfts-export --int8`` records the CPU it was checked on; with
    ``warn_cpu`` (default) a graph run on a CPU whose VNNI differs from that one's, or one never
    checked, gets a one-line RuntimeWarning (:func:`~estimator.deployment.int8_cpu.cpu_mismatch`; its
    text is in :attr:`cpu_warning`).
    """

    name = "onnx"

    def __init__(self, path: str | os.PathLike[str], threads: int | None = None, torch_threads: int | None = 1,
                 warn_cpu: bool = True) -> None:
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
        inp = self.session.get_inputs()[0]
        self.input_name = inp.name
        #: True for a model exported with the preprocessing inside (input: BGR uint8 frames).
        self.takes_frames = inp.type == "tensor(uint8)"
        self.frame_shape = tuple(inp.shape[1:]) if self.takes_frames else None
        #: The int8 graph's record of the CPU it was checked on ({} for an fp32 graph).
        self.int8_metadata = {k: v for k, v in self.session.get_modelmeta().custom_metadata_map.items()
                              if k.startswith(("vfts_int8_", "int8_"))}
        #: The warning issued for this CPU (None: none was due, or ``warn_cpu`` was off).
        self.cpu_warning: str | None = None
        if warn_cpu and self.int8_metadata:
            self.cpu_warning = cpu_mismatch(self.int8_metadata, p)
        if torch_threads is not None:
            torch.set_num_threads(int(torch_threads))

    def __call__(self, batch: torch.Tensor | np.ndarray) -> np.ndarray:
        if self.takes_frames:
            raise ValueError("this ONNX model takes camera frames (preprocessing inside); call run_frames()")
        if isinstance(batch, torch.Tensor):
            batch = batch.detach().cpu().numpy()
        x = np.ascontiguousarray(batch, dtype=np.float32)  # crops are strided views
        return self.session.run(None, {self.input_name: x})[0].astype(np.float64)

    def run_frames(self, frames: np.ndarray) -> np.ndarray:
        """``(B, H, W, 3)`` BGR uint8 frames -> ``(B, 6)`` wrenches, for a model exported with
        its preprocessing (:func:`~estimator.deployment.export.export_onnx` with ``frame_size``)."""
        if not self.takes_frames:
            raise ValueError("this ONNX model takes preprocessed tensors; call it with a (B, 3, 224, 224) batch")
        if frames.dtype != np.uint8 or frames.ndim != 4 or tuple(frames.shape[1:]) != self.frame_shape:
            raise ValueError(
                f"frames must be uint8 of shape (B, {', '.join(map(str, self.frame_shape))}), "
                f"got {frames.dtype} {tuple(frames.shape)}"
            )
        return self.session.run(None, {self.input_name: np.ascontiguousarray(frames)})[0].astype(np.float64)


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
