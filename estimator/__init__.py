"""Images to wrenches: VFTS-Net, preprocessing, data, training, evaluation, filtering.

The model is the authors' (a ResNet-18 with a 6-output head, their parameter names, so their
released state_dicts load unchanged); the preprocessing is the released model's exact
pipeline; the reader takes the authors' dataset layout and pairs files by timestamp. Weights
load only from local paths, with ``torch.load(..., weights_only=True)``.
"""

from .augment import ColorJitter, hflip
from .checkpoint import CheckpointMeta, load_checkpoint, load_optimizer_state, save_checkpoint
from .model import VFTSNet, load_state_dict_compat
from .preprocess import PreprocessConfig, crop_box, preprocess, preprocess_batch, preprocess_tensor, resized_size
from .resnet import ResNet, load_torchvision_resnet18, resnet18

__all__ = [
    "CheckpointMeta",
    "ColorJitter",
    "PreprocessConfig",
    "ResNet",
    "VFTSNet",
    "crop_box",
    "hflip",
    "load_checkpoint",
    "load_optimizer_state",
    "load_state_dict_compat",
    "load_torchvision_resnet18",
    "preprocess",
    "preprocess_batch",
    "preprocess_tensor",
    "resized_size",
    "resnet18",
    "save_checkpoint",
]
