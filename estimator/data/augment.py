"""Training augmentations: the authors' "lighting" colour jitter and the mirror flip, torch only.

Both work on preprocessed tensors in [0, 1] whose channels are in the camera's **BGR** order.
"""

from __future__ import annotations

from typing import Protocol

import torch



class JitterFactors(Protocol):
    """The colour jitter's factors (a training config's ``jitter``:
    :class:`estimator.training.config.JitterConfig`)."""

    brightness: float
    contrast: float
    saturation: float
    hue: float

#: torchvision's grayscale weights for channels (0, 1, 2) taken as (R, G, B).
GRAY_WEIGHTS: tuple[float, float, float] = (0.2989, 0.587, 0.114)

#: Wrench components that change sign under a horizontal image flip: Fy, Tx, Tz.
FLIP_NEGATED_AXES: tuple[int, ...] = (1, 3, 5)


def _grayscale(img: torch.Tensor) -> torch.Tensor:
    """torchvision's ``rgb_to_grayscale`` on channels as given: 0.2989 c0 + 0.587 c1 + 0.114 c2, shape (..., 1, H, W)."""
    c0, c1, c2 = img.unbind(dim=-3)
    return (GRAY_WEIGHTS[0] * c0 + GRAY_WEIGHTS[1] * c1 + GRAY_WEIGHTS[2] * c2).unsqueeze(-3)


def _blend(img1: torch.Tensor, img2: torch.Tensor, ratio: float) -> torch.Tensor:
    return (ratio * img1 + (1.0 - ratio) * img2).clamp(0.0, 1.0)


def adjust_brightness(img: torch.Tensor, factor: float) -> torch.Tensor:
    """``img * factor`` clamped to [0, 1] (torchvision semantics)."""
    return _blend(img, torch.zeros_like(img), factor)


def adjust_contrast(img: torch.Tensor, factor: float) -> torch.Tensor:
    """Blend with the mean of the grayscale image (per image), clamped to [0, 1]."""
    mean = _grayscale(img).mean(dim=(-3, -2, -1), keepdim=True)
    return _blend(img, mean, factor)


def adjust_saturation(img: torch.Tensor, factor: float) -> torch.Tensor:
    """Blend with the grayscale image, clamped to [0, 1]."""
    return _blend(img, _grayscale(img), factor)


