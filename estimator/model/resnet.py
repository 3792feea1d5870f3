"""ResNet-18 with torchvision's module and parameter names, built with torch only.

torchvision is not a dependency of this library (its PyPI build does not import beside the CPU
torch), so the backbone lives here. The module tree, the parameter names and shapes, the
initialization and the forward pass are those of ``torchvision.models.resnet18``: a torchvision
ImageNet weights file (e.g. ``resnet18-f37072fd.pth``, ``IMAGENET1K_V1``) loads into
:func:`resnet18` with ``strict=True`` through :func:`load_torchvision_resnet18`.

Nothing here downloads anything: weights always come from a local path.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import torch
from torch import nn

#: Output channels of each of the four stages of ResNet-18.
STAGE_CHANNELS: tuple[int, ...] = (64, 128, 256, 512)
#: BasicBlocks per stage of ResNet-18.
STAGE_BLOCKS: tuple[int, ...] = (2, 2, 2, 2)
#: Feature size after global average pooling (input of ``fc``).
FEATURE_DIM = 512


def read_weights_file(path: str | os.PathLike[str], what: str = "weights file") -> object:
    """``torch.load(path, map_location="cpu", weights_only=True)`` with errors that name the file.

    Raises:
        FileNotFoundError: ``path`` does not exist (or is not a file).
        ValueError: the file cannot be read as a torch file of tensors and plain containers
            (truncated, corrupt, not a torch file, or holding arbitrary pickled objects).
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{what} not found: {str(p)!r}")
    try:
        return torch.load(p, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, EOFError, UnpicklingError, ... here
        reason = next((line.strip() for line in str(exc).splitlines() if line.strip()), "")[:200]
        raise ValueError(  # one line: torch's own messages run to several paragraphs
            f"{what} {str(p)!r} is not a readable checkpoint (truncated, corrupt, not a torch file, "
            f"or it holds objects other than tensors and plain containers): {type(exc).__name__}: {reason}"
        ) from exc


def _conv3x3(in_planes: int, out_planes: int, stride: int = 1) -> nn.Conv2d:
    return nn.Conv2d(in_planes, out_planes, kernel_size=3, stride=stride, padding=1, bias=False)


class BasicBlock(nn.Module):
    """torchvision's ``BasicBlock``: two 3x3 convolutions with a residual connection."""

    expansion = 1

    def __init__(self, inplanes: int, planes: int, stride: int = 1, downsample: nn.Module | None = None) -> None:
        super().__init__()
        self.conv1 = _conv3x3(inplanes, planes, stride)
        self.bn1 = nn.BatchNorm2d(planes)
        self.relu = nn.ReLU(inplace=True)
        self.conv2 = _conv3x3(planes, planes)
        self.bn2 = nn.BatchNorm2d(planes)
        self.downsample = downsample
        self.stride = stride

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, inplanes, H, W) -> (B, planes, H / stride, W / stride): the two convolutions plus the
        (downsampled) input, through a ReLU."""
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + identity)


class ResNet(nn.Module):
    """ResNet with BasicBlocks and torchvision's names: ``conv1, bn1, relu, maxpool, layer1..layer4,
    avgpool, fc``.

    Args:
        layers: number of BasicBlocks in each of the four stages ((2, 2, 2, 2) for ResNet-18).
        num_classes: outputs of ``fc``.
    """

    def __init__(self, layers: tuple[int, ...] = STAGE_BLOCKS, num_classes: int = 1000) -> None:
        super().__init__()
        if len(layers) != 4:
            raise ValueError(f"a ResNet has 4 stages, got layers={layers!r}")
        if num_classes < 1:
            raise ValueError(f"num_classes must be >= 1, got {num_classes}")
        self.inplanes = 64
        self.conv1 = nn.Conv2d(3, 64, kernel_size=7, stride=2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(kernel_size=3, stride=2, padding=1)
        self.layer1 = self._make_layer(STAGE_CHANNELS[0], layers[0], stride=1)
        self.layer2 = self._make_layer(STAGE_CHANNELS[1], layers[1], stride=2)
        self.layer3 = self._make_layer(STAGE_CHANNELS[2], layers[2], stride=2)
        self.layer4 = self._make_layer(STAGE_CHANNELS[3], layers[3], stride=2)
        self.avgpool = nn.AdaptiveAvgPool2d((1, 1))
        self.fc = nn.Linear(FEATURE_DIM, num_classes)
        # torchvision's initialization (zero_init_residual=False).
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.constant_(m.weight, 1)
                nn.init.constant_(m.bias, 0)

    def _make_layer(self, planes: int, blocks: int, stride: int) -> nn.Sequential:
        downsample = None
        if stride != 1 or self.inplanes != planes:
            downsample = nn.Sequential(
                nn.Conv2d(self.inplanes, planes, kernel_size=1, stride=stride, bias=False),
                nn.BatchNorm2d(planes),
            )
        mods: list[nn.Module] = [BasicBlock(self.inplanes, planes, stride, downsample)]
        self.inplanes = planes
        mods.extend(BasicBlock(planes, planes) for _ in range(1, blocks))
        return nn.Sequential(*mods)

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """The pooled features (B, 512) before ``fc``."""
        x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
        x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        return torch.flatten(self.avgpool(x), 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) float -> (B, num_classes) logits."""
        return self.fc(self.features(x))


