"""The released VFTS model's exact preprocessing; one code path for training and inference.

Pipeline (the authors' ``RPFTTransforms`` test pipeline with ``TRANSFORM: [crop, lighting]``,
without the training-only jitter, which lives in :mod:`estimator.data.augment`):

1. the OpenCV frame stays **BGR** (no channel swap) and is scaled to [0, 1] (``/ 255``);
2. it is resized so that its **short side is 275 px** with bilinear interpolation,
   ``align_corners=False`` and ``antialias=False`` (torchvision <= 0.16 tensor ``Resize(275)``);
   the long side becomes ``int(275 * long / short)``: 640x480 -> 366x275 (W x H);
3. a fixed **bottom-centre 224x224 crop**: rows [51, 275), and columns [59, 283) for the tendon
   gripper (left = W'//2 - 124) or [84, 308) for the pneumatic one (left = W'//2 - 99);
4. no mean/std normalization (the released model), unless ``mean`` and ``std`` are given.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from robot_io.util.config import ConfigBase, check_fields

#: Grippers with a known crop.
GRIPPERS: tuple[str, ...] = ("tendon", "pneumatic")


@dataclass(frozen=True)
class PreprocessConfig(ConfigBase):
    """Geometry and normalization of the network input.

    Attributes:
        gripper: ``"tendon"`` (the hard gripper; authors' ``crop``) or ``"pneumatic"`` (the soft
            gripper; authors' ``crop_soft``); it picks the default crop column.
        resize_short: the short side after resizing (px).
        crop_size: side of the square crop (px).
        crop_top: first row of the crop in the resized image (px); 51 = 275 - 224, i.e. the crop
            touches the bottom edge.
        crop_left: first column of the crop in the resized image (px); None: ``W'//2 - (crop_size + 25)//2``
            (tendon, 124 at 224) or ``W'//2 - (crop_size - 26)//2`` (pneumatic, 99 at 224), with
            ``W' = int(resize_short * W / H)``.
        mean, std: per-channel normalization ``(x - mean) / std`` in the image's channel order
            (BGR); None for both: no normalization (the released model).
    """

    gripper: str = "tendon"
    resize_short: int = 275
    crop_size: int = 224
    crop_top: int = 51
    crop_left: int | None = None
    mean: tuple[float, float, float] | None = None
    std: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.gripper not in GRIPPERS:
            raise ValueError(f"gripper must be one of {GRIPPERS}, got {self.gripper!r}")
        for name in ("resize_short", "crop_size"):
            v = getattr(self, name)
            if v < 1:
                raise ValueError(f"{name} must be a positive int (px), got {v!r}")
        if self.crop_top < 0:
            raise ValueError(f"crop_top must be an int >= 0 (px), got {self.crop_top!r}")
        if self.crop_left is not None and self.crop_left < 0:
            raise ValueError(f"crop_left must be None or an int >= 0 (px), got {self.crop_left!r}")
        if self.crop_size > self.resize_short:
            raise ValueError(f"crop_size {self.crop_size} is larger than resize_short {self.resize_short}")
        if (self.mean is None) != (self.std is None):
            raise ValueError("mean and std must be given together (or both None for no normalization)")
        if self.mean is not None:
            mean = tuple(float(v) for v in self.mean)
            std = tuple(float(v) for v in self.std)  # type: ignore[union-attr]
            if any(s <= 0 for s in std):
                raise ValueError(f"std must be > 0, got mean={mean}, std={std}")
            object.__setattr__(self, "mean", mean)
            object.__setattr__(self, "std", std)


DEFAULT_CONFIG = PreprocessConfig()


def resized_size(height: int, width: int, cfg: PreprocessConfig = DEFAULT_CONFIG) -> tuple[int, int]:
    """(H', W') after resizing an H x W image so that its short side is ``cfg.resize_short``.

    The long side is ``int(resize_short * long / short)`` (torchvision's rule): 480x640 -> (275, 366).
    """
    if height < 1 or width < 1:
        raise ValueError(f"image size must be positive, got {height}x{width} (H x W)")
    s = cfg.resize_short
    if width <= height:
        return int(s * height / width), s
    return s, int(s * width / height)


def crop_box(height: int, width: int, cfg: PreprocessConfig = DEFAULT_CONFIG) -> tuple[int, int, int, int]:
    """The crop ``(top, left, h, w)`` in resized pixels for an original H x W image.

    The resized size is :func:`resized_size`; for 480x640 that is (275, 366) and the crop is
    (51, 59, 224, 224) (tendon) or (51, 84, 224, 224) (pneumatic).

    Raises:
        ValueError: the image is smaller than the crop, or the crop does not fit in the resized image.
    """
    c = cfg.crop_size
    if height < c or width < c:
        raise ValueError(
            f"image {height}x{width} (H x W) is smaller than the {c}x{c} crop; the network expects camera "
            "frames (640x480 for the released model), not upscaled thumbnails"
        )
    rh, rw = resized_size(height, width, cfg)
    if cfg.crop_left is not None:
        left = cfg.crop_left
    elif cfg.gripper == "tendon":
        left = rw // 2 - (c + 25) // 2
    else:
        left = rw // 2 - (c - 26) // 2
    top = cfg.crop_top
    if top < 0 or left < 0 or top + c > rh or left + c > rw:
        raise ValueError(
            f"the {c}x{c} crop at (top={top}, left={left}) does not fit in the resized {rh}x{rw} image "
            f"(from {height}x{width}, H x W)"
        )
    return top, left, c, c


def preprocess_tensor(x: torch.Tensor, cfg: PreprocessConfig = DEFAULT_CONFIG) -> torch.Tensor:
    """(B, 3, H, W) float in [0, 1], channels in the camera's BGR order -> (B, 3, crop, crop) float32.

    Resize (bilinear, align_corners=False, antialias=False), crop, optional normalization.
    The channel order is kept as given.
    """
    if not isinstance(x, torch.Tensor):
        raise ValueError(f"preprocess_tensor expects a torch.Tensor (B, 3, H, W), got {type(x).__name__}")
    if x.ndim != 4 or x.shape[1] != 3:
        raise ValueError(f"preprocess_tensor expects shape (B, 3, H, W) with 3 channels (BGR), got {tuple(x.shape)}")
    if not x.is_floating_point():
        raise ValueError(f"preprocess_tensor expects a float tensor in [0, 1], got dtype {x.dtype}")
    h, w = int(x.shape[2]), int(x.shape[3])
    top, left, ch, cw = crop_box(h, w, cfg)
    rh, rw = resized_size(h, w, cfg)
    x = x.to(torch.float32)
    if (rh, rw) != (h, w):
        x = F.interpolate(x, size=(rh, rw), mode="bilinear", align_corners=False, antialias=False)
    x = x[:, :, top : top + ch, left : left + cw]
    if cfg.mean is not None:
        mean = torch.tensor(cfg.mean, dtype=torch.float32).view(1, 3, 1, 1)
        std = torch.tensor(cfg.std, dtype=torch.float32).view(1, 3, 1, 1)
        x = (x - mean) / std
    return x.contiguous()


def _check_image(image: object, what: str = "image") -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise ValueError(f"{what} must be a numpy array (H, W, 3) BGR uint8, got {type(image).__name__}")
    if image.ndim != 3:
        raise ValueError(f"{what} must be 3-D (H, W, 3) BGR uint8, got {image.ndim}-D shape {image.shape}")
    if image.shape[2] != 3:
        raise ValueError(f"{what} must have 3 channels (BGR) on the last axis, got shape {image.shape}")
    if image.dtype != np.uint8:
        raise ValueError(f"{what} must have dtype uint8 (an OpenCV BGR frame), got {image.dtype}")
    return image


def _uint8_to_tensor(images: np.ndarray) -> torch.Tensor:
    """(B, H, W, 3) uint8 -> (B, 3, H, W) float32 in [0, 1]."""
    t = torch.from_numpy(np.ascontiguousarray(images))
    return t.permute(0, 3, 1, 2).to(torch.float32).div_(255.0)


def preprocess(image: np.ndarray, cfg: PreprocessConfig = DEFAULT_CONFIG) -> torch.Tensor:
    """One OpenCV frame (H, W, 3) BGR uint8 -> the network input (3, 224, 224) float32.

    BGR kept, values in [0, 1] (unless ``cfg`` normalizes).

    Raises:
        ValueError: wrong type, dimensions, channel count or dtype, or an image too small for the crop.
    """
    img = _check_image(image)
    return preprocess_tensor(_uint8_to_tensor(img[None]), cfg)[0]


def preprocess_array(image: np.ndarray, cfg: PreprocessConfig = DEFAULT_CONFIG) -> np.ndarray:
    """One OpenCV frame (H, W, 3) BGR uint8 -> the network input as a numpy batch of one,
    (1, 3, 224, 224) float32, C-contiguous: the live sensor's fast path.

    The same steps as :func:`preprocess` (BGR kept, [0, 1], bilinear resize without antialias,
    the crop, the optional normalization), with OpenCV's bilinear resize of the float image in
    place of torch's. Both use half-pixel centres; OpenCV computes the sample positions in double
    precision and torch in single, so pixels differ by a few 1e-5 (of the [0, 1] range; a
    hundredth of a grey level). ``tests/test_preprocess.py`` bounds it at 1e-4.

    Raises:
        ValueError: wrong type, dimensions, channel count or dtype, or an image too small for the crop.
    """
    img = _check_image(image)
    h, w = img.shape[:2]
    top, left, ch, cw = crop_box(h, w, cfg)
    rh, rw = resized_size(h, w, cfg)
    x = img.astype(np.float32)
    if (rh, rw) != (h, w):
        x = cv2.resize(x, (rw, rh), interpolation=cv2.INTER_LINEAR)
    x = x[top : top + ch, left : left + cw]
    if cfg.mean is None:
        x = x * np.float32(1.0 / 255.0)
    else:
        mean = np.asarray(cfg.mean, np.float32)
        std = np.asarray(cfg.std, np.float32)
        x = (x * np.float32(1.0 / 255.0) - mean) / std
    return np.ascontiguousarray(x.transpose(2, 0, 1))[None]


def preprocess_batch(
    images: Sequence[np.ndarray] | np.ndarray, cfg: PreprocessConfig = DEFAULT_CONFIG
) -> torch.Tensor:
    """Frames (a sequence of (H, W, 3) BGR uint8, or one (B, H, W, 3) array) -> (B, 3, 224, 224).

    Equal to stacking :func:`preprocess` of each frame; frames of one size are resized in one call.
    """
    if isinstance(images, np.ndarray):
        if images.ndim != 4:
            raise ValueError(f"a batch array must be 4-D (B, H, W, 3) BGR uint8, got shape {images.shape}")
        batch = list(images)
    else:
        batch = list(images)
    if not batch:
        raise ValueError("preprocess_batch needs at least one image")
    for i, img in enumerate(batch):
        _check_image(img, f"image {i}")
    if len({img.shape for img in batch}) == 1:
        return preprocess_tensor(_uint8_to_tensor(np.stack(batch)), cfg)
    return torch.stack([preprocess(img, cfg) for img in batch])
