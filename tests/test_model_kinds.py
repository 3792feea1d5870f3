"""Tests of estimator.training.kinds: one kind per config model, each saying what it reads and builds."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from estimator.training.config import MODELS, config_from_dict
from estimator.data.layout import write_sample
from estimator.model.effort_baseline import EffortMLP
from estimator.data.index import scan_dataset
from estimator.model.net import VFTSNet
from estimator.training.kinds import MODEL_KINDS, EffortBaselineKind, VFTSNetKind, model_kind


def test_every_config_model_has_a_kind():
    assert tuple(MODEL_KINDS) == MODELS
    assert isinstance(model_kind("vfts"), VFTSNetKind) and isinstance(model_kind("effort_mlp"), EffortBaselineKind)
    with pytest.raises(ValueError, match="'resnet50' is not one of"):
        model_kind("resnet50")


def test_each_kind_reads_its_input_and_builds_its_model():
    batch = {"image": torch.ones(2, 3, 4, 4, dtype=torch.float64), "efforts": torch.zeros(2, 6)}
    cpu = torch.device("cpu")
    vfts, effort = model_kind("vfts"), model_kind("effort_mlp")
    assert (vfts.with_images, vfts.with_efforts, effort.with_images, effort.with_efforts) == (True, False, False, True)
    x = vfts.batch_input(batch, cpu)
    assert x.shape == (2, 3, 4, 4) and x.dtype == torch.float32
    assert effort.batch_input(batch, cpu).shape == (2, 6)
    cfg = config_from_dict({"data_roots": ["x"]})
    assert isinstance(vfts.build(cfg), VFTSNet) and isinstance(effort.build(cfg), EffortMLP)
    assert "random initialization" in vfts.build_note(cfg) and effort.build_note(cfg) is None
    assert vfts.augment(cfg) is not None and effort.augment(cfg) is None
    assert effort.transform(cfg)(np.zeros((0, 0, 3), np.uint8)).numel() == 0


def test_the_effort_baseline_needs_robot_states(tmp_path):
    for k in range(3):
        write_sample(tmp_path / "train" / "s", 100.0 + k, np.zeros((8, 8, 3), np.uint8), 100.0 + k, np.zeros(6),
                     {"lift_effort": float(k), "arm_effort": 1.0}, write_state=True)
    samples = scan_dataset(tmp_path, "train").samples
    with pytest.raises(ValueError, match="no roll, pitch, yaw, gripper effort"):
        model_kind("effort_mlp").fit_to_data(EffortMLP(), samples)
    model_kind("vfts").fit_to_data(VFTSNet(), samples)  # nothing to fit
