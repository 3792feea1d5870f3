"""Images to wrenches: VFTS-Net, its data, training, evaluation and deployment, one subpackage
for each job.

- :mod:`estimator.model`: VFTS-Net, the Effort Baseline, the released preprocessing, checkpoints.
- :mod:`estimator.data`: the authors' dataset layout, pairing, splits, the recorder, tensors.
- :mod:`estimator.training`: the training config, loss and loop.
- :mod:`estimator.evaluation`: a checkpoint's error on a split, in the paper's figures.
- :mod:`estimator.deployment`: the live sensor, its image check and filters, ONNX and int8.
- :mod:`estimator.synthetic`: synthetic datasets from the simulated Stretch (harness side).
- :mod:`estimator.cli`: ``vfts-train``, ``vfts-eval``, ``vfts-export``, ``vfts-synth``, ``vfts-record``.

The model is the authors' (a ResNet-18 with a 6-output head, their parameter names, so their
released state_dicts load unchanged); the preprocessing is the released model's exact
pipeline; the reader takes the authors' dataset layout and pairs files by timestamp. Weights
load only from local paths, with ``torch.load(..., weights_only=True)``.

The names below are imported on first use, so ``import estimator`` is quick and needs no torch:
a recorder on the robot without torch imports :mod:`estimator.data.layout` and
:mod:`estimator.data.recording`.
"""

from __future__ import annotations

import importlib as _importlib

#: Each public name and the module that holds it.
_HOMES: dict[str, str] = {
    **dict.fromkeys(["ColorJitter", "hflip"], "estimator.data.augment"),
    **dict.fromkeys(["CheckpointMeta", "load_checkpoint", "load_optimizer_state", "save_checkpoint"],
                    "estimator.model.checkpoint"),
    **dict.fromkeys(["TrainConfig", "load_config"], "estimator.training.config"),
    "EffortMLP": "estimator.model.effort_baseline",
    "evaluate_checkpoint": "estimator.evaluation.evaluate",
    **dict.fromkeys(["ButterworthFilter", "ExponentialSmoother", "FilteredSource", "KalmanConfig",
                     "WrenchKalmanFilter"], "estimator.deployment.filtering"),
    "ImageCheckConfig": "estimator.model.image_check_config",
    **dict.fromkeys(["ImageChecker", "ImageStats"], "estimator.model.image_check"),
    **dict.fromkeys(["LiveConfig", "VisualWrenchSensor"], "estimator.deployment.live"),
    **dict.fromkeys(["evaluate_arrays", "rmse_force", "rmse_torque"], "estimator.evaluation.metrics"),
    **dict.fromkeys(["VFTSNet", "load_state_dict_compat"], "estimator.model.net"),
    **dict.fromkeys(["PreprocessConfig", "crop_box", "preprocess", "preprocess_array", "preprocess_batch",
                     "preprocess_tensor", "resized_size"], "estimator.model.preprocess"),
    **dict.fromkeys(["ResNet", "load_torchvision_resnet18", "resnet18"], "estimator.model.resnet"),
    **dict.fromkeys(["TrainResult", "train"], "estimator.training.trainer"),
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> object:
    """Import a public name from its module on first use (PEP 562); say so when torch is missing."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    try:
        module = _importlib.import_module(home)
    except ModuleNotFoundError as exc:
        if exc.name != "torch":
            raise
        raise ImportError(f"estimator.{name} needs torch, which is not installed; the dataset layout and "
                          "recorder (estimator.data.layout, estimator.data.recording) work without it") from exc
    value = getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
