"""What an int8 VFTS-Net graph computes on either kind of x86 CPU: an exact numpy emulation of
ONNX Runtime's U8S8 convolutions with and without 16-bit saturation.

Why the CPU matters. ONNX Runtime runs a QDQ graph's convolutions as uint8 activations times
int8 weights (U8S8) in its MLAS library. Which kernel runs is picked from the CPU's features
(``onnxruntime/core/mlas/lib/platform.cpp``, ONNX Runtime 1.32): with AVX2 the U8S8 GEMM and
the symmetric convolution kernels are ``MlasGemmU8S8KernelAvx2`` / ``MlasConvSymDispatchAvx2``,
with AVX-512 BW/DQ/VL ``...Avx512Core``; both multiply with ``VPMADDUBSW``, which adds each
*pair* of adjacent byte products ``a[2j] * w[2j] + a[2j+1] * w[2j+1]`` into a signed 16-bit
integer with saturation, before ``VPMADDWD`` widens the pairs to 32 bits. With AVX-VNNI or
AVX-512 VNNI (``...AvxVnni``, ``...Avx512Vnni``: ``VPDPBUSD(S)``, four products straight into
32 bits) or AMX (``MlasGemmU8S8DispatchAmx``) nothing is held in 16 bits. So on an x86 CPU
without VNNI a pair saturates when ``|a1 w1 + a2 w2| > 32767``; ``a`` is the raw uint8
activation (0..255: MLAS subtracts the zero point afterwards, from the row and column sums)
and ``w`` the int8 weight. The pairs run along the convolution's reduction axis ordered
(kernel row, kernel column, input channel), input channel fastest: ONNX Runtime reorders the
filters so (``QLinearConv``'s NHWC im2col + QGEMM path, and the ``ConvSym`` path, which
packs blocks of 4 input channels per kernel position).

As ``a >= 0``, ``|a1 w1 + a2 w2| <= 255 max(|w1 + w2|, |w1|, |w2|)`` and 255 * 128 = 32640
fits: a pair can saturate only if ``|w1 + w2| >= 129``, two weights of one sign. 7-bit weights
(``reduce_range``: ``|w| <= 64``) never can; full 8-bit per-channel weights, whose largest
weight in each filter is 127, can wherever two large weights of one sign meet two bright inputs. :func:`saturation_bound` says whether a graph can saturate at all,
:class:`Int8Emulator` computes what it does on real inputs.

:class:`Int8Emulator` runs the network part of an int8 graph from ``vfts-export --int8`` (input
``image``; the ops :func:`~estimator.deployment.quantize.quantize_onnx` writes: QuantizeLinear,
DequantizeLinear, Conv, Add, Relu, MaxPool, GlobalAveragePool, Flatten, Gemm) in numpy: each
quantized Conv as integers, the way ONNX Runtime's fused ``QLinearConv`` does (int32
accumulation of raw uint8 x int8 products, zero-point correction, int32 bias, float
requantization), everything else in float as the QDQ graph says. ``saturate=False`` is what a
VNNI CPU computes (it agrees with ONNX Runtime on one; ``tests/test_int8.py`` checks it),
``saturate=True`` what an AVX2 or AVX-512 CPU without VNNI computes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

__all__ = ["EmulationResult", "Int8Emulator", "MIN_SATURATING_PAIR", "SaturationBound", "saturation_bound"]

INT16_MAX = 32767
INT16_MIN = -32768
#: The smallest |w1| + |w2| of a weight pair that can saturate with uint8 inputs (255 * 129 > 32767).
MIN_SATURATING_PAIR = INT16_MAX // 255 + 1


# ----------------------------------------------------------------------------------------------
# The graph


def _arrays(model) -> dict[str, np.ndarray]:
    from onnx import numpy_helper

    return {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}


def _attrs(node) -> dict[str, object]:
    import onnx

    return {a.name: onnx.helper.get_attribute_value(a) for a in node.attribute}


@dataclass(frozen=True)
class _QConv:
    """One quantized convolution, its weights in ONNX Runtime's order: (kh * kw * cin, cout) int8."""

    name: str
    w: np.ndarray  # (K, N) int32 values of the int8 weights, K ordered (kh, kw, cin)
    kernel: tuple[int, int]
    stride: tuple[int, int]
    pads: tuple[int, int, int, int]
    w_scale: np.ndarray  # (N,) float32
    bias: np.ndarray | None  # (N,) int32 values, scale x_scale * w_scale


