"""Tests of estimator.data: the authors' dataset layout, pairing by timestamp, splits, loading."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from estimator.data import (
    BAD_STEM,
    EFFORT_NAMES,
    FT_WITHOUT_IMAGE,
    FT_WITHOUT_STATE,
    IMAGE_WITHOUT_FT,
    MISSING_FOLDER,
    NO_STATE_FOLDER,
    STATE_WITHOUT_FT,
    FTDataset,
    RobotStateWarning,
    efforts_from_state,
    format_stem,
    loss_weight_c,
    parse_stem,
    read_robot_state,
    sample_seed,
    scan_dataset,
    scan_session,
    split_by_folder,
    split_by_session,
    wrench_array,
    write_sample,
)

T0 = 1663012345.0  # a new-style epoch time (s)
T0_OLD = 1658111180.8431635  # the old-style example of the authors' data
PERIOD = 0.033  # frame period (s), ~30 fps
FT_DELAY = 0.008  # F/T read this long after the frame (s), as the authors' recorder does
H, W = 12, 16


def image_for(k: int) -> np.ndarray:
    """A flat BGR image whose blue value encodes ``k`` (survives JPEG), red 0, green 128."""
    img = np.zeros((H, W, 3), np.uint8)
    img[..., 0] = (10 * k) % 250
    img[..., 1] = 128
    return img


def wrench_for(k: int) -> np.ndarray:
    """A wrench whose Fx is ``k`` (N)."""
    return np.array([k, -0.5 * k, 1.0, 0.01 * k, -0.02, 0.03], dtype=np.float64)


def state_for(k: int) -> dict[str, float]:
    return {name: float(10 * k + e) for e, name in enumerate(EFFORT_NAMES)} | {"z": 0.75, "gripper": 55.0}


def record(session_dir: Path, n: int, t_start: float, *, style: str = "new", period: float = PERIOD,
           k0: int = 0, state: bool = True) -> list[tuple[Path, Path, Path | None]]:
    """Write ``n`` samples, sample k at ``t_start + k * period`` with its F/T FT_DELAY later."""
    out = []
    for k in range(n):
        t = t_start + k * period
        out.append(write_sample(session_dir, t, image_for(k0 + k), t + FT_DELAY, wrench_for(k0 + k),
                                state_for(k0 + k) if state else None, stem_style=style, write_state=state))
    return out


def k_of(sample) -> int:
    """The k a sample's F/T was written for (its Fx)."""
    return int(round(float(np.load(sample.ft_path)[0])))


# ----------------------------------------------------------------------------------------------
# Stems


def test_parse_stem_both_styles():
    assert parse_stem("1663012345_123") == pytest.approx(1663012345.123, abs=1e-6)
    assert parse_stem("1658111180.8431635") == 1658111180.8431635
    assert parse_stem("1663012345_005") == pytest.approx(1663012345.005, abs=1e-6)
    # The authors' float("1663012345_123") gave milliseconds; both styles must be in seconds here.
    assert abs(parse_stem("1663012345_123") - parse_stem("1663012345.123")) < 1e-6


@pytest.mark.parametrize("stem", ["abc", "1663012345", "1663012345_", "_123", "1.2.3", "1663012345-123", "", "1e9"])
def test_parse_stem_rejects_other_stems_naming_them(stem):
    with pytest.raises(ValueError, match=repr(stem).replace(".", r"\.")):
        parse_stem(stem)


def test_write_sample_uses_the_authors_file_names(tmp_path):
    img, ft, st = write_sample(tmp_path / "s", 1663012345.1234, image_for(1), 1663012345.1314, wrench_for(1), state_for(1))
    assert img.relative_to(tmp_path).as_posix() == "s/cam/1663012345_123.jpg"
    assert ft.relative_to(tmp_path).as_posix() == "s/ft/1663012345_131.npy"
    assert st.relative_to(tmp_path).as_posix() == "s/robot_state/1663012345_131.txt"  # the F/T's stem
    arr = np.load(ft)
    assert arr.dtype == np.float32 and arr.shape == (6,)
    assert json.loads(st.read_text()) == state_for(1) and "\n" not in st.read_text()
    img2, ft2, _ = write_sample(tmp_path / "o", T0_OLD, image_for(1), 1658111180.849535, wrench_for(1), stem_style="old")
    assert img2.name == "1658111180.8431635.jpg" and ft2.name == "1658111180.849535.npy"
    assert format_stem(T0_OLD, "old") == repr(T0_OLD)
    with pytest.raises(FileExistsError):
        write_sample(tmp_path / "s", 1663012345.1234, image_for(1), 1663012346.0, wrench_for(1))


