"""Tests of estimator.data.pairing: images and F/T files paired per session by timestamp, unpaired files reported."""

from __future__ import annotations

import json

import numpy as np
import pytest

from estimator.data.layout import format_stem, parse_stem, write_sample
from estimator.data.index import scan_dataset
from estimator.data.pairing import (BAD_STEM, FT_WITHOUT_IMAGE, FT_WITHOUT_STATE, IMAGE_WITHOUT_FT, MISSING_FOLDER,
                               NO_STATE_FOLDER, STATE_WITHOUT_FT, scan_session)
from recording import FT_DELAY, PERIOD, T0, T0_OLD, image_for, k_of, record, state_for, wrench_for


def test_both_stem_styles_pair_with_their_own_ft(tmp_path):
    record(tmp_path / "train" / "new_0", 6, T0, style="new")
    record(tmp_path / "train" / "test_one_finger_7_17_0", 6, T0_OLD, style="old")
    index = scan_dataset(tmp_path, "train")
    assert index.session_names == ["new_0", "test_one_finger_7_17_0"]
    assert len(index.samples) == 12
    for s in index.samples:
        assert s.dt == pytest.approx(FT_DELAY, abs=1.1e-3)  # new-style stems are rounded to 1 ms
        assert k_of(s) == round((s.t_image - (T0 if s.session == "new_0" else T0_OLD)) / PERIOD)
        assert s.state_path is not None and s.state_path.stem == s.ft_path.stem
    assert [r for _, r in index.unpaired] == []


@pytest.mark.parametrize("pairing", ["nearest", "following"])
def test_pairing_is_per_session_by_timestamp_despite_interleaving_and_dropped_files(tmp_path, pairing):
    # Session a and b interleave in time; in b one F/T (k=2) and one image (k=5) are dropped.
    a = record(tmp_path / "train" / "a", 8, T0, k0=0)
    b = record(tmp_path / "train" / "b", 8, T0 + PERIOD / 2, k0=100)
    b[2][1].unlink()
    b[5][0].unlink()
    index = scan_dataset(tmp_path, "train", pairing=pairing)

    assert len(index.samples) == 16 - 2
    for s in index.samples:
        start, k0 = (T0, 0) if s.session == "a" else (T0 + PERIOD / 2, 100)
        own_k = k0 + round((s.t_image - start) / PERIOD)
        assert k_of(s) == own_k, f"{s.image_path.name} paired with the F/T of sample {k_of(s)}"
        assert s.image_path.parent.parent.name == s.ft_path.parent.parent.name == s.session
    reasons = {(p.name, r) for p, r in index.unpaired}
    # The image whose F/T is gone stays unpaired although its neighbours' F/T are within tolerance.
    assert (b[2][0].name, IMAGE_WITHOUT_FT) in reasons
    assert (b[5][1].name, FT_WITHOUT_IMAGE) in reasons
    assert (b[2][2].name, STATE_WITHOUT_FT) in reasons  # its F/T was dropped
    assert (b[5][2].name, STATE_WITHOUT_FT) in reasons  # its F/T has no image
    assert len(index.unpaired) == 4

    # The authors' rule (sort every file globally, pair by rank) misaligns every later sample.
    imgs = sorted((tmp_path / "train").glob("*/cam/*.jpg"), key=lambda p: parse_stem(p.stem))
    fts = sorted((tmp_path / "train").glob("*/ft/*.npy"), key=lambda p: parse_stem(p.stem))
    by_image = {s.image_path: s.ft_path for s in index.samples}
    wrong = sum(by_image.get(i) != f for i, f in zip(imgs, fts))
    assert wrong >= 5