class ColorJitter:
    """torchvision's ``ColorJitter`` for float tensors, with an explicit ``torch.Generator``.

    Factors are drawn uniformly in ``[max(0, 1 - x), 1 + x]`` and the adjustments are applied in a
    random order (``torch.randperm(4)``, then one uniform draw per enabled adjustment, as
    torchvision does). A parameter of 0 disables that adjustment (and draws nothing).

    Compatibility note: the authors applied torchvision's jitter to **BGR** tensors, so its
    grayscale weights 0.2989 R + 0.587 G + 0.114 B (used by contrast and saturation) were applied
    to (B, G, R), i.e. with the R and B weights swapped. This class reproduces that: it weights
    the channels as given, 0.2989 * channel 0 + 0.587 * channel 1 + 0.114 * channel 2.

    Args:
        brightness: brightness jitter amount >= 0 (0.5 in the released training).
        contrast: contrast jitter amount >= 0 (0.5 in the released training).
        saturation: saturation jitter amount >= 0 (0.5 in the released training).
        hue: must be 0 (hue jitter is not implemented; the released model used hue 0).
    """

    def __init__(self, brightness: float = 0.5, contrast: float = 0.5, saturation: float = 0.5, hue: float = 0.0) -> None:
        for name, v in (("brightness", brightness), ("contrast", contrast), ("saturation", saturation)):
            if not float(v) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {v}")
        if hue != 0:
            raise NotImplementedError(
                f"hue jitter is not implemented (got hue={hue}); the released VFTS model was trained with hue=0 "
                "(the authors' 'lighting' transform)"
            )
        self.brightness = float(brightness)
        self.contrast = float(contrast)
        self.saturation = float(saturation)
        self.hue = 0.0

    def sample(self, generator: torch.Generator | None = None) -> tuple[list[int], dict[str, float]]:
        """Draw the order (indices 0 brightness, 1 contrast, 2 saturation, 3 hue) and the factors."""
        order = torch.randperm(4, generator=generator).tolist()
        factors: dict[str, float] = {}
        for name in ("brightness", "contrast", "saturation"):
            x = getattr(self, name)
            if x > 0:
                lo, hi = max(0.0, 1.0 - x), 1.0 + x
                factors[name] = float(torch.empty(1).uniform_(lo, hi, generator=generator))
        return order, factors

    @staticmethod
    def apply(img: torch.Tensor, order: list[int], factors: dict[str, float]) -> torch.Tensor:
        """Apply given factors in the given order to (..., 3, H, W) float in [0, 1]."""
        fns = {0: ("brightness", adjust_brightness), 1: ("contrast", adjust_contrast), 2: ("saturation", adjust_saturation)}
        out = img
        for i in order:
            if i in fns and fns[i][0] in factors:
                name, fn = fns[i]
                out = fn(out, factors[name])
        return out

    def __call__(self, img: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """(3, H, W) float in [0, 1] -> jittered (3, H, W) in [0, 1]; a (B, 3, H, W) batch gets one draw for all.

        The input is not modified.
        """
        if not isinstance(img, torch.Tensor) or img.ndim not in (3, 4) or img.shape[-3] != 3:
            shape = tuple(img.shape) if isinstance(img, torch.Tensor) else type(img).__name__
            raise ValueError(f"ColorJitter expects a (3, H, W) or (B, 3, H, W) tensor, got {shape}")
        if not img.is_floating_point():
            raise ValueError(f"ColorJitter expects a float tensor in [0, 1], got dtype {img.dtype}")
        order, factors = self.sample(generator)
        return self.apply(img, order, factors)

    def __repr__(self) -> str:
        return f"ColorJitter(brightness={self.brightness}, contrast={self.contrast}, saturation={self.saturation}, hue=0.0)"


def hflip(image: torch.Tensor, wrench: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Mirror an image left-right and the wrench with it: Fy, Tx and Tz change sign.

    Args:
        image: (3, H, W) or (B, 3, H, W); flipped along the last (width) axis.
        wrench: (..., 6) ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m.

    Returns:
        New tensors (the inputs are not modified).

    Why this rule: the image's horizontal axis corresponds to the sensor's y axis, so the flip is
    the reflection M = diag(1, -1, 1) of sensor space. A force is a polar vector and maps to
    M F = (Fx, -Fy, Fz). A torque is an axial vector (T = r x F), which under a reflection
    (det M = -1) maps to det(M) M T = -diag(1, -1, 1) T = (-Tx, Ty, -Tz). Hence Fy, Tx and Tz
    are negated and Fx, Fz, Ty are kept, which is the authors' rule. (Their crop is 12 px left of
    centre, so a flipped crop does not show exactly the region a mirrored scene would.)
    """
    if not isinstance(image, torch.Tensor) or image.ndim not in (3, 4) or image.shape[-3] != 3:
        shape = tuple(image.shape) if isinstance(image, torch.Tensor) else type(image).__name__
        raise ValueError(f"hflip expects an image (3, H, W) or (B, 3, H, W), got {shape}")
    if not isinstance(wrench, torch.Tensor) or wrench.ndim < 1 or wrench.shape[-1] != 6:
        shape = tuple(wrench.shape) if isinstance(wrench, torch.Tensor) else type(wrench).__name__
        raise ValueError(f"hflip expects a wrench (..., 6) [Fx, Fy, Fz, Tx, Ty, Tz], got {shape}")
    sign = torch.ones(6, dtype=wrench.dtype, device=wrench.device)
    sign[list(FLIP_NEGATED_AXES)] = -1
    return torch.flip(image, dims=(-1,)), wrench * sign


class TrainAugment:
    """Training augmentation ``(image, wrench, generator) -> (image, wrench)``: colour jitter, then
    (when ``hflip``) a horizontal flip with p=0.5 that negates Fy, Tx and Tz."""

    def __init__(self, jitter: ColorJitter | None, hflip: bool = False) -> None:
        self.jitter = jitter
        self.hflip = bool(hflip)

    def __call__(self, image: torch.Tensor, wrench: torch.Tensor,
                 generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        if self.jitter is not None:
            image = self.jitter(image, generator)
        if self.hflip and float(torch.rand(1, generator=generator)) < 0.5:
            image, wrench = hflip(image, wrench)
        return image, wrench

    def __repr__(self) -> str:
        return f"TrainAugment(jitter={self.jitter!r}, hflip={self.hflip})"


def train_augment(jitter: JitterFactors, flip: bool) -> TrainAugment:
    """The augmentation a training config asks for: :class:`ColorJitter` with ``jitter``'s factors
    (none when all are 0), then the mirror flip when ``flip``."""
    j = jitter
    if j.brightness == 0 and j.contrast == 0 and j.saturation == 0 and j.hue == 0:
        return TrainAugment(None, flip)
    return TrainAugment(ColorJitter(brightness=j.brightness, contrast=j.contrast, saturation=j.saturation, hue=j.hue),
                        flip)
