"""Tests of estimator.model.preprocess (the released model's exact geometry) and estimator.data.augment."""

from __future__ import annotations


import numpy as np
import pytest
import torch
import torch.nn.functional as F

from estimator.data.augment import ColorJitter, adjust_contrast, adjust_saturation, hflip
from estimator.model.preprocess import (
    PreprocessConfig,
    crop_box,
    preprocess,
    preprocess_array,
    preprocess_batch,
    preprocess_tensor,
    resized_size,
)

TENDON = PreprocessConfig()
PNEUMATIC = PreprocessConfig(gripper="pneumatic")


def random_frame(seed: int = 0, h: int = 480, w: int = 640) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, size=(h, w, 3), dtype=np.uint8)


# ---------------------------------------------------------------- geometry


def test_geometry_640x480() -> None:
    assert resized_size(480, 640) == (275, 366)
    assert crop_box(480, 640, TENDON) == (51, 59, 224, 224)
    assert crop_box(480, 640, PNEUMATIC) == (51, 84, 224, 224)
    # The crop touches the bottom edge and ends at the documented columns.
    top, left, h, w = crop_box(480, 640, TENDON)
    assert top + h == 275 and left + w == 283
    assert crop_box(480, 640, PNEUMATIC)[1] + 224 == 308
    # General formula W' = int(275 W / H), left = W'//2 - 124.
    assert resized_size(720, 1280) == (275, 488)
    assert crop_box(720, 1280, TENDON) == (51, 244 - 124, 224, 224)
    assert crop_box(480, 640, PreprocessConfig(crop_left=10)) == (51, 10, 224, 224)


def test_output_dtype_range_and_bgr_kept() -> None:
    out = preprocess(random_frame())
    assert out.shape == (3, 224, 224) and out.dtype == torch.float32
    assert float(out.min()) >= 0.0 and float(out.max()) <= 1.0
    blue = np.zeros((480, 640, 3), np.uint8)
    blue[..., 0] = 255  # pure blue in OpenCV's BGR
    b = preprocess(blue)
    # bilinear weights sum to 1 within float rounding, whatever kernel the thread count picks
    assert torch.allclose(b[0], torch.ones_like(b[0]), atol=1e-6) and torch.all(b[1:] == 0.0)


@pytest.mark.parametrize("cfg", [TENDON, PNEUMATIC])
def test_matches_independent_interpolate(cfg: PreprocessConfig) -> None:
    img = random_frame(1)
    t = torch.from_numpy(img).permute(2, 0, 1).contiguous()[None].float() / 255.0  # as ToTensor
    r = F.interpolate(t, size=(275, 366), mode="bilinear", align_corners=False, antialias=False)
    left = 59 if cfg.gripper == "tendon" else 84
    expected = r[0, :, 51:275, left : left + 224]
    assert torch.equal(preprocess(img, cfg), expected)
    # Not the antialiased resize (torchvision >= 0.17 default) and not a squash to 224.
    aa = F.interpolate(t, size=(275, 366), mode="bilinear", align_corners=False, antialias=True)
    assert not torch.allclose(preprocess(img, cfg), aa[0, :, 51:275, left : left + 224], atol=1e-3)


def test_crop_location_on_a_marked_image() -> None:
    # A frame whose value encodes the column: after the resize the crop's first column must come
    # from original x = (59 + 0.5) * 640 / 366 - 0.5 = 103.5.
    cols = np.tile(np.arange(640, dtype=np.float64) / 639 * 255, (480, 1))
    img = np.repeat(np.round(cols)[..., None], 3, axis=2).astype(np.uint8)
    out = preprocess(img)
    x0 = float(out[0, 0, 0]) * 639
    assert abs(x0 - 103.5) < 1.0


def test_batch_equals_stacked_single() -> None:
    frames = [random_frame(s) for s in range(3)]
    stacked = torch.stack([preprocess(f, PNEUMATIC) for f in frames])
    assert torch.equal(preprocess_batch(frames, PNEUMATIC), stacked)
    assert torch.equal(preprocess_batch(np.stack(frames), PNEUMATIC), stacked)
    mixed = [random_frame(0), random_frame(1, 720, 1280)]
    out = preprocess_batch(mixed)
    assert out.shape == (2, 3, 224, 224)
    assert torch.equal(out[1], preprocess(mixed[1]))
    # preprocess_tensor is the same code path on float input.
    t = torch.from_numpy(np.stack(frames)).permute(0, 3, 1, 2).float() / 255.0
    assert torch.equal(preprocess_tensor(t, PNEUMATIC), stacked)


