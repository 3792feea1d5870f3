"""Tests of estimator.data.index: sessions found at any depth under one or more roots, and the index's wrenches."""

from __future__ import annotations

import numpy as np
import pytest

from estimator.data.index import scan_dataset, wrench_array
from estimator.data.splits import split_by_folder
from recording import T0, record, wrench_for


def test_sessions_at_any_depth_and_several_roots(tmp_path):
    record(tmp_path / "r1" / "train" / "group" / "sess", 2, T0)
    record(tmp_path / "r2" / "train" / "group" / "sess", 2, T0)
    one = scan_dataset(tmp_path / "r1", "train")
    assert one.session_names == ["group/sess"]
    both = scan_dataset([tmp_path / "r1", tmp_path / "r2"], "train")
    assert both.session_names == ["r1/group/sess", "r2/group/sess"]
    assert len(both.samples) == 4 and [s.session for s in both.samples] == sorted(s.session for s in both.samples)


def test_missing_root_split_or_samples_raise_naming_the_folder(tmp_path):
    missing = tmp_path / "nowhere"
    with pytest.raises(FileNotFoundError, match="nowhere"):
        scan_dataset(missing, "train")
    (tmp_path / "data").mkdir()
    with pytest.raises(FileNotFoundError, match=r"data.train"):
        scan_dataset(tmp_path / "data", "train")
    with pytest.raises(FileNotFoundError, match="nowhere"):
        split_by_folder(missing)
    (tmp_path / "data" / "train" / "empty_0" / "cam").mkdir(parents=True)
    (tmp_path / "data" / "train" / "empty_0" / "ft").mkdir()
    with pytest.raises(ValueError, match=r"data.train"):
        scan_dataset(tmp_path / "data", "train")

def test_wrench_array_reads_every_ft(tmp_path):
    record(tmp_path / "train" / "s", 4, T0)
    index = scan_dataset(tmp_path, "train")
    arr = wrench_array(index)
    assert arr.shape == (4, 6)
    np.testing.assert_allclose(arr, [wrench_for(k) for k in range(4)], rtol=1e-6)
    index.samples[1].ft_path.unlink()
    with pytest.raises(FileNotFoundError, match=index.samples[1].ft_path.name):
        wrench_array(index)
