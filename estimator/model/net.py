"""VFTS-Net: a ResNet-18 that regresses the 6-axis wrench from one image.

The architecture and parameter names are the authors' (``prediction/model.py`` of
Healthcare-Robotics/visual-force-torque), so their released state_dicts load unchanged:

- ``conv_layers`` = ``Sequential(conv1, bn1, relu, maxpool, layer1, layer2, layer3, layer4, avgpool)``
  of a ResNet-18 (indices 0..8; 2, 3 and 8 hold no parameters);
- ``fc_layers`` = ``Sequential(Dropout(dropout), Linear(512, 6))``.

Output: the raw wrench ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m (the released model's targets
are neither scaled nor normalized). Input: the preprocessed image, see :mod:`estimator.model.preprocess`.
Constructing a model downloads nothing; ImageNet initialization comes from a local file through
:meth:`VFTSNet.from_torchvision_backbone`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import torch
from torch import nn

from estimator.model.resnet import FEATURE_DIM, check_finite, check_state_dict, read_weights_file, resnet18

#: Number of outputs: ``[Fx, Fy, Fz, Tx, Ty, Tz]``.
NUM_OUTPUTS = 6

# torchvision resnet18 child name -> index in VFTSNet.conv_layers
_TV_TO_CONV_INDEX: dict[str, int] = {"conv1": 0, "bn1": 1, "layer1": 4, "layer2": 5, "layer3": 6, "layer4": 7}


class VFTSNet(nn.Module):
    """The authors' VFTS model: ResNet-18 features (512) -> Dropout -> Linear(512, 6).

    Args:
        dropout: dropout probability before the linear head (0.0 for the released tendon-gripper
            model, 0.25 for the pneumatic one).
    """

    def __init__(self, dropout: float = 0.0) -> None:
        super().__init__()
        if not 0.0 <= float(dropout) < 1.0:
            raise ValueError(f"dropout must be in [0, 1), got {dropout}")
        r = resnet18()
        self.conv_layers = nn.Sequential(
            r.conv1, r.bn1, r.relu, r.maxpool, r.layer1, r.layer2, r.layer3, r.layer4, r.avgpool
        )
        self.fc_layers = nn.Sequential(nn.Dropout(float(dropout)), nn.Linear(FEATURE_DIM, NUM_OUTPUTS))

    @property
    def dropout(self) -> float:
        """The head's dropout probability."""
        return float(self.fc_layers[0].p)

    @staticmethod
    def check_input(x: torch.Tensor) -> None:
        """Raise a ValueError unless ``x`` is a float tensor of shape (B, 3, H, W)."""
        if not isinstance(x, torch.Tensor):
            raise ValueError(f"VFTSNet expects a torch.Tensor of shape (B, 3, 224, 224), got {type(x).__name__}")
        if x.ndim != 4:
            raise ValueError(
                f"VFTSNet expects a 4-D tensor (B, 3, 224, 224), got {x.ndim}-D shape {tuple(x.shape)}"
                + (" (add a batch axis with x.unsqueeze(0))" if x.ndim == 3 else "")
            )
        if x.shape[1] != 3:
            raise ValueError(f"VFTSNet expects 3 channels (BGR) on axis 1, got shape {tuple(x.shape)}")
        if not x.is_floating_point():
            raise ValueError(f"VFTSNet expects a floating-point tensor (preprocessed, in [0, 1]), got dtype {x.dtype}")

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) float -> the backbone's pooled features (B, 512)."""
        self.check_input(x)
        return torch.flatten(self.conv_layers(x), 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 3, 224, 224) float (BGR in [0, 1] for the released model) -> (B, 6) wrench
        ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in N and N·m.

        Other spatial sizes run (the pooling is adaptive) but the released model saw 224x224.
        """
        return self.fc_layers(self.features(x))

    @classmethod
    def from_torchvision_backbone(cls, path: str | os.PathLike[str], dropout: float = 0.0) -> "VFTSNet":
        """A VFTSNet whose backbone holds a local torchvision ``resnet18`` weights file (ImageNet init).

        Maps ``conv1 -> conv_layers.0``, ``bn1 -> .1``, ``layer1..4 -> .4..7``; the file's ``fc`` is
        ignored and the 6-output head keeps its random initialization. Nothing is downloaded.

        Raises:
            FileNotFoundError: the file does not exist.
            ValueError: it is unreadable, is not a torchvision ResNet-18, or a tensor holds NaN or
                inf (names the file and the tensor).
        """
        state = read_weights_file(path, "torchvision resnet18 weights file")
        if not isinstance(state, Mapping):
            raise ValueError(f"torchvision resnet18 weights file {str(path)!r} does not hold a state_dict")
        check_finite(state, str(path))  # named by the file's own keys
        model = cls(dropout=dropout)
        mapped: dict[str, torch.Tensor] = {}
        unexpected: list[str] = []
        for key, value in state.items():
            head, _, rest = str(key).partition(".")
            if head == "fc":
                continue
            if head not in _TV_TO_CONV_INDEX or not rest:
                unexpected.append(str(key))
                continue
            mapped[f"{_TV_TO_CONV_INDEX[head]}.{rest}"] = value
        if unexpected:
            raise ValueError(
                f"torchvision resnet18 weights file {str(path)!r} has keys that are not ResNet-18's: "
                + ", ".join(repr(k) for k in unexpected[:10])
            )
        check_state_dict(model.conv_layers, mapped, str(path))
        model.conv_layers.load_state_dict(mapped, strict=True)
        return model


def load_state_dict_compat(model: VFTSNet, state_dict: Mapping[str, torch.Tensor], source: str) -> None:
    """Load the authors' state_dict (or one saved from :class:`VFTSNet`) into ``model`` in place.

    Accepts ``conv_layers.*`` keys, the gradcam variant's ``conv_layers_1.*`` (mapped to
    ``conv_layers.``), a DataParallel ``module.`` prefix, and ``fc_layers.1.*``.

    Raises:
        ValueError: naming ``source`` (the file the state_dict came from) and listing the missing
            and unexpected keys, or the first shape mismatch, or the first tensor holding NaN or
            inf.
    """
    if not isinstance(state_dict, Mapping):
        raise ValueError(f"{source!r} does not hold a state_dict (got {type(state_dict).__name__})")
    mapped: dict[str, torch.Tensor] = {}
    for key, value in state_dict.items():
        k = str(key)
        if k.startswith("module."):
            k = k[len("module.") :]
        if k.startswith("conv_layers_1."):
            k = "conv_layers." + k[len("conv_layers_1.") :]
        mapped[k] = value
    if "conv1.weight" in mapped and "conv_layers.0.weight" not in mapped:
        raise ValueError(
            f"{source!r} looks like a torchvision resnet18 state_dict (keys 'conv1.*', 'layer1.*', ...), "
            "not a VFTS-Net checkpoint; use VFTSNet.from_torchvision_backbone() for an ImageNet initialization"
        )
    check_state_dict(model, mapped, source)
    check_finite(mapped, source)  # NaN or inf weights would predict NaN on every frame
    model.load_state_dict(mapped, strict=True)