# ----------------------------------------------------------------------------------------------
# Pairing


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


# ----------------------------------------------------------------------------------------------
# Robot state


def test_read_robot_state_forms(tmp_path):
    p = tmp_path / "s.txt"
    p.write_text("null")
    assert read_robot_state(p) is None
    p.write_text('{"no_robot_state": null}')
    assert read_robot_state(p) is None
    p.write_text(json.dumps({"lift_effort": 12, "arm_effort": -3.1, "z": 0.75, "gripper": 150.0}))
    st = read_robot_state(p)
    assert st == {"lift_effort": 12.0, "arm_effort": -3.1, "z": 0.75, "gripper": 150.0}  # > 100 kept, unlike the authors
    assert all(type(v) is float for v in st.values())


def test_read_robot_state_reports_non_finite_as_nan(tmp_path):
    p = tmp_path / "bad_values.txt"
    p.write_text('{"lift_effort": NaN, "arm_effort": Infinity, "roll_effort": null, "pitch_effort": 1.5}')
    with pytest.warns(RobotStateWarning, match=r"bad_values\.txt.*lift_effort.*arm_effort.*roll_effort"):
        st = read_robot_state(p)
    assert math.isnan(st["lift_effort"]) and math.isnan(st["arm_effort"]) and math.isnan(st["roll_effort"])
    assert st["pitch_effort"] == 1.5


@pytest.mark.parametrize("text", ['{"lift_effort": 1.0', "", "[1, 2]"])
def test_read_robot_state_malformed_names_the_file(tmp_path, text):
    p = tmp_path / "malformed_1.txt"
    p.write_text(text)
    with pytest.raises(ValueError, match="malformed_1.txt"):
        read_robot_state(p)


def test_efforts_order_and_missing_values():
    state = {"gripper_effort": 6.0, "yaw_effort": 5.0, "lift_effort": 1.0, "z": 0.7,
             "pitch_effort": 4.0, "arm_effort": 2.0, "roll_effort": 3.0}
    np.testing.assert_array_equal(efforts_from_state(state), [1, 2, 3, 4, 5, 6])
    assert EFFORT_NAMES == ("lift_effort", "arm_effort", "roll_effort", "pitch_effort", "yaw_effort", "gripper_effort")
    partial = efforts_from_state({"arm_effort": 2.0})
    assert partial[1] == 2.0 and np.isnan(np.delete(partial, 1)).all()
    assert efforts_from_state(None).shape == (6,) and np.isnan(efforts_from_state(None)).all()


# ----------------------------------------------------------------------------------------------
# Splits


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


# ----------------------------------------------------------------------------------------------
# Dataset


@pytest.fixture
def dataset_dir(tmp_path):
    files = record(tmp_path / "train" / "s0", 6, T0)
    files[2][0].write_bytes(np.random.default_rng(0).integers(0, 256, 500, dtype=np.uint8).tobytes())  # corrupt JPEG
    return tmp_path, files


