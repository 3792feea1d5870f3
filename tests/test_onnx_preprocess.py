"""The preprocessing as ONNX nodes (vfts-export --frame-size): the same pixels as the torch path."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, preprocess, save_checkpoint
from estimator.deployment.backends import OnnxBackend, TorchBackend
from estimator.deployment.export import export_onnx
from estimator.model.checkpoint import library_version
from estimator.deployment.onnx_preprocess import crop_first_window, prepend_preprocessing

ort = pytest.importorskip("onnxruntime", reason="onnxruntime is the optional extra 'onnx'")
onnx = pytest.importorskip("onnx", reason="the ONNX graph needs the onnx package (extra 'onnx')")


def _identity_model(batch: int | None = 1):
    """A graph ``image (B, 3, 224, 224) -> out``: with the preprocessing in front it returns its pixels."""
    from onnx import TensorProto, helper

    image = helper.make_tensor_value_info("image", TensorProto.FLOAT, [batch, 3, 224, 224])
    out = helper.make_tensor_value_info("out", TensorProto.FLOAT, [batch, 3, 224, 224])
    graph = helper.make_graph([helper.make_node("Identity", ["image"], ["out"])], "identity", [image], [out])
    return helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])


def _frame(seed: int, h: int, w: int) -> np.ndarray:
    img = np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)
    img[:, w // 2 :, 0] = 255  # a sharp edge, where sample positions matter most
    return img


@pytest.mark.parametrize("cfg", [PreprocessConfig(), PreprocessConfig(gripper="pneumatic"),
                                 PreprocessConfig(mean=(0.4, 0.5, 0.6), std=(0.2, 0.25, 0.3)),
                                 PreprocessConfig(resize_short=480, crop_top=100)])
@pytest.mark.parametrize("size", [(480, 640), (720, 1280), (300, 400)])
def test_crop_first_nodes_give_the_torch_pixels(cfg: PreprocessConfig, size: tuple[int, int]) -> None:
    h, w = size
    if crop_first_window(h, w, cfg) is None:
        pytest.skip(f"{h}x{w} with {cfg} falls back to the traced pipeline (tested below)")
    model = prepend_preprocessing(_identity_model(), cfg, h, w)
    session = ort.InferenceSession(model.SerializeToString(), providers=["CPUExecutionProvider"])
    img = _frame(1, h, w)
    got = session.run(None, {"frame": img[None]})[0][0]
    want = preprocess(img, cfg).numpy()
    # ONNX Runtime derives each sample position from the float32 roi, torch from a float32
    # scale: positions differ by ~1e-4 px on a 1280-px frame, pixels by at most about that
    # fraction of a full-range edge (2e-4 is a twentieth of a grey level)
    scale = 1.0 if cfg.std is None else 1.0 / min(cfg.std)
    assert np.max(np.abs(got - want)) < 2e-4 * scale


def test_the_window_covers_about_half_of_a_camera_frame() -> None:
    (r_lo, r_hi, _, _), (c_lo, c_hi, _, _) = crop_first_window(480, 640, PreprocessConfig())
    assert (r_lo, r_hi, c_lo, c_hi) == (89, 480, 103, 495)
    assert (r_hi - r_lo) * (c_hi - c_lo) < 0.5 * 480 * 640


def test_upscaling_at_the_border_falls_back_to_the_traced_pipeline(tmp_path) -> None:
    """A 240x320 frame is upscaled to 275 rows and the crop's last row samples beyond the last
    source row, where torch clamps: no crop-first window; the export traces the torch code."""
    cfg = PreprocessConfig()
    assert crop_first_window(240, 320, cfg) is None
    with pytest.raises(ValueError, match="does not cover 240x320"):
        prepend_preprocessing(_identity_model(), cfg, 240, 320)
    torch.manual_seed(0)
    net = VFTSNet().eval()
    meta = CheckpointMeta(gripper="tendon", preprocess=cfg, dropout=0.0, loss_weight_c=None, target_mean=None,
                          residual_cov=None, library_version=library_version())
    save_checkpoint(tmp_path / "net.pt", net, meta)
    backend = OnnxBackend(export_onnx(tmp_path / "net.pt", tmp_path / "small.onnx", frame_size=(240, 320)))
    img = _frame(2, 240, 320)
    want = TorchBackend(net)(preprocess(img, cfg)[None])
    got = backend.run_frames(img[None])
    assert np.max(np.abs(got - want)) <= 1e-4 * np.max(np.abs(want))


def test_a_dynamic_batch_of_frames(tmp_path) -> None:
    torch.manual_seed(1)
    net = VFTSNet().eval()
    cfg = PreprocessConfig()
    meta = CheckpointMeta(gripper="tendon", preprocess=cfg, dropout=0.0, loss_weight_c=None, target_mean=None,
                          residual_cov=None, library_version=library_version())
    save_checkpoint(tmp_path / "net.pt", net, meta)
    backend = OnnxBackend(export_onnx(tmp_path / "net.pt", tmp_path / "b.onnx", dynamic_batch=True, frame_size=(480, 640)))
    frames = np.stack([_frame(3, 480, 640), _frame(4, 480, 640)])
    got = backend.run_frames(frames)
    want = TorchBackend(net)(torch.stack([preprocess(f, cfg) for f in frames]))
    assert got.shape == (2, 6)
    assert np.max(np.abs(got - want)) <= 1e-4 * np.max(np.abs(want))
