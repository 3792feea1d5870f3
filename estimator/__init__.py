"""Images to wrenches: VFTS-Net, preprocessing, data, training, evaluation, filtering.

The model is the authors' (a ResNet-18 with a 6-output head, their parameter names, so their
released state_dicts load unchanged); the preprocessing is the released model's exact
pipeline; the reader takes the authors' dataset layout and pairs files by timestamp. Weights
load only from local paths, with ``torch.load(..., weights_only=True)``. Without torch
installed only the torch-free modules import (``estimator.dataset_layout``, for recorders).
"""

import warnings as _warnings

# `python -m estimator.train` (and torchrun -m, vfts-eval's `python -m estimator.evaluate`, ...)
# imports this package first, which imports those modules for the names below; runpy then warns
# that the module is already imported, a RuntimeWarning on every run that is no mistake of the
# user's. Only that warning, only for this package's modules, is silenced.
_warnings.filterwarnings("ignore", message=r"'estimator\.[a-z_]+' found in sys\.modules after import of package "
                         r"'estimator'", category=RuntimeWarning)

try:
    import torch as _torch  # noqa: F401
except ModuleNotFoundError as _exc:  # a recorder without torch: only the torch-free modules
    if _exc.name != "torch":
        raise
    _HAVE_TORCH = False
else:
    _HAVE_TORCH = True

if _HAVE_TORCH:
    from .augment import ColorJitter, hflip
    from .checkpoint import CheckpointMeta, load_checkpoint, load_optimizer_state, save_checkpoint
    from .config import TrainConfig, load_config
    from .effort_baseline import EffortMLP
    from .evaluate import evaluate_checkpoint
    from .filtering import ButterworthFilter, ExponentialSmoother, FilteredSource, KalmanConfig, WrenchKalmanFilter
    from .image_check import ImageCheckConfig, ImageChecker, ImageStats
    from .live import LiveConfig, VisualWrenchSensor
    from .metrics import evaluate_arrays, rmse_force, rmse_torque
    from .model import VFTSNet, load_state_dict_compat
    from .preprocess import (PreprocessConfig, crop_box, preprocess, preprocess_array, preprocess_batch, preprocess_tensor,
                             resized_size)
    from .resnet import ResNet, load_torchvision_resnet18, resnet18
    # From the command-line module, not .trainer: importing estimator.train here, before the name
    # `train` is bound, keeps `estimator.train` the function even after `import estimator.train`.
    from .train import TrainResult, train

__all__ = [
    "ButterworthFilter",
    "CheckpointMeta",
    "ColorJitter",
    "EffortMLP",
    "ExponentialSmoother",
    "FilteredSource",
    "KalmanConfig",
    "ImageCheckConfig",
    "ImageChecker",
    "ImageStats",
    "LiveConfig",
    "TrainConfig",
    "TrainResult",
    "VisualWrenchSensor",
    "WrenchKalmanFilter",
    "evaluate_arrays",
    "evaluate_checkpoint",
    "load_config",
    "rmse_force",
    "rmse_torque",
    "train",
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
    "preprocess_array",
    "preprocess_batch",
    "preprocess_tensor",
    "resized_size",
    "resnet18",
    "save_checkpoint",
]


if not _HAVE_TORCH:

    def __getattr__(name: str) -> object:
        """Without torch, the package's names say so (``estimator.dataset_layout`` works without it)."""
        if name in __all__:
            raise ImportError(f"estimator.{name} needs torch, which is not installed; the dataset layout and "
                              "writer (estimator.dataset_layout) work without it")
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