def test_ftdataset_items_and_default_transform(dataset_dir):
    root, _ = dataset_dir
    ds = FTDataset(scan_dataset(root, "train"), with_efforts=True)
    item = ds[0]
    assert item["image"].shape == (3, H, W) and item["image"].dtype == torch.float32
    assert item["image"].min() >= 0 and item["image"].max() <= 1
    # BGR kept: channel 0 is blue (k=0 -> 0), channel 1 green (128), channel 2 red (0).
    assert abs(item["image"][1].mean().item() - 128 / 255) < 0.02 and item["image"][2].max() < 0.05
    assert item["wrench"].dtype == torch.float32 and item["wrench"].shape == (6,)
    np.testing.assert_allclose(item["wrench"].numpy(), wrench_for(0), rtol=1e-6)
    assert item["efforts"].dtype == torch.float32
    np.testing.assert_array_equal(item["efforts"].numpy(), [0, 1, 2, 3, 4, 5])
    assert item["index"] == 0 and item["sample_index"] == 0
    custom = FTDataset(ds.samples, transform=lambda im: torch.full((3, 4, 4), float(im[0, 0, 0])))
    assert custom[3]["image"].shape == (3, 4, 4) and custom[3]["image"][0, 0, 0] == pytest.approx(30, abs=3)


def test_ftdataset_skips_and_counts_the_corrupt_jpeg(dataset_dir):
    root, files = dataset_dir
    ds = FTDataset(scan_dataset(root, "train"))
    assert len(ds) == 6  # the corrupt file has a valid stem and an F/T: it is paired
    items = [ds[i] for i in range(len(ds))]
    assert ds.skipped == {files[2][0]} and "unreadable" in ds.skip_reasons[files[2][0]]
    assert items[2]["index"] == 2 and items[2]["sample_index"] == 3
    np.testing.assert_allclose(items[2]["wrench"].numpy(), wrench_for(3), rtol=1e-6)  # the next sample
    for it in items:  # every returned image matches its wrench
        k = int(round(it["wrench"][0].item()))
        assert abs(it["image"][0].mean().item() * 255 - 10 * k) < 3
    # the item that met the corrupt file says so (a DataLoader worker's copy would too); the rest
    # say nothing, and a second pass does not report it again
    assert items[2]["skipped"].startswith(f"{files[2][0]} (image unreadable")
    assert all(it["skipped"] == "" for k, it in enumerate(items) if k != 2) and ds[2]["skipped"] == ""
    # evaluation keeps each sample once: the corrupt one is left out, not counted as sample 3
    from estimator.data import first_of_each

    assert first_of_each([it["sample_index"] for it in items]).tolist() == [0, 1, 2, 4, 5]


def test_ftdataset_skips_a_missing_ft_and_raises_when_nothing_is_readable(dataset_dir):
    root, files = dataset_dir
    index = scan_dataset(root, "train")
    files[5][1].unlink()  # the F/T goes missing after scanning
    ds = FTDataset(index)
    assert ds[5]["sample_index"] == 0  # wraps around
    assert files[5][1] in ds.skipped and "does not exist" in ds.skip_reasons[files[5][1]]
    bad = FTDataset([index.samples[2], index.samples[5]])
    with pytest.raises(RuntimeError, match="none of the 2 samples"):
        bad[0]
    assert bad.skipped == {files[2][0], files[5][1]}


def flip_noise(image: torch.Tensor, wrench: torch.Tensor, gen: torch.Generator):
    """A test augmentation: random brightness and random sign flip of Fy, both from ``gen``."""
    gain = torch.rand((), generator=gen)
    sign = 1.0 if torch.rand((), generator=gen) < 0.5 else -1.0
    w = wrench.clone()
    w[1] *= sign
    return image * gain, w


def draws(ds: FTDataset) -> torch.Tensor:
    return torch.stack([ds[i]["image"].mean() for i in range(len(ds))])


def test_augment_reproducible_per_seed_and_epoch(tmp_path):
    record(tmp_path / "train" / "s", 6, T0)
    samples = scan_dataset(tmp_path, "train").samples
    a, b = FTDataset(samples, augment=flip_noise, seed=7), FTDataset(samples, augment=flip_noise, seed=7)
    a.set_epoch(3)
    b.set_epoch(3)
    torch.testing.assert_close(draws(a), draws(b))
    ref = draws(a)
    b.set_epoch(4)
    assert not torch.allclose(draws(b), ref)
    assert not torch.allclose(draws(FTDataset(samples, augment=flip_noise, seed=8)), draws(FTDataset(samples, augment=flip_noise, seed=7)))
    # Augmentation does not depend on the order of access or on torch's global RNG.
    torch.manual_seed(123)
    torch.testing.assert_close(torch.stack([a[i]["image"].mean() for i in reversed(range(6))]).flip(0), ref)
    assert len({sample_seed(7, 3, i) for i in range(6)}) == 6


