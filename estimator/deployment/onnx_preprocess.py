"""The released preprocessing as ONNX nodes in front of an exported VFTS-Net graph.

:func:`prepend_preprocessing` turns a graph that takes the network input ``image``
``(B, 3, 224, 224)`` float32 into one that takes camera frames ``frame`` ``(B, H, W, 3)`` BGR
uint8 (what ``vfts-export --frame-size H W`` writes). It computes the same thing as
:func:`~estimator.model.preprocess.preprocess_tensor` (bilinear resize with half-pixel centres and no
antialias, the crop, ``/ 255``, the optional normalization), but in the cheaper order that the
crop allows: slice out the source rows and columns that the crop's samples read (about half of a
640x480 frame), transpose and convert only those, and resize straight to the crop with ONNX
``Resize`` in ``tf_crop_and_resize`` mode, whose region of interest is set so that every output
pixel samples the source position that the full resize followed by the crop would (to float32
rounding of the positions).
"""

from __future__ import annotations

import math

import numpy as np

from estimator.model.preprocess import PreprocessConfig, crop_box, resized_size

__all__ = ["crop_first_window", "prepend_preprocessing"]

_PREFIX = "vfts_pre_"


def _axis_window(n_in: int, n_out: int, start: int, count: int) -> tuple[int, int, float, float] | None:
    """For one axis: the source window ``[lo, hi)`` read by outputs ``start .. start+count-1`` of
    a half-pixel resize ``n_in -> n_out``, and the ``tf_crop_and_resize`` roi ``(r0, r1)`` on that
    window that reproduces their sample positions; None when a sample falls outside the source
    (upscaling at the border, where torch clamps and the roi mode would extrapolate)."""
    scale = n_in / n_out
    first = (start + 0.5) * scale - 0.5
    last = (start + count - 1 + 0.5) * scale - 0.5
    if first < 0.0 or last > n_in - 1:
        return None
    lo = int(math.floor(first))
    hi = min(int(math.floor(last)) + 2, n_in)
    length = hi - lo
    if length < 2 or count < 2:
        return None
    # tf_crop_and_resize: x_in = r0 (L - 1) + x_out (r1 - r0) (L - 1) / (count - 1)
    r0 = (first - lo) / (length - 1)
    r1 = r0 + scale * (count - 1) / (length - 1)
    return lo, hi, r0, r1


def crop_first_window(height: int, width: int, cfg: PreprocessConfig) -> tuple[tuple[int, int, float, float], ...] | None:
    """The row and column windows (see :func:`_axis_window`) for an H x W frame, or None when the
    crop-first graph cannot reproduce the preprocessing (then the export traces it instead)."""
    top, left, ch, cw = crop_box(height, width, cfg)
    rh, rw = resized_size(height, width, cfg)
    if (rh, rw) == (height, width):
        rows, cols = (top, top + ch, 0.0, 1.0), (left, left + cw, 0.0, 1.0)  # no resize: a plain crop
        return rows, cols
    rows = _axis_window(height, rh, top, ch)
    cols = _axis_window(width, rw, left, cw)
    if rows is None or cols is None:
        return None
    return rows, cols


def prepend_preprocessing(model, cfg: PreprocessConfig, height: int, width: int):
    """Return ``model`` (an ``onnx.ModelProto`` whose first input is the network input) with the
    preprocessing of ``cfg`` for ``height`` x ``width`` BGR uint8 frames in front of it; the new
    input is ``frame`` ``(B, H, W, 3)`` uint8 with the old input's batch dimension.

    Raises ValueError when the geometry is not supported (:func:`crop_first_window` is None).
    """
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    windows = crop_first_window(height, width, cfg)
    if windows is None:
        raise ValueError(f"the crop-first preprocessing graph does not cover {height}x{width} frames with {cfg}")
    (r_lo, r_hi, y0, y1), (c_lo, c_hi, x0, x1) = windows
    _, _, ch, cw = crop_box(height, width, cfg)
    graph = model.graph
    net_input = graph.input[0]
    batch_dim = net_input.type.tensor_type.shape.dim[0]
    p = _PREFIX

    def const(name: str, value: np.ndarray) -> str:
        graph.initializer.append(numpy_helper.from_array(value, p + name))
        return p + name

    nodes = [
        helper.make_node("Slice", ["frame", const("starts", np.array([r_lo, c_lo], np.int64)),
                                   const("ends", np.array([r_hi, c_hi], np.int64)),
                                   const("axes", np.array([1, 2], np.int64))], [p + "window"]),
        helper.make_node("Transpose", [p + "window"], [p + "nchw"], perm=[0, 3, 1, 2]),
        helper.make_node("Cast", [p + "nchw"], [p + "float"], to=TensorProto.FLOAT),
        helper.make_node("Shape", [p + "float"], [p + "shape"]),
        helper.make_node("Slice", [p + "shape", const("zero", np.array([0], np.int64)), const("one", np.array([1], np.int64))],
                         [p + "batch"]),
        helper.make_node("Concat", [p + "batch", const("size_chw", np.array([3, ch, cw], np.int64))], [p + "sizes"], axis=0),
        helper.make_node("Resize", [p + "float", const("roi", np.array([0, 0, y0, x0, 1, 1, y1, x1], np.float32)), "",
                                    p + "sizes"], [p + "crop"], mode="linear",
                         coordinate_transformation_mode="tf_crop_and_resize"),
    ]
    # x / 255, then (x - mean) / std, folded into one multiply and one add per channel
    gain = np.full(3, 1.0 / 255.0)
    offset = np.zeros(3)
    if cfg.mean is not None:
        gain = gain / np.asarray(cfg.std)
        offset = -np.asarray(cfg.mean) / np.asarray(cfg.std)
    nodes.append(helper.make_node("Mul", [p + "crop", const("gain", gain.astype(np.float32).reshape(1, 3, 1, 1))],
                                  [p + "scaled" if cfg.mean is not None else net_input.name]))
    if cfg.mean is not None:
        nodes.append(helper.make_node("Add", [p + "scaled", const("offset", offset.astype(np.float32).reshape(1, 3, 1, 1))],
                                      [net_input.name]))
    frame = helper.make_tensor_value_info("frame", TensorProto.UINT8, [None, height, width, 3])
    frame.type.tensor_type.shape.dim[0].CopyFrom(batch_dim)
    graph.input.remove(net_input)
    graph.input.insert(0, frame)
    for i, node in enumerate(nodes):
        graph.node.insert(i, node)
    onnx.checker.check_model(model)
    return model
