"""Train, validation and test samples: whole sessions apart, the test split never chosen on.

The authors chose their checkpoint on the test folder; here models are chosen on a validation
split (a ``val/`` folder, or held-out training sessions) and the test split is only reported on.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from estimator.data.index import DatasetIndex, as_roots, samples_of, scan_dataset
from estimator.data.pairing import Sample

__all__ = ["MAX_VAL_SHARE", "Splits", "session_order", "split_by_folder", "split_by_session"]


def session_order(names: Sequence[str], seed: int = 0) -> list[str]:
    """The order in which :func:`split_by_session` moves sessions to validation: ``sorted(names)``
    shuffled with ``numpy.random.default_rng(seed)``."""
    names = sorted(names)
    return [names[k] for k in np.random.default_rng(seed).permutation(len(names))]


def split_by_session(
    index: DatasetIndex | Sequence[Sample], val_fraction: float = 0.15, seed: int = 0
) -> tuple[list[Sample], list[Sample]]:
    """Split into (train, val) keeping whole sessions apart.

    The sessions (sorted by name) are shuffled with ``numpy.random.default_rng(seed)``; sessions
    go to val in that order until val holds at least ``val_fraction`` of the samples, with at
    least one session in each part when there are two or more. ``val_fraction=0`` gives an empty
    val. The result depends only on the sessions, their sample counts and ``seed``; samples keep
    their order.

    Raises:
        ValueError: ``val_fraction`` outside [0, 1), no samples, or a single session with ``val_fraction > 0``.
    """
    samples = samples_of(index)
    if not (0.0 <= val_fraction < 1.0):
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction!r}")
    if not samples:
        raise ValueError("no samples to split")
    counts = Counter(s.session for s in samples)
    names = sorted(counts)
    if val_fraction == 0:
        return samples, []
    if len(names) < 2:
        raise ValueError(f"cannot split one session ({names[0]!r}) into train and val by session; "
                         "record more sessions, add a 'val' folder, or use val_fraction=0")
    order = session_order(names, seed)
    target = val_fraction * len(samples)
    val_names: set[str] = set()
    n_val = 0
    for n in order[:-1]:  # the last one always stays in train
        if val_names and n_val >= target:
            break
        val_names.add(n)
        n_val += counts[n]
    train = [s for s in samples if s.session not in val_names]
    val = [s for s in samples if s.session in val_names]
    return train, val


@dataclass
class Splits:
    """Train, validation and test samples (see :func:`split_by_folder`).

    Attributes:
        train: samples to fit on.
        val: samples to choose models, epochs and hyper-parameters on.
        test: samples to report on once at the end; never used for any choice.
        val_source: ``"folder"`` (a ``val/`` split folder) or ``"sessions"`` (held-out train sessions).
        indexes: the :class:`DatasetIndex` of each split folder scanned, by split name.
    """

    train: list[Sample]
    val: list[Sample]
    test: list[Sample]
    val_source: str
    indexes: dict[str, DatasetIndex]


def split_by_folder(
    roots: str | Path | Sequence[str | Path],
    val_fraction: float = 0.15,
    seed: int = 0,
    tolerance: float = 0.05,
    *,
    pairing: str = "nearest",
) -> Splits:
    """Train / val / test from the split folders.

    train = ``scan_dataset(roots, "train")``; val = ``scan_dataset`` of the roots that have a
    ``val/`` folder if any has one, else :func:`split_by_session` of train (``val_fraction``,
    ``seed``); test = ``scan_dataset`` of the roots that have ``test/`` (empty if none has).

    The test split is kept apart and must never be used for model selection. The authors chose
    their checkpoint on the test folder (their validation set *was* the test set);
    this library chooses on val and touches test only for the final report.

    Raises:
        FileNotFoundError: a root or its ``train/`` folder is missing.
        ValueError: as :func:`scan_dataset` and :func:`split_by_session`, or when a file appears in two splits.
    """
    root_paths = as_roots(roots)
    indexes: dict[str, DatasetIndex] = {"train": scan_dataset(root_paths, "train", tolerance, pairing=pairing)}
    val_roots = [r for r in root_paths if (r / "val").is_dir()]
    if val_roots:
        indexes["val"] = scan_dataset(val_roots, "val", tolerance, pairing=pairing)
        train, val, source = list(indexes["train"].samples), list(indexes["val"].samples), "folder"
    else:
        train, val = split_by_session(indexes["train"], val_fraction, seed)
        source = "sessions"
    test_roots = [r for r in root_paths if (r / "test").is_dir()]
    test: list[Sample] = []
    if test_roots:
        indexes["test"] = scan_dataset(test_roots, "test", tolerance, pairing=pairing)
        test = list(indexes["test"].samples)
    parts = {"train": train, "val": val, "test": test}
    seen: dict[Path, str] = {}
    for part, samples in parts.items():
        for s in samples:
            key = s.image_path.resolve()
            if key in seen and seen[key] != part:
                raise ValueError(f"{s.image_path} is in both the {seen[key]} and the {part} split")
            seen[key] = part
    return Splits(train=train, val=val, test=test, val_source=source, indexes=indexes)


#: Largest share of the training split's samples that validation may take when it holds out
#: whole sessions (``val_split: null``); more leaves too little to train on.
MAX_VAL_SHARE = 0.5