def test_normalization() -> None:
    cfg = PreprocessConfig(mean=(0.5, 0.25, 0.0), std=(0.5, 0.25, 2.0))
    img = random_frame(2)
    plain = preprocess(img)
    norm = preprocess(img, cfg)
    assert torch.allclose(norm[0], (plain[0] - 0.5) / 0.5)
    assert torch.allclose(norm[1], (plain[1] - 0.25) / 0.25)
    assert torch.allclose(norm[2], plain[2] / 2.0)
    with pytest.raises(ValueError, match="together"):
        PreprocessConfig(mean=(0.5, 0.5, 0.5))
    with pytest.raises(ValueError, match="std"):
        PreprocessConfig(mean=(0.5, 0.5, 0.5), std=(0.0, 1.0, 1.0))


def test_config_dict_round_trip() -> None:
    cfg = PreprocessConfig(gripper="pneumatic", crop_left=80, mean=(0.1, 0.2, 0.3), std=(1.0, 2.0, 3.0))
    d = cfg.to_dict()
    assert d["mean"] == [0.1, 0.2, 0.3] and d["crop_left"] == 80
    assert PreprocessConfig.from_dict(d) == cfg
    assert PreprocessConfig.from_dict({}) == TENDON
    with pytest.raises(ValueError, match="crop_sise"):
        PreprocessConfig.from_dict({"crop_sise": 224})
    with pytest.raises(ValueError, match="gripper"):
        PreprocessConfig(gripper="soft")


def test_bad_inputs_raise() -> None:
    with pytest.raises(ValueError, match="3-D"):
        preprocess(np.zeros((480, 640), np.uint8))
    with pytest.raises(ValueError, match="3 channels"):
        preprocess(np.zeros((480, 640, 4), np.uint8))
    with pytest.raises(ValueError, match="uint8.*float32"):
        preprocess(np.zeros((480, 640, 3), np.float32))
    with pytest.raises(ValueError, match="numpy array"):
        preprocess(torch.zeros(480, 640, 3))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="smaller than the 224x224 crop"):
        preprocess(np.zeros((200, 640, 3), np.uint8))
    with pytest.raises(ValueError, match="smaller than the 224x224 crop"):
        crop_box(480, 100, TENDON)
    with pytest.raises(ValueError, match="does not fit"):
        preprocess(random_frame(), PreprocessConfig(crop_left=200))
    with pytest.raises(ValueError, match="4-D"):
        preprocess_batch(np.zeros((480, 640, 3), np.uint8))
    with pytest.raises(ValueError, match="image 1"):
        preprocess_batch([random_frame(), np.zeros((480, 640), np.uint8)])
    with pytest.raises(ValueError, match="float"):
        preprocess_tensor(torch.zeros(1, 3, 480, 640, dtype=torch.uint8))
    with pytest.raises(ValueError, match=r"\(B, 3, H, W\)"):
        preprocess_tensor(torch.zeros(3, 480, 640))


# ---------------------------------------------------------------- augment


def test_jitter_deterministic_and_in_range() -> None:
    img = torch.rand(3, 32, 48, generator=torch.Generator().manual_seed(0))
    jit = ColorJitter()
    a = jit(img, torch.Generator().manual_seed(7))
    b = jit(img, torch.Generator().manual_seed(7))
    c = jit(img, torch.Generator().manual_seed(8))
    assert torch.equal(a, b)
    assert not torch.equal(a, c)
    assert float(a.min()) >= 0.0 and float(a.max()) <= 1.0
    assert a.shape == img.shape
    order, factors = jit.sample(torch.Generator().manual_seed(7))
    assert sorted(order) == [0, 1, 2, 3]
    assert set(factors) == {"brightness", "contrast", "saturation"}
    assert all(0.5 <= f <= 1.5 for f in factors.values())
    assert torch.equal(ColorJitter.apply(img, order, factors), a)


def test_jitter_identity_and_brightness() -> None:
    img = torch.rand(3, 16, 16, generator=torch.Generator().manual_seed(1))
    ones = {"brightness": 1.0, "contrast": 1.0, "saturation": 1.0}
    assert torch.allclose(ColorJitter.apply(img, [0, 1, 2, 3], ones), img, atol=1e-7)
    assert torch.equal(ColorJitter(0.0, 0.0, 0.0)(img, torch.Generator().manual_seed(0)), img)
    const = torch.full((3, 8, 8), 0.6)
    half = ColorJitter.apply(const, [0], {"brightness": 0.5})
    assert torch.allclose(half, torch.full((3, 8, 8), 0.3))
    # A brightness factor of 1.8 saturates 0.6 at 1.
    assert torch.allclose(ColorJitter.apply(const, [0], {"brightness": 1.8}), torch.ones(3, 8, 8))
    with pytest.raises(NotImplementedError, match="hue"):
        ColorJitter(hue=0.1)


