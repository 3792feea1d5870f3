"""The frames ``vfts-export --int8`` calibrates and checks on, from a dataset in the authors' layout.

Calibration frames (:func:`select_calibration_samples`, :func:`load_calibration_frames`) are
drawn with a seed across all sessions of a split, so the same folder gives the same frames on
every machine; the check frames (:func:`select_check_samples`) are drawn from what is left, so
the int8 graph is never checked on a frame it was calibrated on. Both are BGR uint8 camera
frames; :func:`calibration_inputs` preprocesses them with the checkpoint's own preprocessing,
which is what the network part of either exported graph receives.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from estimator.data.index import scan_dataset, wrench_array
from estimator.data.pairing import Sample
from estimator.model.preprocess import PreprocessConfig, preprocess_array

__all__ = [
    "DEFAULT_CALIBRATION_FRAMES",
    "MIN_CALIBRATION_FRAMES",
    "calibration_inputs",
    "load_calibration_frames",
    "load_samples",
    "select_calibration_samples",
    "select_check_samples",
]

#: Frames ``vfts-export --int8`` calibrates on unless told otherwise.
DEFAULT_CALIBRATION_FRAMES = 200
#: Fewer frames than this give activation ranges that depend on which frames were drawn.
MIN_CALIBRATION_FRAMES = 8

def select_calibration_samples(
    root: str | os.PathLike[str], split: str = "train", n: int = DEFAULT_CALIBRATION_FRAMES, seed: int = 0
) -> list[Sample]:
    """``n`` samples of ``<root>/<split>/`` drawn without replacement with
    ``numpy.random.default_rng(seed)`` from all its sessions, in dataset order.

    The draw depends only on the paired samples the reader finds (:func:`~estimator.data.index.scan_dataset`)
    and on ``seed``, so the same folder gives the same frames on every machine.

    Raises:
        FileNotFoundError: the calibration folder or its split folder does not exist.
        ValueError: ``n`` below :data:`MIN_CALIBRATION_FRAMES`, no frames in the split, or fewer
            frames than ``n`` (each message names the folder and the numbers).
    """
    n = int(n)
    if n < MIN_CALIBRATION_FRAMES:
        raise ValueError(f"too few calibration frames asked for: {n} (at least {MIN_CALIBRATION_FRAMES})")
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"calibration folder {root} does not exist")
    split_dir = root / split
    if not split_dir.is_dir():
        raise FileNotFoundError(f"calibration folder {root} has no {split!r} split folder ({split_dir} does not exist)")
    try:
        samples = scan_dataset(root, split).samples
    except ValueError as exc:  # the reader found no paired sample
        raise ValueError(f"calibration folder {root} has no frames in its {split!r} split: {exc}") from exc
    if len(samples) < n:
        raise ValueError(f"too few calibration frames: {split_dir} has {len(samples)} frames, fewer than the {n} "
                         "asked for (lower --calibration-frames or record more)")
    pick = np.sort(np.random.default_rng(int(seed)).choice(len(samples), size=n, replace=False))
    return [samples[int(i)] for i in pick]


def load_calibration_frames(
    root: str | os.PathLike[str], split: str = "train", n: int = DEFAULT_CALIBRATION_FRAMES, seed: int = 0
) -> list[np.ndarray]:
    """The BGR uint8 (H, W, 3) camera frames of :func:`select_calibration_samples`.

    Raises as :func:`select_calibration_samples`, and ValueError naming an unreadable image.
    """
    frames = []
    for s in select_calibration_samples(root, split, n, seed):
        image = cv2.imread(str(s.image_path), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError(f"calibration image {s.image_path} is unreadable")
        frames.append(image)
    return frames


def select_check_samples(
    root: str | os.PathLike[str], split: str, n: int, seed: int = 0, exclude: Sequence[Sample] = ()
) -> list[Sample]:
    """Up to ``n`` samples of ``<root>/<split>/`` that are not in ``exclude`` (the calibration
    frames), drawn without replacement with ``numpy.random.default_rng(seed)``, in dataset order:
    the held-out frames the int8 export is checked on (:func:`export_onnx_int8`).

    Raises:
        FileNotFoundError, ValueError: as :func:`select_calibration_samples`; ValueError when
            fewer than :data:`MIN_CALIBRATION_FRAMES` frames are left outside ``exclude``.
    """
    root = Path(root)
    if not (root / split).is_dir():
        raise FileNotFoundError(f"check folder {root} has no {split!r} split folder ({root / split} does not exist)")
    used = {(s.session, s.t_image) for s in exclude}
    left = [s for s in scan_dataset(root, split).samples if (s.session, s.t_image) not in used]
    if len(left) < MIN_CALIBRATION_FRAMES:
        raise ValueError(f"too few check frames: {root / split} has {len(left)} frames that were not calibrated on "
                         f"(at least {MIN_CALIBRATION_FRAMES}; lower --calibration-frames or give --check-split)")
    n = min(int(n), len(left))
    pick = np.sort(np.random.default_rng(int(seed)).choice(len(left), size=n, replace=False))
    return [left[int(i)] for i in pick]


def load_samples(samples: Sequence[Sample]) -> tuple[list[np.ndarray], np.ndarray]:
    """The BGR uint8 frames of ``samples`` and their wrenches (N, 6), N and N·m.

    Raises:
        ValueError: an unreadable image (named).
    """
    frames = []
    for s in samples:
        image = cv2.imread(str(s.image_path), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError(f"image {s.image_path} is unreadable")
        frames.append(image)
    return frames, wrench_array(list(samples))


def calibration_inputs(frames: Sequence[np.ndarray] | np.ndarray, cfg: PreprocessConfig) -> list[np.ndarray]:
    """Camera frames (BGR uint8, (H, W, 3) each) -> the network inputs the int8 graph is
    calibrated on: one (1, 3, crop, crop) float32 array per frame, preprocessed with ``cfg``
    (:func:`~estimator.model.preprocess.preprocess_array`, what the live sensor feeds the plain graph;
    the frames graph's preprocessing nodes compute the same to 1e-4 of the [0, 1] range).

    Raises:
        ValueError: fewer than :data:`MIN_CALIBRATION_FRAMES` frames, or a frame that is not a BGR uint8 image.
    """
    if len(frames) < MIN_CALIBRATION_FRAMES:
        raise ValueError(f"too few calibration frames: {len(frames)} (at least {MIN_CALIBRATION_FRAMES})")
    return [preprocess_array(np.asarray(f), cfg) for f in frames]
