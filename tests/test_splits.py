"""Tests of estimator.data.splits: whole sessions apart, the test split kept out of every choice."""

from __future__ import annotations

import pytest

from estimator.data.index import scan_dataset
from estimator.data.splits import split_by_folder, split_by_session
from recording import T0, record


@pytest.fixture
def six_sessions(tmp_path):
    for s in range(6):
        record(tmp_path / "train" / f"sess_{s}", 3 + s, T0 + 100 * s, k0=10 * s)
    record(tmp_path / "test" / "held_out_0", 4, T0 + 1000, k0=900)
    return tmp_path


def test_split_by_session_keeps_sessions_apart_and_is_seeded(six_sessions):
    index = scan_dataset(six_sessions, "train")
    train, val = split_by_session(index, 0.3, seed=0)
    assert {s.session for s in train}.isdisjoint({s.session for s in val})
    assert len(train) + len(val) == len(index.samples) and val
    assert len(val) >= 0.3 * len(index.samples)
    again = split_by_session(index, 0.3, seed=0)
    assert [s.image_path for s in again[1]] == [s.image_path for s in val]
    val_sets = {frozenset(s.session for s in split_by_session(index, 0.3, seed=k)[1]) for k in range(10)}
    assert len(val_sets) > 1
    tiny_train, tiny_val = split_by_session(index, 0.01, seed=3)
    assert len({s.session for s in tiny_val}) == 1 and len({s.session for s in tiny_train}) == 5
    big_train, _ = split_by_session(index, 0.99, seed=3)
    assert len({s.session for s in big_train}) == 1
    assert split_by_session(index, 0.0)[1] == []


def test_split_by_session_one_session_raises(tmp_path):
    record(tmp_path / "train" / "only", 3, T0)
    index = scan_dataset(tmp_path, "train")
    with pytest.raises(ValueError, match="only"):
        split_by_session(index, 0.15)
    assert len(split_by_session(index, 0.0)[0]) == 3


def test_split_by_folder_keeps_test_apart(six_sessions):
    splits = split_by_folder(six_sessions, val_fraction=0.2, seed=1)
    assert splits.val_source == "sessions"
    test_paths = {s.image_path for s in splits.test}
    assert len(splits.test) == 4 and all(s.split == "test" for s in splits.test)
    assert all(s.split == "train" for s in splits.train + splits.val)
    assert test_paths.isdisjoint(s.image_path for s in splits.train + splits.val)
    assert {s.session for s in splits.train}.isdisjoint({s.session for s in splits.val})

    record(six_sessions / "val" / "val_0", 3, T0 + 2000, k0=500)
    with_val = split_by_folder(six_sessions)
    assert with_val.val_source == "folder"
    assert {s.session for s in with_val.val} == {"val_0"} and len(with_val.train) == sum(3 + s for s in range(6))
    assert test_paths.isdisjoint(s.image_path for s in with_val.train + with_val.val)
