"""Static int8 quantization of VFTS-Net for ONNX Runtime (``vfts-export --int8``).

:func:`export_onnx_int8` writes what :func:`~estimator.deployment.export.export_onnx` writes (the plain
graph, or with ``frame_size`` the graph that takes BGR uint8 camera frames), with the network
quantized by ONNX Runtime's static quantization (:func:`quantize_onnx`):

- QDQ format (``QuantizeLinear`` / ``DequantizeLinear`` pairs around each quantized operator;
  ONNX Runtime fuses them into integer kernels when it loads the model), opset 17 kept;
- weights int8, per output channel (one scale per convolution filter), symmetric;
- activations **uint8**, asymmetric, with ranges calibrated on training frames (MinMax by
  default). Why uint8 and not int8 activations: on x86-64 the integer kernels of ONNX Runtime
  (MLAS) are built around products of unsigned by signed bytes (``VPMADDUBSW`` on AVX2 and on
  AVX-512 without VNNI, ``VPDPBUSD`` with VNNI), so uint8 activations times int8 weights (U8S8)
  is the fast path on every x86 CPU, the ones without VNNI included. Measured for VFTS-Net
  (224 px) on a 2-core Xeon with AVX-512 VNNI and AMX: U8S8 2.4-3.2x the fp32 frames per
  second (``benchmarks/bench_live.py``), int8 activations (S8S8) 1.1x. After a ReLU every activation is >= 0, so uint8 with a zero point
  of 0 also spends all 256 levels on values that occur;
- the graph is first run through ONNX Runtime's ``quant_pre_process`` (shape inference and
  constant folding): without it the convolutions' folded batch-norm biases are not initializers,
  stay in float, and the int8 graph runs at a quarter of the speed;
- the global average pooling and the 512 -> 6 linear head after it stay in float
  (:data:`FLOAT_OPS`): they are about 30 k of the network's 1.8 G multiply-adds (224 px
  input), and quantizing them would round each pooled feature to 1/255 of the largest
  feature's range and every wrench to 1/255 of its calibrated range (about 0.2 N for a +-25 N
  range);
- with ``frame_size`` the preprocessing nodes in front of the network (slice, cast, resize,
  scale) stay in float: the network is quantized alone and the preprocessing is put in front
  of it afterwards, so it computes exactly what the fp32 frames graph computes.

Calibration frames are BGR uint8 camera frames from the training split of a dataset in the
authors' layout, preprocessed with the checkpoint's own preprocessing, which is what the network
part of either graph receives (:mod:`estimator.deployment.calibration` draws and prepares them).

Weights: 8 or 7 bits (``weights``, :data:`WEIGHT_MODES`). On x86 CPUs without VNNI (AVX2, and
AVX-512 without VNNI) ONNX Runtime's U8S8 kernels add pairs of byte products in 16-bit integers
with saturation (:mod:`estimator.deployment.int8_emulator` says where in ONNX Runtime, and emulates it); with
VNNI or AMX they do not. 7-bit weights (``reduce_range``, |w| <= 64) can never saturate
(255 * 64 * 2 < 32767) and cost one bit of weight resolution. Where it matters is the first
convolution: its inputs are camera pixels, which reach 255 together in bright areas, while the
later convolutions read ReLU outputs that seldom sit at the top of their calibrated range. On
the tests' small model (``tests/test_int8.py``) the first convolution held 99.9 % of the
saturated pair sums of an all-8-bit graph, whose emulated AVX2 outputs moved by 0.26-0.28 of
their spread; hence the default ``"7bit-first"``: the first convolution (the one that reads the
graph input) in 7 bits, the rest in 8. ``"7bit"`` makes every layer 7-bit, ``"8bit"`` none;
``"auto"`` is ``"7bit-first"``, and :func:`export_onnx_int8` moves to ``"7bit"`` when the check
on held-out frames (:mod:`estimator.deployment.int8_check`) says the first is too costly on a CPU without VNNI.

ONNX Runtime (the ``onnx`` extra) is imported only inside the functions that need it.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
import warnings
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np
import torch

from robot_io.util.validation import check_output_file

from estimator.deployment.calibration import MIN_CALIBRATION_FRAMES, calibration_inputs
from estimator.deployment.export import check_onnx_model, check_opset, export_onnx, graph_refused
from estimator.deployment.int8_check import DEFAULT_MAX_RMSE_F_INCREASE, Int8CheckError, check_int8, write_check_metadata
from estimator.deployment.onnx_preprocess import crop_first_window, prepend_preprocessing
from estimator.model.checkpoint import load_checkpoint
from estimator.model.preprocess import PreprocessConfig, preprocess_array, preprocess_tensor

__all__ = ["CALIBRATION_METHODS", "FLOAT_OPS", "WEIGHT_MODES", "check_weights", "export_onnx_int8", "quantize_onnx"]

#: Calibration methods by their CLI names. MinMax is the default: it keeps only each activation's
#: running min and max (little memory, fast), and on a small trained VFTS-Net neither
#: Percentile nor Entropy was closer to fp32. Those two keep every calibration frame's
#: activations in memory until the end (of the order of 10 MB per 224-px frame): give them fewer frames.
CALIBRATION_METHODS: tuple[str, ...] = ("minmax", "percentile", "entropy")
#: Weight precisions by their CLI names (see the module docstring).
WEIGHT_MODES: tuple[str, ...] = ("auto", "7bit-first", "7bit", "8bit")


# ----------------------------------------------------------------------------------------------
# Quantization


@contextmanager
def _quiet_quantizer() -> Iterator[None]:
    """Silence the quantizer's advice on the root logger (pre-processing is done here) for the call."""
    previous = logging.root.manager.disable
    logging.disable(logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        logging.disable(previous)


#: Operators left in float: the global pooling, the flatten and the linear head after it.
FLOAT_OPS: tuple[str, ...] = ("GlobalAveragePool", "Flatten", "Gemm", "MatMul")


def _float_nodes(model) -> list[str]:
    """Names of the nodes of ``model`` (an ``onnx.ModelProto``) to leave in float (:data:`FLOAT_OPS`)."""
    return [node.name for node in model.graph.node if node.op_type in FLOAT_OPS]


def _first_conv_weights(model) -> list[str]:
    """The weight initializers of the Conv nodes that read the graph input of ``model`` directly."""
    name = model.graph.input[0].name
    inits = {t.name for t in model.graph.initializer}
    return [n.input[1] for n in model.graph.node if n.op_type == "Conv" and n.input[0] == name and n.input[1] in inits]


def check_weights(weights: str) -> str:
    """``weights`` if it is one of :data:`WEIGHT_MODES`, else ValueError naming them."""
    if weights not in WEIGHT_MODES:
        raise ValueError(f"unknown weights {weights!r}; expected one of {WEIGHT_MODES}")
    return weights


def quantize_onnx(
    fp32_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    inputs: Sequence[np.ndarray],
    method: str = "minmax",
    weights: str = "auto",
) -> Path:
    """Quantize an fp32 network graph (input: the preprocessed float tensor) to int8, QDQ format.

    Args:
        fp32_path: the graph :func:`~estimator.deployment.export.export_onnx` wrote without ``frame_size``.
        out: where the int8 graph goes (its folder is created).
        inputs: calibration batches for the graph's input, (B, 3, crop, crop) float32 each (see
            :func:`~estimator.deployment.calibration.calibration_inputs`); at least
            :data:`~estimator.deployment.calibration.MIN_CALIBRATION_FRAMES` frames in all.
        method: ``"minmax"`` (each activation's range over the frames), ``"percentile"``
            (99.999th percentile of the absolute values) or ``"entropy"``; see :data:`CALIBRATION_METHODS`.
        weights: ``"7bit-first"`` (``"auto"`` here: the first convolution's weights in 7 bits, the
            others in 8), ``"7bit"`` (all 7-bit, ``reduce_range``) or ``"8bit"``; see the module docstring.

    Returns:
        ``out``. Weights int8 per channel, activations uint8 (the module docstring says why),
        the pooling and the linear head in float.

    Raises:
        ImportError: onnx or onnxruntime is missing.
        ValueError: an unknown method or weights, too few frames, or inputs that do not fit the
            graph's input.
    """
    try:
        import onnx
        from onnxruntime.quantization import (CalibrationDataReader, CalibrationMethod, QuantFormat, QuantType,
                                              quantize_static)
        from onnxruntime.quantization.shape_inference import quant_pre_process
    except ImportError as exc:
        raise ImportError("int8 export needs onnx and onnxruntime: pip install 'vfts-skills[onnx]'") from exc
    methods = {"minmax": CalibrationMethod.MinMax, "percentile": CalibrationMethod.Percentile,
               "entropy": CalibrationMethod.Entropy}
    if method not in methods:
        raise ValueError(f"unknown calibration method {method!r}; expected one of {CALIBRATION_METHODS}")
    check_weights(weights)
    batches = [np.ascontiguousarray(x, dtype=np.float32) for x in inputs]
    if sum(int(x.shape[0]) for x in batches) < MIN_CALIBRATION_FRAMES:
        raise ValueError(f"too few calibration frames: {sum(int(x.shape[0]) for x in batches)} "
                         f"(at least {MIN_CALIBRATION_FRAMES})")
    model = onnx.load(str(fp32_path))
    name = model.graph.input[0].name
    dims = [d.dim_value for d in model.graph.input[0].type.tensor_type.shape.dim]
    for x in batches:
        if x.ndim != 4 or any(d and d != s for d, s in zip(dims[1:], x.shape[1:])):
            raise ValueError(f"calibration input of shape {x.shape} does not fit the graph's input {name!r} {dims}")

    class _Reader(CalibrationDataReader):
        def __init__(self) -> None:
            self._it = iter(batches)

        def get_next(self) -> dict[str, np.ndarray] | None:
            x = next(self._it, None)
            return None if x is None else {name: x}

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, _quiet_quantizer():
        pre = Path(tmp) / "pre.onnx"
        quant_pre_process(str(fp32_path), str(pre))
        pre_model = onnx.load(str(pre))
        overrides = ({w: [{"reduce_range": True}] for w in _first_conv_weights(pre_model)}
                     if weights in ("auto", "7bit-first") else {})
        quantize_static(
            str(pre), str(out), _Reader(), quant_format=QuantFormat.QDQ, per_channel=True,
            reduce_range=weights == "7bit", activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8,
            nodes_to_exclude=_float_nodes(pre_model), calibrate_method=methods[method],
            extra_options={"TensorQuantOverrides": overrides} if overrides else None,
        )
    return out


class _Preprocessing(torch.nn.Module):
    """BGR uint8 frames (B, H, W, 3) -> the network input, for a geometry the crop-first nodes do not cover."""

    def __init__(self, cfg: PreprocessConfig) -> None:
        super().__init__()
        self.cfg = cfg

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        return preprocess_tensor(frames.permute(0, 3, 1, 2).to(torch.float32) / 255.0, self.cfg)


def _traced_preprocessing(cfg: PreprocessConfig, h: int, w: int, opset: int, dynamic_batch: bool):
    """The torch preprocessing for H x W frames as an ONNX model ``frame`` -> ``image``."""
    import io

    import onnx

    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(_Preprocessing(cfg).eval(), (torch.zeros(1, h, w, 3, dtype=torch.uint8),), buf,
                          dynamo=False, input_names=["frame"], output_names=["image"], opset_version=opset,
                          dynamic_axes={"frame": {0: "batch"}, "image": {0: "batch"}} if dynamic_batch else None)
    return onnx.load_from_string(buf.getvalue())


def _with_preprocessing(int8_path: Path, cfg: PreprocessConfig, h: int, w: int, opset: int, dynamic_batch: bool) -> None:
    """Put the float preprocessing for H x W BGR uint8 frames in front of the int8 network graph (in place)."""
    import onnx
    from onnx import compose

    net = onnx.load(str(int8_path))
    if crop_first_window(h, w, cfg) is not None:
        model = prepend_preprocessing(net, cfg, h, w)
    else:  # upscaling at a border: the traced torch preprocessing, merged in front
        pre = _traced_preprocessing(cfg, h, w, opset, dynamic_batch)
        pre = compose.add_prefix(pre, "vfts_pre_", rename_inputs=False, rename_outputs=False)
        pre.ir_version = net.ir_version
        model = compose.merge_models(pre, net, io_map=[("image", net.graph.input[0].name)])
        model.opset_import.extend(o for o in net.opset_import if o.domain not in {p.domain for p in model.opset_import})
        onnx.checker.check_model(model)
    onnx.save(model, str(int8_path))


def export_onnx_int8(
    checkpoint: str | os.PathLike[str],
    out: str | os.PathLike[str],
    calibration_frames: Sequence[np.ndarray] | np.ndarray,
    opset: int = 17,
    dynamic_batch: bool = False,
    frame_size: tuple[int, int] | None = None,
    method: str = "minmax",
    weights: str = "auto",
    check: tuple[Sequence[np.ndarray], np.ndarray] | None = None,
    max_rmse_f_increase: float = DEFAULT_MAX_RMSE_F_INCREASE,
) -> Path:
    """Export a checkpoint's VFTS-Net to an int8 ONNX graph, output ``wrench`` (B, 6) in N and N·m.

    The same inputs as :func:`~estimator.deployment.export.export_onnx`: ``image`` (1, 3, crop, crop) float32,
    preprocessed, or with ``frame_size=(H, W)`` (px) ``frame`` (1, H, W, 3) BGR uint8 with the
    preprocessing inside (kept in float). :class:`~estimator.deployment.backends.OnnxBackend` and the live
    sensor run the file as they run the fp32 one.

    Args:
        checkpoint: a checkpoint :func:`~estimator.model.checkpoint.load_checkpoint` reads.
        out: the int8 ``.onnx`` file to write (its folder is created); it is loaded with ONNX
            Runtime before it replaces anything there.
        calibration_frames: BGR uint8 camera frames (H, W, 3) from the training split (e.g.
            :func:`~estimator.deployment.calibration.load_calibration_frames`), at least
            :data:`~estimator.deployment.calibration.MIN_CALIBRATION_FRAMES`; they are preprocessed with the
            checkpoint's preprocessing (:func:`~estimator.deployment.calibration.calibration_inputs`).
        opset: as :func:`~estimator.deployment.export.export_onnx`.
        dynamic_batch: as :func:`~estimator.deployment.export.export_onnx`.
        frame_size: as :func:`~estimator.deployment.export.export_onnx`.
        method: as :func:`quantize_onnx`.
        weights: as :func:`quantize_onnx`; with ``check``, ``"auto"`` moves from
            ``"7bit-first"`` to ``"7bit"`` when the first misses the limit.
        check: held-out BGR uint8 frames (never calibrated on) and their true wrenches (N, 6):
            the int8 network is compared with fp32 on them (:func:`~estimator.deployment.int8_check.check_int8`,
            here and emulated on the other kind of x86 CPU) and refused above the limit.
        max_rmse_f_increase: the largest RMSE_F of int8 / RMSE_F of fp32 - 1 kept (0.02: 2 %).

    Returns:
        ``out``. Its ONNX metadata records the weights' precision and, with ``check``, the
        checking CPU's features and both RMSE_F increases (:func:`~estimator.deployment.int8_check.read_check_metadata`).

    Raises:
        FileNotFoundError, ValueError: as :func:`~estimator.deployment.export.export_onnx` (a
            missing or bad checkpoint, an output that is a folder or cannot be made, an opset
            whose graph ONNX Runtime refuses: nothing is left at ``out`` then) and
            :func:`~estimator.deployment.calibration.calibration_inputs`.
        Int8CheckError: the check misses the limit
            (:class:`~estimator.deployment.int8_check.Int8CheckError`, a ValueError, one line;
            nothing is left at ``out``).
    """
    opset = check_opset(opset)
    check_weights(weights)
    if frame_size is not None and (len(frame_size) != 2 or min(int(v) for v in frame_size) < 1):
        raise ValueError(f"frame_size must be positive (H, W), got {frame_size}")
    if not 0 <= float(max_rmse_f_increase) < 10:
        raise ValueError(f"max_rmse_f_increase must be in [0, 10) (a fraction: 0.02 is 2 %), got {max_rmse_f_increase}")
    _, meta = load_checkpoint(checkpoint)
    final = check_output_file(out, "ONNX output")
    inputs = calibration_inputs(calibration_frames, meta.preprocess)
    if check is not None:
        if len(check[0]) != len(check[1]) or len(check[0]) < 2:
            raise ValueError(f"check frames: {len(check[0])} frames and {len(check[1])} wrenches "
                             "(need the same number, at least 2)")
        check_x = np.concatenate([preprocess_array(np.asarray(f), meta.preprocess) for f in check[0]])
        check_w = np.asarray(check[1], np.float64)
    partial = final.with_name(final.name + ".partial")  # checked before it replaces anything at ``final``

    def assemble(net: Path) -> None:  # the network graph, with its preprocessing in front, at ``partial``
        shutil.copyfile(net, partial)
        if frame_size is not None:
            h, w = (int(v) for v in frame_size)
            _with_preprocessing(partial, meta.preprocess, h, w, opset, dynamic_batch)
        try:
            check_onnx_model(partial, "the int8 graph")
        except ValueError as exc:
            raise graph_refused(opset, exc) from exc

    try:
        with tempfile.TemporaryDirectory() as tmp:
            fp32 = export_onnx(checkpoint, Path(tmp) / "fp32.onnx", opset=opset, dynamic_batch=dynamic_batch)
            net = Path(tmp) / "int8_net.onnx"
            modes = ["7bit-first", "7bit"] if weights == "auto" and check is not None else [weights]
            results = []
            for mode in modes:
                quantize_onnx(fp32, net, inputs, method=method, weights=mode)
                assemble(net)  # an opset ONNX Runtime refuses is named before any check
                if check is None:
                    break
                results.append(check_int8(fp32, net, check_x, check_w, mode))
                if results[-1].worst <= max_rmse_f_increase:
                    break
            else:
                raise Int8CheckError(
                    f"int8 misses the {100 * max_rmse_f_increase:g} % RMSE_F limit: "
                    + "; ".join(r.summary() for r in results)
                    + "; nothing was written (on frames the model was trained on fp32's own error is small and the ratio "
                      "large: check on a held-out split with --check-split)")
            write_check_metadata(partial, "7bit-first" if mode == "auto" else mode, results[-1] if results else None)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    os.replace(partial, final)
    return final
