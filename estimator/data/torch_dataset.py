"""The samples of an index as tensors for training and evaluation (a torch ``Dataset``).

Unreadable samples are skipped, not fatal, and each sample's augmentation is seeded from
``(seed, epoch, index)`` alone, so runs repeat and DataLoader workers never share streams.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Sequence

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from estimator.data.layout import efforts_from_state, load_wrench, read_robot_state
from estimator.data.index import DatasetIndex, samples_of
from estimator.data.pairing import Sample

__all__ = ["FTDataset", "first_of_each", "sample_seed"]


def sample_seed(seed: int, epoch: int, index: int) -> int:
    """The seed of sample ``index``'s augmentation generator in ``epoch`` (a 63-bit int).

    Derived with ``numpy.random.SeedSequence([seed, epoch, index])``, so it depends on nothing
    else (not on the worker process, nor on the order samples are drawn).
    """
    for name, v in (("seed", seed), ("epoch", epoch), ("index", index)):
        if int(v) < 0:
            raise ValueError(f"{name} must be >= 0, got {v}")
    state = np.random.SeedSequence([int(seed), int(epoch), int(index)]).generate_state(1, dtype=np.uint64)[0]
    return int(state) >> 1


def _default_transform(image: np.ndarray) -> torch.Tensor:
    """BGR uint8 (H, W, 3) -> float32 (3, H, W) in [0, 1], BGR kept."""
    return torch.from_numpy(np.ascontiguousarray(image.transpose(2, 0, 1))).float().div_(255.0)


class FTDataset(Dataset):
    """Samples as tensors for training and evaluation.

    ``dataset[i]`` is a dict:

    - ``"image"``: ``transform(cv2.imread(path))`` (the image is BGR uint8 (H, W, 3)); the
      default transform gives float32 (3, H, W) in [0, 1] with BGR kept. For the released model
      pass ``lambda im: estimator.model.preprocess.preprocess(im, cfg)``.
    - ``"wrench"``: float32 (6,) ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m, sensor frame).
      Without ``with_images`` (a model that reads no image, the Effort Baseline) no image file
      is read and ``transform`` receives an empty (0, 0, 3) array.
    - ``"efforts"`` (only with ``with_efforts``): float32 (6,) in ``EFFORT_NAMES`` order, NaN
      where the robot state lacks a value or the sample has none (see :func:`efforts_from_state`).
    - ``"index"``: ``i``; ``"sample_index"``: the index of the sample actually returned (equal
      to ``i`` unless sample ``i`` was unreadable). Evaluation code should use ``sample_index``
      and keep each sample once (:func:`first_of_each`), so an unreadable sample is left out,
      never counted as its neighbour.
    - ``"skipped"``: the files found unreadable while fetching this item, ``";"``-joined ("" when
      none), so that a training loop sees them even from DataLoader worker processes.

    Unreadable samples (a corrupt or missing image, a missing or bad F/T file, a malformed state
    file when efforts are asked for) do not stop an epoch: sample ``i+1``, ``i+2``, ... (wrapping)
    is returned instead and the bad file is added to :attr:`skipped` (with the reason in
    :attr:`skip_reasons`). Known-bad samples are not retried. Only when no sample is readable is
    RuntimeError raised. Note that with a DataLoader each worker process has its own copy, so
    :attr:`skipped` of the main-process object only sees what that process loaded.

    Augmentation: ``augment(image, wrench, generator)`` -> ``(image, wrench)`` receives a
    ``torch.Generator`` seeded from ``(seed, epoch, i)`` (:func:`sample_seed`), so a run is
    reproducible and DataLoader workers never share random streams (the authors' numpy RNG was
    copied into every forked worker). Call :meth:`set_epoch` before each epoch; with
    ``persistent_workers=True`` the workers keep the epoch they were started with, so use
    non-persistent workers (the default) to get new augmentations each epoch.
    """

    def __init__(
        self,
        samples: DatasetIndex | Sequence[Sample],
        transform: Callable[[np.ndarray], torch.Tensor] | None = None,
        augment: Callable[[torch.Tensor, torch.Tensor, torch.Generator], tuple[torch.Tensor, torch.Tensor]] | None = None,
        seed: int = 0,
        with_efforts: bool = False,
        with_images: bool = True,
    ) -> None:
        self.samples: list[Sample] = samples_of(samples)
        if not self.samples:
            raise ValueError("FTDataset needs at least one sample")
        if int(seed) < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        self.transform = transform if transform is not None else _default_transform
        self.augment = augment
        self.seed = int(seed)
        self.with_efforts = bool(with_efforts)
        self.with_images = bool(with_images)
        self.epoch = 0
        #: Paths of files found unreadable in this process (image, F/T or state files).
        self.skipped: set[Path] = set()
        #: Why each skipped path was skipped.
        self.skip_reasons: dict[Path, str] = {}
        self._bad: set[int] = set()
        self._bad_paths: dict[int, Path] = {}

    def __len__(self) -> int:
        return len(self.samples)

    def set_epoch(self, epoch: int) -> None:
        """Use ``epoch`` (>= 0) in the augmentation seeds from now on."""
        if int(epoch) < 0:
            raise ValueError(f"epoch must be >= 0, got {epoch}")
        self.epoch = int(epoch)

    def _skip(self, j: int, path: Path, reason: str) -> None:
        self._bad.add(j)
        self._bad_paths[j] = path
        self.skipped.add(path)
        self.skip_reasons[path] = reason

    def _load(self, j: int) -> dict[str, Any] | None:
        s = self.samples[j]
        if self.with_images:
            image = cv2.imread(str(s.image_path), cv2.IMREAD_COLOR)
            if image is None or image.ndim != 3 or image.shape[2] != 3 or image.size == 0:
                reason = "image missing" if not s.image_path.exists() else "image unreadable"
                self._skip(j, s.image_path, reason)
                return None
        else:
            image = np.zeros((0, 0, 3), np.uint8)
        try:
            wrench = load_wrench(s.ft_path)
        except (FileNotFoundError, ValueError) as exc:
            self._skip(j, s.ft_path, str(exc))
            return None
        out: dict[str, Any] = {"image": image, "wrench": wrench}
        if self.with_efforts:
            try:
                state = read_robot_state(s.state_path) if s.state_path is not None else None
            except (OSError, ValueError) as exc:
                self._skip(j, s.state_path, str(exc))  # type: ignore[arg-type]
                return None
            out["efforts"] = efforts_from_state(state)
        return out

    def __getitem__(self, i: int) -> dict[str, Any]:
        n = len(self.samples)
        if not -n <= i < n:
            raise IndexError(f"index {i} out of range for {n} samples")
        i = i % n
        newly: list[str] = []
        for k in range(n):
            j = (i + k) % n
            if j in self._bad:
                continue
            loaded = self._load(j)
            if loaded is not None:
                break
            path = self._bad_paths[j]  # found unreadable just now (known-bad ones are passed over above)
            newly.append(f"{path} ({self.skip_reasons[path]})")
        else:
            raise RuntimeError(f"none of the {n} samples is readable; e.g. {sorted(map(str, self.skipped))[:3]}")
        image = self.transform(loaded["image"])
        if not isinstance(image, torch.Tensor):
            raise TypeError(f"transform must return a torch.Tensor, got {type(image).__name__}")
        wrench = torch.from_numpy(loaded["wrench"].astype(np.float32))
        if self.augment is not None:
            gen = torch.Generator()
            gen.manual_seed(sample_seed(self.seed, self.epoch, i))
            image, wrench = self.augment(image, wrench, gen)
            wrench = torch.as_tensor(wrench, dtype=torch.float32)
            if wrench.shape != (6,):
                raise ValueError(f"augment must return a (6,) wrench, got shape {tuple(wrench.shape)}")
        frame_size = torch.tensor(loaded["image"].shape[:2], dtype=torch.int64)  # (H, W) as read, px
        item: dict[str, Any] = {"image": image, "wrench": wrench, "index": i, "sample_index": j,
                                "skipped": ";".join(newly), "frame_size": frame_size}
        if self.with_efforts:
            item["efforts"] = torch.from_numpy(loaded["efforts"].astype(np.float32))
        return item


def first_of_each(sample_indices: Sequence[int] | np.ndarray) -> np.ndarray:
    """Positions (sorted) of the first occurrence of each sample index in a pass over an
    :class:`FTDataset`: where an unreadable sample was replaced by its neighbour, the neighbour
    then counts once and the unreadable one is left out."""
    _, first = np.unique(np.asarray(sample_indices), return_index=True)
    first.sort()
    return first