def test_jitter_grayscale_weights_apply_to_channels_as_given() -> None:
    # Saturation 0 gives the grayscale image; with BGR input the 0.2989 weight lands on channel 0 (B).
    img = torch.zeros(3, 2, 2)
    img[0] = 1.0
    gray = adjust_saturation(img, 0.0)
    assert torch.allclose(gray, torch.full((3, 2, 2), 0.2989))
    img2 = torch.zeros(3, 2, 2)
    img2[2] = 1.0
    assert torch.allclose(adjust_saturation(img2, 0.0), torch.full((3, 2, 2), 0.114))
    # Contrast 0 gives the mean of the grayscale image everywhere.
    x = torch.rand(3, 4, 4, generator=torch.Generator().manual_seed(2))
    g = 0.2989 * x[0] + 0.587 * x[1] + 0.114 * x[2]
    assert torch.allclose(adjust_contrast(x, 0.0), torch.full_like(x, float(g.mean())), atol=1e-6)


def test_hflip_rule() -> None:
    img = torch.arange(2 * 3 * 2 * 4, dtype=torch.float32).reshape(2, 3, 2, 4)
    w = torch.tensor([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [-1.0, -2.0, -3.0, -4.0, -5.0, -6.0]])
    fi, fw = hflip(img, w)
    assert torch.equal(fw, torch.tensor([[1.0, -2.0, 3.0, -4.0, 5.0, -6.0], [-1.0, 2.0, -3.0, 4.0, -5.0, 6.0]]))
    assert torch.equal(fi[..., 0], img[..., 3]) and torch.equal(fi[..., 3], img[..., 0])
    assert torch.equal(fi[:, :, 1, :], img[:, :, 1, :].flip(-1))
    ii, ww = hflip(fi, fw)
    assert torch.equal(ii, img) and torch.equal(ww, w)
    # Single image and a 1-D wrench; inputs untouched.
    single, w1 = hflip(img[0], w[0])
    assert single.shape == (3, 2, 4) and torch.equal(w1, fw[0])
    assert torch.equal(w[0], torch.tensor([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]))
    with pytest.raises(ValueError, match="wrench"):
        hflip(img, torch.zeros(2, 5))
    with pytest.raises(ValueError, match="image"):
        hflip(torch.zeros(4, 2, 2), torch.zeros(6))


@pytest.mark.parametrize("cfg", [TENDON, PNEUMATIC, PreprocessConfig(mean=(0.4, 0.5, 0.6), std=(0.2, 0.25, 0.3)),
                                 PreprocessConfig(resize_short=480, crop_top=100)])
@pytest.mark.parametrize("size", [(480, 640), (720, 1280)])
def test_preprocess_array_is_the_same_pipeline(cfg: PreprocessConfig, size: tuple[int, int]) -> None:
    """The live fast path (OpenCV resize) equals the torch path up to float rounding of the
    sample positions; resize_short=480 on a 480-row frame skips the resize."""
    img = random_frame(3, *size)
    fast = preprocess_array(img, cfg)
    assert fast.shape == (1, 3, 224, 224) and fast.dtype == np.float32 and fast.flags.c_contiguous
    ref = preprocess(img, cfg).numpy()
    scale = 1.0 if cfg.std is None else 1.0 / min(cfg.std)
    assert np.max(np.abs(fast[0] - ref)) < 1e-4 * scale
    # a sharp edge is where the two could differ most: still the same within rounding
    edge = np.zeros(size + (3,), np.uint8)
    edge[:, size[1] // 2:] = 255
    assert np.max(np.abs(preprocess_array(edge, cfg)[0] - preprocess(edge, cfg).numpy())) < 1e-4 * scale


def test_preprocess_array_rejects_bad_frames() -> None:
    with pytest.raises(ValueError, match="dtype uint8"):
        preprocess_array(np.zeros((480, 640, 3), np.float32))
    with pytest.raises(ValueError, match="3 channels"):
        preprocess_array(np.zeros((480, 640, 4), np.uint8))
    with pytest.raises(ValueError, match="smaller than the 224x224 crop"):
        preprocess_array(np.zeros((200, 640, 3), np.uint8))
