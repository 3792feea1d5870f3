"""The batches of a training run: a seeded, DDP-sharded stream of shuffled epochs, and its DataLoaders.

What a batch holds depends only on ``(seed, epoch, rank)``, so a run (and a resumed run) repeats.
"""

from __future__ import annotations

import math
import random
from typing import Iterator

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

__all__ = ["EpochBatchSampler", "make_train_loader", "make_val_loader", "worker_init_fn"]


class EpochBatchSampler:
    """The batches of one shuffled epoch, for one rank (a DistributedSampler-like shard).

    The permutation of ``range(n)`` depends only on ``(seed, epoch)``; it is padded by wrapping
    to a multiple of ``world_size`` and rank ``r`` takes every ``world_size``-th index from ``r``.
    Incomplete last batches are dropped. ``start_batch`` skips the first batches (to resume in
    the middle of an epoch). Chained over epochs 0, 1, 2, ... it is the endless shuffled stream
    of the training loop; :meth:`batches_per_epoch` converts steps to (epoch, batch).
    """

    def __init__(self, n: int, batch_size: int, seed: int = 0, epoch: int = 0, rank: int = 0,
                 world_size: int = 1, start_batch: int = 0) -> None:
        if n < 1:
            raise ValueError("the training set is empty")
        if not 0 <= rank < world_size:
            raise ValueError(f"rank {rank} must be in [0, world_size={world_size})")
        self.n, self.batch_size, self.seed, self.epoch = int(n), int(batch_size), int(seed), int(epoch)
        self.rank, self.world_size, self.start_batch = int(rank), int(world_size), int(start_batch)
        if self.batches_per_epoch(self.n, self.batch_size, self.world_size) < 1:
            raise ValueError(
                f"the training set has {n} samples, fewer than batch_size {batch_size} x {world_size} process(es)"
            )

    @staticmethod
    def batches_per_epoch(n: int, batch_size: int, world_size: int = 1) -> int:
        """Number of full batches each rank gets per epoch."""
        per_rank = math.ceil(n / world_size)
        return per_rank // batch_size

    def indices(self) -> list[int]:
        """This rank's indices of the epoch, in order (before batching)."""
        g = torch.Generator().manual_seed(self.seed * 1_000_003 + self.epoch)
        perm = torch.randperm(self.n, generator=g).tolist()
        total = math.ceil(self.n / self.world_size) * self.world_size
        perm = (perm * math.ceil(total / self.n))[:total]
        return perm[self.rank :: self.world_size]

    def __iter__(self) -> Iterator[list[int]]:
        idx = self.indices()
        b = self.batch_size
        for i in range(self.start_batch, len(self)):
            yield idx[i * b : (i + 1) * b]

    def __len__(self) -> int:
        return self.batches_per_epoch(self.n, self.batch_size, self.world_size)


def worker_init_fn(worker_id: int) -> None:
    """Seed numpy and ``random`` in a DataLoader worker from the torch seed the loader gave it."""
    s = torch.initial_seed() % 2**32
    np.random.seed(s)
    random.seed(s)


def make_train_loader(dataset: Dataset, batch_sampler: EpochBatchSampler, *, workers: int, seed: int,
                      pin_memory: bool) -> DataLoader:
    """The DataLoader of one training epoch: ``batch_sampler``'s batches, ``workers`` processes
    (0: in this process) seeded from ``seed``."""
    return DataLoader(
        dataset,
        batch_sampler=batch_sampler,
        num_workers=workers,
        worker_init_fn=worker_init_fn if workers > 0 else None,
        generator=torch.Generator().manual_seed(seed),
        pin_memory=pin_memory,
    )


def make_val_loader(dataset: Dataset, *, batch_size: int, workers: int, pin_memory: bool) -> DataLoader:
    """The DataLoader of a validation pass: every sample once, in order, ``batch_size`` at a time."""
    return DataLoader(dataset, batch_size=batch_size, shuffle=False, num_workers=workers,
                      worker_init_fn=worker_init_fn if workers > 0 else None, pin_memory=pin_memory)