def test_augment_in_dataloader_workers_is_the_same_and_not_repeated(tmp_path):
    record(tmp_path / "train" / "s", 8, T0)
    ds = FTDataset(scan_dataset(tmp_path, "train"), augment=flip_noise, seed=1)
    ds.set_epoch(2)
    ref = draws(ds)
    loader = DataLoader(ds, batch_size=2, num_workers=2, shuffle=False)
    got = torch.cat([batch["image"].flatten(1).mean(1) for batch in loader])
    torch.testing.assert_close(got, ref)
    # Worker 0 gets batches 0, 2 and worker 1 batches 1, 3: their random numbers differ.
    gains = ref / draws(FTDataset(ds.samples))
    assert len(set(np.round(gains.numpy(), 6))) == 8


# ----------------------------------------------------------------------------------------------
# Statistics


def test_loss_weight_c_is_ratio_of_stds_of_absolute_values():
    w = np.array([[1, -2, 3, 0.1, -0.2, 0.3],
                  [-4, 5, -6, -0.4, 0.5, 0.6]])
    # |F| pooled = 1..6, |T| pooled = 0.1..0.6: std ratio exactly 10.
    assert loss_weight_c(w) == pytest.approx(10.0, rel=1e-12)
    rng = np.random.default_rng(0)
    w = rng.normal(size=(50, 6)) * [3, 4, 5, 0.1, 0.2, 0.3] + [1, 0, -2, 0, 0.05, 0]
    hand = np.std(np.abs(w[:, :3]).ravel()) / np.std(np.abs(w[:, 3:]).ravel())
    assert loss_weight_c(w) == pytest.approx(hand, rel=1e-12)
    assert loss_weight_c(w) != pytest.approx(np.std(w[:, :3]) / np.std(w[:, 3:]), rel=1e-3)  # not signed values
    with pytest.raises(ValueError):
        loss_weight_c(np.zeros((3, 5)))


def test_wrench_array_reads_every_ft(tmp_path):
    record(tmp_path / "train" / "s", 4, T0)
    index = scan_dataset(tmp_path, "train")
    arr = wrench_array(index)
    assert arr.shape == (4, 6)
    np.testing.assert_allclose(arr, [wrench_for(k) for k in range(4)], rtol=1e-6)
    index.samples[1].ft_path.unlink()
    with pytest.raises(FileNotFoundError, match=index.samples[1].ft_path.name):
        wrench_array(index)


def test_a_dataset_without_images_reads_no_image_file(tmp_path) -> None:
    """The Effort Baseline reads efforts only: FTDataset(with_images=False) never opens a JPEG."""
    from estimator.data import FTDataset, scan_dataset, write_sample

    state = {"lift_effort": 1.0, "arm_effort": 2.0, "roll_effort": 0.0, "pitch_effort": 0.0, "yaw_effort": 0.0,
             "gripper_effort": 0.0}
    for k in range(3):
        write_sample(tmp_path / "train" / "s", 100.0 + k, np.zeros((8, 8, 3), np.uint8), 100.0 + k, np.full(6, k, float),
                     state)
    for p in (tmp_path / "train" / "s" / "cam").iterdir():
        p.write_bytes(b"not a jpeg")  # would be skipped as unreadable if it were read
    ds = FTDataset(scan_dataset(tmp_path, "train"), transform=lambda im: torch.zeros(0), with_efforts=True,
                   with_images=False)
    items = [ds[i] for i in range(3)]
    assert [float(it["wrench"][0]) for it in items] == [0.0, 1.0, 2.0] and not ds.skipped
    assert float(items[0]["efforts"][1]) == 2.0
    with pytest.raises(RuntimeError, match="readable"):
        FTDataset(scan_dataset(tmp_path, "train"), transform=lambda im: torch.zeros(0))[0]