def resnet18(num_classes: int = 1000) -> ResNet:
    """A randomly initialized ResNet-18 (torchvision's architecture and names). Downloads nothing."""
    return ResNet(STAGE_BLOCKS, num_classes=num_classes)


def load_torchvision_resnet18(path: str | os.PathLike[str]) -> ResNet:
    """A ResNet-18 holding the weights of a local torchvision ``resnet18`` state_dict file.

    The number of classes is read from the file's ``fc.weight`` (1000 for the ImageNet files).
    The file is read with ``weights_only=True``. Nothing is downloaded.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: the file is unreadable, is not a state_dict, or its keys or shapes are not
            those of a torchvision ResNet-18 (the message names the file and the offending keys).
    """
    state = read_weights_file(path, "torchvision resnet18 weights file")
    if not isinstance(state, Mapping) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise ValueError(f"torchvision resnet18 weights file {str(path)!r} does not hold a state_dict of tensors")
    fc_w = state.get("fc.weight")
    num_classes = int(fc_w.shape[0]) if isinstance(fc_w, torch.Tensor) and fc_w.ndim == 2 else 1000
    model = resnet18(num_classes=num_classes)
    check_state_dict(model, state, str(path))
    check_finite(state, str(path))
    model.load_state_dict(state, strict=True)
    return model


def check_state_dict(model: nn.Module, state: Mapping[str, torch.Tensor], source: str) -> None:
    """Raise a ValueError naming ``source`` unless ``state`` has exactly ``model``'s keys and shapes.

    The message lists the missing and unexpected keys (up to 10 of each) or the first shape mismatch.
    """
    expected = model.state_dict()
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    if missing or unexpected:
        parts = []
        if missing:
            parts.append(f"{len(missing)} missing key(s): {_preview(missing)}")
        if unexpected:
            parts.append(f"{len(unexpected)} unexpected key(s): {_preview(unexpected)}")
        raise ValueError(f"{source!r} does not match {type(model).__name__}: " + "; ".join(parts))
    for k, v in expected.items():
        got = state[k]
        if not isinstance(got, torch.Tensor):
            raise ValueError(f"{source!r}: entry {k!r} is a {type(got).__name__}, expected a tensor")
        if tuple(got.shape) != tuple(v.shape):
            raise ValueError(
                f"{source!r}: shape mismatch for {k!r}: file has {tuple(got.shape)}, "
                f"{type(model).__name__} expects {tuple(v.shape)}"
            )


def check_finite(state: Mapping[str, object], source: str) -> None:
    """Raise a ValueError naming ``source`` and the first floating-point tensor of ``state`` that
    holds NaN or inf, with how many of its values are non-finite: such weights predict NaN on
    every input (a corrupt file, or a training run that diverged)."""
    for key, value in state.items():
        if isinstance(value, torch.Tensor) and value.is_floating_point():
            bad = int((~torch.isfinite(value)).sum())
            if bad:
                raise ValueError(f"{source!r}: tensor {str(key)!r} holds {bad} non-finite value(s) (NaN or inf) "
                                 f"of {value.numel()}; the checkpoint is corrupt or its training diverged")


def _preview(keys: list[str], n: int = 10) -> str:
    shown = ", ".join(repr(k) for k in keys[:n])
    return shown + (f", ... ({len(keys) - n} more)" if len(keys) > n else "")