@dataclass(frozen=True)
class SaturationBound:
    """Whether a graph's weights allow a saturating pair at all, whatever the inputs.

    ``worst_pair`` is the largest |w1 + w2| of any adjacent weight pair; a pair saturates only
    if it is at least :data:`MIN_SATURATING_PAIR` (129). ``pairs`` counts those pairs per conv.
    """

    worst_pair: int
    pairs: dict[str, int] = field(default_factory=dict)

    @property
    def can_saturate(self) -> bool:
        """Whether some adjacent weight pair reaches :data:`MIN_SATURATING_PAIR`, so some input could
        saturate a pair sum."""
        return self.worst_pair >= MIN_SATURATING_PAIR


@dataclass
class EmulationResult:
    """Outputs of :meth:`Int8Emulator.run` and how often pairs saturated.

    ``outputs`` (B, 6) float64; ``saturated`` the number of saturated pair sums per conv (0
    without ``saturate``); ``pair_sums`` how many pair sums each conv computed (per batch).
    """

    outputs: np.ndarray
    saturated: dict[str, int]
    pair_sums: dict[str, int]

    @property
    def total_saturated(self) -> int:
        """The saturated pair sums of all convs together."""
        return int(sum(self.saturated.values()))


class Int8Emulator:
    """The network part of an int8 QDQ graph (input ``image``, (B, 3, crop, crop) float32) in numpy.

    Raises:
        ValueError: a graph with an operator this emulator does not know (e.g. a frames graph's
            preprocessing: emulate the plain graph), or a Conv whose weights are not symmetric int8.
    """

    OPS = ("QuantizeLinear", "DequantizeLinear", "Conv", "Add", "Relu", "MaxPool", "GlobalAveragePool", "Flatten", "Gemm")

    def __init__(self, path: str | os.PathLike[str]) -> None:
        import onnx

        model = onnx.load(str(path))
        self.nodes = list(model.graph.node)
        unknown = sorted({n.op_type for n in self.nodes} - set(self.OPS))
        if unknown:
            raise ValueError(f"{path}: the int8 emulator does not know {', '.join(unknown)} (emulate the plain graph)")
        self.consts = _arrays(model)
        self.input_name = model.graph.input[0].name
        self.output_name = model.graph.output[0].name
        producer = {o: n for n in self.nodes for o in n.output}
        self.qconvs: dict[str, _QConv] = {}
        for node in self.nodes:
            if node.op_type != "Conv":
                continue
            xq, wq = producer.get(node.input[0]), producer.get(node.input[1])
            if not (xq is not None and xq.op_type == "DequantizeLinear" and wq is not None
                    and wq.op_type == "DequantizeLinear" and wq.input[0] in self.consts):
                continue  # a float Conv: run as float
            w = self.consts[wq.input[0]]
            if w.dtype != np.int8 or (len(wq.input) > 2 and np.any(self.consts[wq.input[2]] != 0)):
                raise ValueError(f"{path}: Conv {node.name!r} has weights that are not symmetric int8")
            a = _attrs(node)
            if a.get("group", 1) != 1 or any(d != 1 for d in a.get("dilations", [1, 1])):
                raise ValueError(f"{path}: Conv {node.name!r} is grouped or dilated (not emulated)")
            n_out, c_in, kh, kw = w.shape
            bias = None
            if len(node.input) > 2 and node.input[2]:
                bq = producer[node.input[2]]
                bias = self.consts[bq.input[0]].astype(np.int64)
            self.qconvs[node.name] = _QConv(
                name=node.name, w=w.transpose(2, 3, 1, 0).reshape(kh * kw * c_in, n_out).astype(np.int32),
                kernel=(kh, kw), stride=tuple(a.get("strides", [1, 1])), pads=tuple(a.get("pads", [0, 0, 0, 0])),
                w_scale=np.asarray(self.consts[wq.input[1]], np.float32).reshape(-1), bias=bias)

    # -- static bound -------------------------------------------------------------------------

    def bound(self) -> SaturationBound:
        """:class:`SaturationBound` of this graph's weights."""
        worst, pairs = 0, {}
        for c in self.qconvs.values():
            s = _pair_abs_sums(c.w)
            worst = max(worst, int(s.max()))
            pairs[c.name] = int(np.count_nonzero(s >= MIN_SATURATING_PAIR))
        return SaturationBound(worst_pair=worst, pairs=pairs)

    # -- running ------------------------------------------------------------------------------

    def run(self, x: np.ndarray, saturate: bool = False) -> EmulationResult:
        """The graph's output for a (B, 3, crop, crop) float32 batch, as a VNNI CPU computes it
        (``saturate=False``) or an x86 CPU without VNNI (``saturate=True``)."""
        env: dict[str, np.ndarray] = dict(self.consts)
        env[self.input_name] = np.ascontiguousarray(x, np.float32)
        saturated: dict[str, int] = {}
        pair_sums: dict[str, int] = {}
        # the uint8 tensors behind DequantizeLinear outputs, for the integer convolutions
        raw: dict[str, tuple[np.ndarray, float, int]] = {}
        # int32 sums of the integer convolutions and the two uint8 inputs of each Add, for the
        # QuantizeLinear after them: ONNX Runtime's QLinearConv and QLinearAdd requantize from those
        fused: dict[str, tuple] = {}
        for node in self.nodes:
            op, ins = node.op_type, [env[i] if i else None for i in node.input]
            a = _attrs(node)
            if op == "QuantizeLinear" and node.input[0] in fused:
                out = _requantize(fused[node.input[0]], ins[1], ins[2])
            elif op == "QuantizeLinear":
                out = _quantize(ins[0], ins[1], ins[2] if len(ins) > 2 else None, int(a.get("axis", 1)))
            elif op == "DequantizeLinear":
                out = _dequantize(ins[0], ins[1], ins[2] if len(ins) > 2 else None, int(a.get("axis", 1)))
                if ins[0].dtype == np.uint8 and np.size(ins[1]) == 1:
                    zp = int(np.asarray(ins[2]).reshape(-1)[0]) if len(ins) > 2 else 0
                    raw[node.output[0]] = (ins[0], float(np.asarray(ins[1]).reshape(-1)[0]), zp)
            elif op == "Conv" and node.name in self.qconvs and node.input[0] in raw:
                out, acc, n_sat, n_pairs = self._qconv(self.qconvs[node.name], *raw[node.input[0]], saturate)
                saturated[node.name], pair_sums[node.name] = n_sat, n_pairs
                fused[node.output[0]] = ("conv", acc, np.float32(raw[node.input[0]][1]) * self.qconvs[node.name].w_scale)
            elif op == "Conv":
                out = _float_conv(ins[0], ins[1], ins[2] if len(ins) > 2 else None, a)
            elif op == "Add":
                out = (ins[0] + ins[1]).astype(np.float32)
                if node.input[0] in raw and node.input[1] in raw:
                    fused[node.output[0]] = ("add", raw[node.input[0]], raw[node.input[1]])
            elif op == "Relu":
                out = np.maximum(ins[0], 0)
            elif op == "MaxPool":
                out = _maxpool(ins[0], a)
            elif op == "GlobalAveragePool":
                out = ins[0].mean(axis=(2, 3), keepdims=True, dtype=np.float32)
            elif op == "Flatten":
                ax = int(a.get("axis", 1))
                out = ins[0].reshape(int(np.prod(ins[0].shape[:ax])), -1)
            else:  # Gemm
                out = _gemm(ins[0], ins[1], ins[2] if len(ins) > 2 else None, a)
            env[node.output[0]] = out
        return EmulationResult(outputs=np.asarray(env[self.output_name], np.float64), saturated=saturated,
                               pair_sums=pair_sums)

    @staticmethod
    def _qconv(c: _QConv, xq: np.ndarray, x_scale: float, x_zp: int,
               saturate: bool) -> tuple[np.ndarray, np.ndarray, int, int]:
        """One quantized Conv as ONNX Runtime's integer kernels compute it: the float32 output and
        the int32 sums (B, N, Ho, Wo), the saturated pair sums and all pair sums."""
        b = xq.shape[0]
        cols, ho, wo = _im2col(xq, c.kernel, c.stride, c.pads, x_zp)  # (B * Ho * Wo, K) uint8, K (kh, kw, cin)
        k, n = c.w.shape
        # raw u8 x s8 products, summed exactly (float64 holds these integers exactly)
        acc = np.rint(cols.astype(np.float64) @ c.w.astype(np.float64)).astype(np.int64)
        n_sat = 0
        if saturate:
            corr, n_sat = _saturation_correction(cols, c.w)
            acc += corr
        acc -= x_zp * c.w.sum(axis=0, dtype=np.int64)[None, :]  # the activation zero point, from the column sums
        if c.bias is not None:
            acc += c.bias[None, :]
        out = acc.astype(np.float32) * (np.float32(x_scale) * c.w_scale)[None, :]
        out = out.reshape(b, ho, wo, n).transpose(0, 3, 1, 2)
        acc = acc.reshape(b, ho, wo, n).transpose(0, 3, 1, 2)
        return np.ascontiguousarray(out), acc, n_sat, cols.shape[0] * ((k + 1) // 2) * n


def _pair_abs_sums(w: np.ndarray) -> np.ndarray:
    """|w[2j] + w[2j+1]| for each adjacent pair along K (padded with a zero weight), (K/2, N).

    With uint8 inputs ``|a1 w1 + a2 w2| <= 255 max(|w1 + w2|, |w1|, |w2|)``, and 255 * 128 fits
    in 16 bits: only a pair whose sum reaches :data:`MIN_SATURATING_PAIR` in magnitude (two
    weights of one sign) can saturate."""
    k = w.shape[0]
    wi = w.astype(np.int32)
    if k % 2:
        wi = np.vstack([wi, np.zeros((1, w.shape[1]), np.int32)])
    return np.abs(wi[0::2] + wi[1::2])


def _saturation_correction(cols: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, int]:
    """What VPMADDUBSW's 16-bit saturation changes in the exact sums ``cols @ w``: (M, N) int64, and
    how many pair sums saturated. Only pairs with |w1| + |w2| >= 129 can, so only those are formed."""
    m, k = cols.shape
    if k % 2:
        cols = np.hstack([cols, np.zeros((m, 1), cols.dtype)])
        w = np.vstack([w, np.zeros((1, w.shape[1]), w.dtype)])
    corr = np.zeros((m, w.shape[1]), np.int64)
    j, col = np.nonzero(_pair_abs_sums(w) >= MIN_SATURATING_PAIR)
    if j.size:  # keep the pairs whose largest inputs on these frames can reach the limit
        top = cols.max(axis=0).astype(np.int32)
        reach = np.abs(top[2 * j] * w[2 * j, col] + top[2 * j + 1] * w[2 * j + 1, col])
        j, col = j[reach > INT16_MAX], col[reach > INT16_MAX]
    if j.size == 0:
        return corr, 0
    a1, a2 = cols[:, 2 * j].astype(np.int32), cols[:, 2 * j + 1].astype(np.int32)  # (M, L)
    s = a1 * w[2 * j, col][None, :] + a2 * w[2 * j + 1, col][None, :]
    d = np.clip(s, INT16_MIN, INT16_MAX) - s
    hit = d != 0
    touched = np.flatnonzero(hit.any(axis=0))  # the few pairs that saturate on some output pixel
    if touched.size:
        np.add.at(corr.T, col[touched], d[:, touched].T.astype(np.int64))
    return corr, int(np.count_nonzero(hit))


def _im2col(xq: np.ndarray, kernel: tuple[int, int], stride: tuple[int, int], pads: tuple[int, int, int, int],
            pad_value: int) -> tuple[np.ndarray, int, int]:
    """(B, C, H, W) uint8 -> (B * Ho * Wo, kh * kw * C) uint8, padded with the zero point (the value of 0.0)."""
    b, c, h, w = xq.shape
    kh, kw = kernel
    t, l, bo, r = pads
    x = np.full((b, h + t + bo, w + l + r, c), pad_value, np.uint8)
    x[:, t:t + h, l:l + w, :] = xq.transpose(0, 2, 3, 1)
    win = np.lib.stride_tricks.sliding_window_view(x, (kh, kw), axis=(1, 2))  # (B, Hp-kh+1, Wp-kw+1, C, kh, kw)
    win = win[:, ::stride[0], ::stride[1]]
    ho, wo = win.shape[1], win.shape[2]
    cols = win.transpose(0, 1, 2, 4, 5, 3).reshape(b * ho * wo, kh * kw * c)
    return np.ascontiguousarray(cols), ho, wo


def _axis_shape(v: np.ndarray, x: np.ndarray, axis: int) -> np.ndarray:
    v = np.asarray(v)
    if v.size == 1:
        return v.reshape(())
    shape = [1] * x.ndim
    shape[axis] = v.size
    return v.reshape(shape)


def _quantize(x: np.ndarray, scale: np.ndarray, zp: np.ndarray | None, axis: int) -> np.ndarray:
    """ONNX QuantizeLinear: saturate(round_half_even(x / scale) + zero_point)."""
    dtype = np.uint8 if zp is None else np.asarray(zp).dtype
    info = np.iinfo(dtype)
    s = _axis_shape(np.asarray(scale, np.float32), x, axis)
    z = 0 if zp is None else _axis_shape(np.asarray(zp).astype(np.int32), x, axis)
    q = np.rint(x.astype(np.float32) / s) + z
    return np.clip(q, info.min, info.max).astype(dtype)


def _requantize(fused: tuple, y_scale: np.ndarray, y_zp: np.ndarray | None) -> np.ndarray:
    """uint8 output of a fused QLinearConv (int32 sums times x_scale * w_scale / y_scale, per
    channel) or QLinearAdd ((a - za) * sa / sy + (b - zb) * sb / sy), in float32 as ONNX Runtime."""
    sy = np.float32(np.asarray(y_scale).reshape(-1)[0])
    zy = 0 if y_zp is None else int(np.asarray(y_zp).reshape(-1)[0])
    if fused[0] == "conv":
        _, acc, scale = fused
        v = acc.astype(np.float32) * (scale / sy).astype(np.float32)[None, :, None, None]
    else:
        _, (qa, sa, za), (qb, sb, zb) = fused
        v = ((qa.astype(np.int32) - za).astype(np.float32) * np.float32(np.float32(sa) / sy)
             + (qb.astype(np.int32) - zb).astype(np.float32) * np.float32(np.float32(sb) / sy))
    return np.clip(np.rint(v) + zy, 0, 255).astype(np.uint8)


def _dequantize(x: np.ndarray, scale: np.ndarray, zp: np.ndarray | None, axis: int) -> np.ndarray:
    s = _axis_shape(np.asarray(scale, np.float32), x, axis)
    z = 0 if zp is None else _axis_shape(np.asarray(zp).astype(np.int64), x, axis)
    return ((x.astype(np.int64) - z).astype(np.float32) * s).astype(np.float32)


def _float_conv(x: np.ndarray, w: np.ndarray, bias: np.ndarray | None, a: dict) -> np.ndarray:
    n, c, kh, kw = w.shape
    xs = x.astype(np.float64)
    pads = tuple(a.get("pads", [0, 0, 0, 0]))
    stride = tuple(a.get("strides", [1, 1]))
    b, _, h, wd = xs.shape
    t, l, bo, r = pads
    xp = np.zeros((b, h + t + bo, wd + l + r, c))
    xp[:, t:t + h, l:l + wd, :] = xs.transpose(0, 2, 3, 1)
    win = np.lib.stride_tricks.sliding_window_view(xp, (kh, kw), axis=(1, 2))[:, ::stride[0], ::stride[1]]
    ho, wo = win.shape[1], win.shape[2]
    out = win.transpose(0, 1, 2, 4, 5, 3).reshape(b * ho * wo, -1) @ w.transpose(2, 3, 1, 0).reshape(-1, n)
    if bias is not None:
        out = out + bias[None, :]
    return out.reshape(b, ho, wo, n).transpose(0, 3, 1, 2).astype(np.float32)


def _maxpool(x: np.ndarray, a: dict) -> np.ndarray:
    kh, kw = a["kernel_shape"]
    sh, sw = a.get("strides", [1, 1])
    t, l, bo, r = a.get("pads", [0, 0, 0, 0])
    b, c, h, w = x.shape
    xp = np.full((b, c, h + t + bo, w + l + r), -np.inf, np.float32)
    xp[:, :, t:t + h, l:l + w] = x
    win = np.lib.stride_tricks.sliding_window_view(xp, (kh, kw), axis=(2, 3))[:, :, ::sh, ::sw]
    return win.max(axis=(4, 5))


def _gemm(a_: np.ndarray, b_: np.ndarray, c_: np.ndarray | None, a: dict) -> np.ndarray:
    x = a_.T if a.get("transA", 0) else a_
    y = b_.T if a.get("transB", 0) else b_
    out = float(a.get("alpha", 1.0)) * (x.astype(np.float64) @ y.astype(np.float64))
    if c_ is not None:
        out = out + float(a.get("beta", 1.0)) * c_
    return out.astype(np.float32)


def saturation_bound(path: str | os.PathLike[str]) -> SaturationBound:
    """:meth:`Int8Emulator.bound` of the int8 graph at ``path``."""
    return Int8Emulator(path).bound()
