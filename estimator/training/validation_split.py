"""The samples a training config trains and validates on: a validation folder, or whole training
sessions held out (:func:`estimator.data.splits.split_by_session`)."""

from __future__ import annotations

import math
from collections import Counter

from estimator.data.index import scan_dataset
from estimator.data.pairing import Sample
from estimator.data.splits import MAX_VAL_SHARE, session_order, split_by_session
from estimator.training.config import TrainConfig


def split_for_training(cfg: TrainConfig) -> tuple[list[Sample], list[Sample], str]:
    """``(train, val, how)``: the samples ``cfg`` trains and validates on, and a line saying what
    validation holds: a split folder and its sample count, or how many training sessions and
    samples were held out, e.g. ``"1 of 2 'train' sessions held out (412 of 830 samples, 49.6 %)
    for val_fraction 0.15 (seed 0)"`` (whole sessions: the share can be far from
    ``val_fraction``).

    ``val_split: null`` holds out whole sessions of ``train_split`` (:func:`split_by_session`,
    at most :data:`MAX_VAL_SHARE` of its samples); otherwise ``val_split`` is scanned. Raises
    FileNotFoundError or ValueError naming the folder or the setting to change.
    """
    if not cfg.data_roots:
        raise ValueError("data_roots is empty: give at least one dataset root (--set data_roots='[path]')")
    train_index = scan_dataset(cfg.data_roots, cfg.train_split, tolerance=cfg.pair_tolerance)
    if cfg.val_split is None:
        hint = (f"record more sessions, or move some sessions to a 'val' folder beside '{cfg.train_split}' and "
                "set val_split: val")
        try:
            train_samples, val_samples = split_by_session(train_index, val_fraction=cfg.val_fraction, seed=cfg.seed)
        except ValueError as exc:
            raise ValueError(f"cannot hold out validation sessions from split {cfg.train_split!r}: "
                             f"{str(exc).split(';')[0]}; {hint}") from exc
        n_all = len(train_index.samples)
        counts = Counter(s.session for s in train_index.samples)
        n_val_sessions = len({s.session for s in val_samples})
        share = len(val_samples) / max(1, n_all)
        held = (f"{n_val_sessions} of {len(counts)} '{cfg.train_split}' sessions held out ({len(val_samples)} of "
                f"{n_all} samples, {100 * share:.1f} %)")
        if share > MAX_VAL_SHARE:
            first = counts[session_order(list(counts), cfg.seed)[0]] / n_all
            fraction = math.floor(first * 1000) / 1000  # at most the first session's share: one session
            lower = (f"set val_fraction to {fraction:g} or less to hold out one session ({100 * first:.1f} % of the "
                     "samples), or " if n_val_sessions > 1 and first <= MAX_VAL_SHARE and fraction > 0 else "")
            raise ValueError(
                f"holding out whole sessions for validation would leave too little to train on: {held} for "
                f"val_fraction {cfg.val_fraction:g}, more than {MAX_VAL_SHARE:.0%}; {lower}{hint}")
        how = f"{held} for val_fraction {cfg.val_fraction:g} (seed {cfg.seed})"
    else:
        try:
            val_index = scan_dataset(cfg.data_roots, cfg.val_split, tolerance=cfg.pair_tolerance)
        except (FileNotFoundError, ValueError) as exc:
            raise ValueError(
                f"validation split {cfg.val_split!r} could not be read ({exc}); set val_split: null to hold out "
                f"val_fraction of the training sessions instead"
            ) from exc
        train_samples, val_samples = list(train_index.samples), list(val_index.samples)
        how = f"split '{cfg.val_split}' ({len(val_samples)} samples)"
    if not train_samples:
        raise ValueError(f"no training samples in split {cfg.train_split!r} under {cfg.data_roots}")
    if not val_samples:
        raise ValueError(f"no validation samples ({how}) under {cfg.data_roots}")
    train_sessions = {s.session for s in train_samples}
    overlap = train_sessions & {s.session for s in val_samples}
    if cfg.val_split is None and overlap:
        raise AssertionError(f"sessions in both training and validation sets: {sorted(overlap)[:5]}")
    return list(train_samples), list(val_samples), how

