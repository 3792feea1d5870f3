"""Tests of estimator.data.torch_dataset: samples as tensors, unreadable files skipped, seeded augmentation."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from estimator.data.layout import write_sample
from estimator.data.index import scan_dataset
from estimator.data.torch_dataset import FTDataset, first_of_each, sample_seed
from recording import H, T0, W, record, wrench_for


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

def test_a_dataset_without_images_reads_no_image_file(tmp_path) -> None:
    """The Effort Baseline reads efforts only: FTDataset(with_images=False) never opens a JPEG."""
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
