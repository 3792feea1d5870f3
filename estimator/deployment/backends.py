"""Inference backends for VFTS-Net on the robot's CPU: torch eager and ONNX Runtime.

Both take a preprocessed batch ``(B, 3, 224, 224)`` float32 and return ``(B, 6)`` wrenches
(N, N·m); an ONNX model exported with its preprocessing inside takes BGR uint8 camera frames
instead (:meth:`OnnxBackend.run_frames`). :func:`export_onnx` writes the ONNX file (opset 17, a
fixed batch of one by default, which runs faster than a dynamic batch axis:
``benchmarks/bench_live.py`` prints both) that :class:`OnnxBackend` runs; the ``vfts-export``
command wraps it. ONNX Runtime is the optional extra ``onnx``; it is imported only when an ONNX
backend is built. ``vfts-export --int8`` writes an int8 graph of either kind
(:mod:`estimator.deployment.quantize`) that :class:`OnnxBackend` runs unchanged.
"""

from __future__ import annotations

import argparse
import os
import re
import warnings
from pathlib import Path
from typing import Protocol

import numpy as np
import torch

from robot_io.util.cli import OneLineParser, usage_error
from robot_io.util.validation import check_not_an_input, check_output_file, check_seed

from estimator.model.checkpoint import load_checkpoint
from estimator.model.net import VFTSNet
from estimator.deployment.onnx_preprocess import crop_first_window, prepend_preprocessing
from estimator.model.preprocess import PreprocessConfig, preprocess_tensor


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
    checked, gets a one-line RuntimeWarning (:func:`~estimator.deployment.int8_check.cpu_mismatch`; its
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
            from estimator.deployment.int8_check import cpu_mismatch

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
        its preprocessing (:func:`export_onnx` with ``frame_size``)."""
        if not self.takes_frames:
            raise ValueError("this ONNX model takes preprocessed tensors; call it with a (B, 3, 224, 224) batch")
        if frames.dtype != np.uint8 or frames.ndim != 4 or tuple(frames.shape[1:]) != self.frame_shape:
            raise ValueError(
                f"frames must be uint8 of shape (B, {', '.join(map(str, self.frame_shape))}), "
                f"got {frames.dtype} {tuple(frames.shape)}"
            )
        return self.session.run(None, {self.input_name: np.ascontiguousarray(frames)})[0].astype(np.float64)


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
        if crop_first:  # the plain graph now, the preprocessing nodes in front of it below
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


def _parser() -> argparse.ArgumentParser:
    from estimator.deployment.int8_check import DEFAULT_CHECK_FRAMES, DEFAULT_MAX_RMSE_F_INCREASE
    from estimator.deployment.quantize import CALIBRATION_METHODS, DEFAULT_CALIBRATION_FRAMES, WEIGHT_MODES

    parser = OneLineParser(prog="vfts-export", description="Export a VFTS-Net checkpoint to ONNX (fp32, or int8 with --int8).")
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing OUT that is not an ONNX model (an ONNX model is replaced without it)")
    parser.add_argument("--opset", type=int, default=DEFAULT_OPSET,
                        help=f"ONNX opset (default {DEFAULT_OPSET}; the file is loaded with ONNX Runtime before it is kept)")
    parser.add_argument("--dynamic-batch", action="store_true", help="free batch size (slower for one frame)")
    parser.add_argument("--frame-size", type=int, nargs=2, metavar=("H", "W"), default=None,
                        help="put the preprocessing in the graph for camera frames of this size (e.g. 480 640)")
    q = parser.add_argument_group("int8 (ONNX Runtime static quantization, QDQ, per-channel int8 weights, uint8 activations)")
    q.add_argument("--int8", action="store_true", help="quantize the network to int8 (needs --calibration)")
    q.add_argument("--calibration", type=Path, metavar="DATA_ROOT",
                   help="dataset folder in the authors' layout whose frames calibrate the int8 ranges")
    q.add_argument("--calibration-split", default="train", metavar="NAME", help="split folder of DATA_ROOT to draw frames from (default train)")
    q.add_argument("--calibration-frames", type=int, default=DEFAULT_CALIBRATION_FRAMES, metavar="N",
                   help=f"frames to calibrate on, drawn across all sessions (default {DEFAULT_CALIBRATION_FRAMES})")
    q.add_argument("--calibration-seed", type=int, default=0, metavar="SEED", help="seed of the frame draw (default 0)")
    q.add_argument("--calibration-method", choices=CALIBRATION_METHODS, default="minmax", help="default minmax")
    q.add_argument("--weights", choices=WEIGHT_MODES, default=None,
                   help="weight precision: auto (default: 7bit-first, or 7bit if the check needs it), 7bit-first "
                        "(the first convolution 7-bit, against 16-bit saturation on x86 CPUs without VNNI), 7bit, 8bit")
    q.add_argument("--reduce-range", action="store_true", help="the same as --weights 7bit")
    q.add_argument("--check-split", default=None, metavar="NAME",
                   help="split of DATA_ROOT whose frames check int8 against fp32 (default: the calibration split's "
                        "frames that were not calibrated on)")
    q.add_argument("--check-frames", type=int, default=DEFAULT_CHECK_FRAMES, metavar="N",
                   help=f"held-out frames to check on (default {DEFAULT_CHECK_FRAMES}, or as many as there are)")
    q.add_argument("--max-rmse-increase", type=float, default=100 * DEFAULT_MAX_RMSE_F_INCREASE, metavar="PCT",
                   help=f"refuse an int8 graph whose RMSE_F exceeds fp32's by more than PCT %% here or emulated on "
                        f"the other kind of x86 CPU (default {100 * DEFAULT_MAX_RMSE_F_INCREASE:g})")
    return parser


def _fail(message: str) -> int:
    """One line ``vfts-export: message`` on stderr; status 2."""
    return usage_error("vfts-export", message)


def main(argv: list[str] | None = None) -> int:
    """``vfts-export CHECKPOINT OUT.onnx [--frame-size H W] [--int8 --calibration DATA_ROOT]``:
    export a checkpoint for ONNX Runtime, in fp32 or int8 (:func:`estimator.deployment.quantize.export_onnx_int8`).

    A mistake (a missing or corrupt checkpoint, an output that is a folder or cannot be made, an
    opset whose graph ONNX Runtime refuses, unusable calibration data) is one line on stderr and
    status 2."""
    args = _parser().parse_args(argv)
    int8_only = [flag for flag, given in (("--calibration", args.calibration is not None),
                                          ("--weights", args.weights is not None),
                                          ("--reduce-range", args.reduce_range),
                                          ("--check-split", args.check_split is not None)) if given]
    if not args.int8 and int8_only:
        return _fail(f"{', '.join(int8_only)} only applies with --int8")
    if args.int8 and args.calibration is None:
        return _fail("--int8 needs --calibration DATA_ROOT (a dataset folder in the authors' layout whose "
                     f"{args.calibration_split!r} frames calibrate the int8 ranges)")
    try:
        check_opset(args.opset)
        check_not_an_input(args.out, "ONNX output", {"checkpoint": args.checkpoint, "calibration folder": args.calibration})
        if args.out.is_file() and not args.overwrite and not looks_like_onnx(args.out):
            return _fail(f"ONNX output {args.out} exists and is not an ONNX model; give another path, or --overwrite "
                         "to replace it")
        if not args.int8:
            path = export_onnx(args.checkpoint, args.out, args.opset, args.dynamic_batch, args.frame_size)
            print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
            return 0
        from estimator.deployment.int8_check import read_check_metadata
        from estimator.deployment.int8_cpu import cpu_features
        from estimator.deployment.quantize import export_onnx_int8, load_samples, select_calibration_samples, select_check_samples

        if args.reduce_range and args.weights not in (None, "7bit"):
            return _fail(f"--reduce-range is --weights 7bit; it contradicts --weights {args.weights}")
        weights = "7bit" if args.reduce_range else (args.weights or "auto")
        if args.check_frames < 2:
            return _fail(f"--check-frames must be at least 2, got {args.check_frames}")
        if not 0 <= args.max_rmse_increase < 1000:
            return _fail(f"--max-rmse-increase must be a percentage in [0, 1000), got {args.max_rmse_increase:g}")
        check_seed("--calibration-seed", args.calibration_seed)
        load_checkpoint(args.checkpoint)  # a bad checkpoint or output is named before the frames are read
        check_output_file(args.out, "ONNX output")
        calibration = select_calibration_samples(args.calibration, args.calibration_split, args.calibration_frames,
                                                 args.calibration_seed)
        frames, _ = load_samples(calibration)
        check_split = args.check_split or args.calibration_split
        held_out = select_check_samples(args.calibration, check_split, args.check_frames, args.calibration_seed + 1,
                                        exclude=calibration if check_split == args.calibration_split else ())
        cpu = cpu_features()
        print(f"CPU: {cpu.summary()}")
        path = export_onnx_int8(args.checkpoint, args.out, frames, args.opset, args.dynamic_batch, args.frame_size,
                                method=args.calibration_method, weights=weights, check=load_samples(held_out),
                                max_rmse_f_increase=args.max_rmse_increase / 100)
    except (ImportError, OSError, ValueError) as exc:  # FileNotFoundError, PermissionError; onnx missing
        return _fail(str(exc))
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, int8, calibrated on {len(frames)} frames of "
          f"{args.calibration / args.calibration_split})")
    print(f"checked on {args.calibration / check_split}: {read_check_metadata(path)['int8_check_summary']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