def test_nearest_tie_goes_to_the_later_ft_and_tolerance_is_respected(tmp_path):
    sdir = tmp_path / "s"
    t = T0 + 1.0
    write_sample(sdir, t, image_for(1), t - 0.010, wrench_for(1), write_state=False)
    np.save(sdir / "ft" / f"{format_stem(t + 0.010)}.npy", wrench_for(2).astype(np.float32))
    write_sample(sdir, t + 5.0, image_for(3), t + 5.2, wrench_for(3), write_state=False)  # 0.2 s apart
    index = scan_session(sdir, "train", tolerance=0.05)
    assert len(index.samples) == 1
    assert k_of(index.samples[0]) == 2 and index.samples[0].dt == pytest.approx(0.010, abs=1e-6)
    reasons = sorted((p.name, r) for p, r in index.unpaired)
    assert reasons == sorted([
        (f"{format_stem(t - 0.010)}.npy", FT_WITHOUT_IMAGE),
        (f"{format_stem(t + 5.0)}.jpg", IMAGE_WITHOUT_FT),
        (f"{format_stem(t + 5.2)}.npy", FT_WITHOUT_IMAGE),
        ("robot_state", NO_STATE_FOLDER),
    ])
    assert len(scan_session(sdir, "train", tolerance=0.5).samples) == 2


def test_unpaired_report_names_each_problem(tmp_path):
    sdir = tmp_path / "train" / "sess_0"
    files = record(sdir, 6, T0)
    files[1][1].unlink()                                             # image without F/T
    files[3][0].unlink()                                             # F/T without image
    files[4][2].unlink()                                             # paired F/T without robot state
    (sdir / "cam" / "not_a_time.jpg").write_bytes(b"xx")            # unparseable stem
    (sdir / "robot_state" / f"{format_stem(T0 + 60)}.txt").write_text("null")  # state without F/T
    record(tmp_path / "train" / "no_state", 2, T0 + 100, state=False)  # no robot_state/ (allowed)
    (tmp_path / "train" / "broken" / "cam").mkdir(parents=True)      # a session without ft/
    index = scan_dataset(tmp_path, "train")

    got = {(p.name, r) for p, r in index.unpaired}
    expected = {
        (files[1][0].name, IMAGE_WITHOUT_FT),
        (files[3][1].name, FT_WITHOUT_IMAGE),
        (files[4][1].name, FT_WITHOUT_STATE),
        ("not_a_time.jpg", BAD_STEM),
        (f"{format_stem(T0 + 60)}.txt", STATE_WITHOUT_FT),
        (files[1][2].name, STATE_WITHOUT_FT),
        (files[3][2].name, STATE_WITHOUT_FT),
        ("robot_state", NO_STATE_FOLDER),
        ("ft", MISSING_FOLDER),
    }
    assert expected <= got
    assert got == expected  # broken/ also lacks robot_state/: the same (name, reason) as no_state/
    report = index.report()
    for name, reason in expected:
        assert name in report and reason in report
    assert "3 sessions" in report and f"{len(index.samples)} samples" in report
    # Every file found is in exactly one sample or in the unpaired list.
    found = set((tmp_path / "train").glob("*/*/*"))
    used = {p for s in index.samples for p in (s.image_path, s.ft_path, s.state_path) if p is not None}
    listed = {p for p, r in index.unpaired if r != FT_WITHOUT_STATE and p.is_file()}
    assert found == used | listed and not (used & listed)
    assert next(s for s in index.samples if s.ft_path == files[4][1]).state_path is None


def test_state_attached_by_ft_stem_or_nearest(tmp_path):
    sdir = tmp_path / "s"
    write_sample(sdir, T0, image_for(1), T0 + FT_DELAY, wrench_for(1), state_for(1))
    # A state whose stem is 2 ms off the F/T's: attached by time.
    write_sample(sdir, T0 + 1, image_for(2), T0 + 1 + FT_DELAY, wrench_for(2), write_state=False)
    (sdir / "robot_state" / f"{format_stem(T0 + 1 + FT_DELAY + 0.002)}.txt").write_text(json.dumps(state_for(2)))
    index = scan_session(sdir, "train")
    assert [s.state_path.stem for s in index.samples] == [format_stem(T0 + FT_DELAY), format_stem(T0 + 1.010)]
    assert index.unpaired == []
