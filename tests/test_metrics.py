"""Tests of estimator.evaluation.metrics, estimator.training.config, the loss, the sampler and the Effort Baseline MLP."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from estimator.training.config import (
    AUTHORS_LOSS_WEIGHT_C,
    CONFIG_DIR,
    TrainConfig,
    config_from_dict,
    load_config,
    parse_override,
    shipped_config,
)
from estimator.data.augment import TrainAugment
from estimator.model.effort_baseline import EFFORT_KEYS, EffortMLP, load_effort_checkpoint, save_effort_checkpoint
from estimator.evaluation.metrics import (
    constant_predictions,
    evaluate_arrays,
    mae_per_axis,
    mean_angle_error,
    mean_guesser,
    residual_covariance,
    rmse_force,
    rmse_force_axes,
    rmse_per_axis,
    rmse_torque,
    rmse_torque_axes,
    zero_guesser,
)
from estimator.data.loaders import EpochBatchSampler
from estimator.training.loss import loss_weight_c, wrench_loss

TRUE = np.array([[3.0, 4.0, 0.0, 0.0, 0.0, 0.0],
                 [0.0, 0.0, 0.0, 1.0, 2.0, 2.0]])
ZERO = np.zeros((2, 6))


# --- metrics ------------------------------------------------------------------------------------


def test_rmse_force_and_torque_are_euclidean_over_the_three_axes():
    # ||F err||^2 = 25 and 0 -> sqrt(12.5); ||T err||^2 = 0 and 9 -> sqrt(4.5)
    assert rmse_force(ZERO, TRUE) == pytest.approx(math.sqrt(12.5))
    assert rmse_torque(ZERO, TRUE) == pytest.approx(math.sqrt(4.5))
    # sqrt(3) times the pooled per-component RMSE
    err = np.random.default_rng(0).normal(size=(50, 6))
    pooled = math.sqrt(np.mean(err[:, :3] ** 2))
    assert rmse_force(err, np.zeros_like(err)) == pytest.approx(math.sqrt(3) * pooled)


def test_per_axis_rmse_and_mae():
    np.testing.assert_allclose(rmse_per_axis(ZERO, TRUE),
                               [math.sqrt(4.5), math.sqrt(8), 0, math.sqrt(0.5), math.sqrt(2), math.sqrt(2)])
    np.testing.assert_allclose(mae_per_axis(ZERO, TRUE), [1.5, 2.0, 0, 0.5, 1.0, 1.0])


def test_angle_error_only_where_the_true_force_exceeds_the_threshold():
    true = np.array([[0, 5, 0, 0, 0, 0], [2, 0, 0, 0, 0, 0], [0.5, 0, 0, 0, 0, 0]], float)
    pred = np.array([[3, 0, 0, 0, 0, 0], [1, 1, 0, 0, 0, 0], [-1, 0, 0, 0, 0, 0]], float)
    assert mean_angle_error(pred, true) == pytest.approx((90 + 45) / 2)  # the 0.5 N sample is left out
    assert mean_angle_error(pred, true, min_force=0.1) == pytest.approx((90 + 45 + 180) / 3)
    assert math.isnan(mean_angle_error(pred, true, min_force=10.0))
    # a zero estimate has no direction and counts as 90 degrees
    assert mean_angle_error(np.zeros((1, 6)), true[:1]) == pytest.approx(90.0)


def test_both_rmse_forms_on_a_case_computed_by_hand():
    # two samples; force errors (3, 0, 0) and (0, 4, 0) N, torque errors (0, 0, 1) and (0, 0, 0) N·m
    true = np.zeros((2, 6))
    pred = np.array([[3, 0, 0, 0, 0, 1], [0, 4, 0, 0, 0, 0]], float)
    # Euclidean: sqrt((9 + 16) / 2); over axes: sqrt((9 + 16) / 6)
    assert rmse_force(pred, true) == pytest.approx(math.sqrt(12.5))
    assert rmse_force_axes(pred, true) == pytest.approx(math.sqrt(25 / 6))
    assert rmse_torque(pred, true) == pytest.approx(math.sqrt(0.5))
    assert rmse_torque_axes(pred, true) == pytest.approx(math.sqrt(1 / 6))


def test_the_rms_over_axes_reproduces_the_papers_headline_from_its_axis_table():
    """The paper's axis-wise table (tendon gripper): VFTS-Net Fx 1.221, Fy 0.940, Fz 2.484 N and
    the mean guesser's 2.331, 1.562, 3.079 N give its Table I RMSE_F of 1.688 and 2.405 N only as
    the RMS over axes; the Euclidean form of the same errors is 2.92 N. An error that is exactly
    the per-axis RMSE on every sample (signs alternating) has those per-axis figures."""
    for axes, headline, euclid in (((1.221, 0.940, 2.484), 1.688, 2.92), ((2.331, 1.562, 3.079), 2.405, None)):
        err = np.zeros((4, 6))
        err[:, :3] = np.array(axes) * np.array([[1], [-1], [1], [-1]])
        assert rmse_per_axis(err, np.zeros((4, 6)))[:3] == pytest.approx(axes)
        assert rmse_force_axes(err, np.zeros((4, 6))) == pytest.approx(headline, abs=5e-4)
        if euclid is not None:
            assert rmse_force(err, np.zeros((4, 6))) == pytest.approx(euclid, abs=5e-3)


def test_evaluate_arrays_holds_every_metric():
    m = evaluate_arrays(ZERO, TRUE)
    assert m["n"] == 2
    assert m["rmse_f"] == pytest.approx(math.sqrt(12.5))
    assert m["rmse_f_axes"] == pytest.approx(math.sqrt(12.5 / 3)) and m["rmse_t_axes"] == pytest.approx(m["rmse_t"] / math.sqrt(3))
    assert m["rmse_axis"]["Fy"] == pytest.approx(math.sqrt(8))
    assert m["mae_axis"]["Ty"] == pytest.approx(1.0)
    assert m["f_mse"] == pytest.approx(25 / 6) and m["t_mse"] == pytest.approx(9 / 6)
    assert m["n_angle"] == 1 and m["angle_error_deg"] == pytest.approx(90.0)


def test_metrics_reject_bad_shapes_and_non_finite_values():
    with pytest.raises(ValueError, match=r"shape \(N, 6\)"):
        rmse_force(np.zeros((3, 5)), np.zeros((3, 5)))
    with pytest.raises(ValueError, match="same shape"):
        rmse_force(np.zeros((3, 6)), np.zeros((2, 6)))
    bad = TRUE.copy()
    bad[1, 4] = np.nan
    with pytest.raises(ValueError, match="row 1 Ty"):
        evaluate_arrays(ZERO, bad)
    with pytest.raises(ValueError, match="empty"):
        rmse_torque(np.zeros((0, 6)), np.zeros((0, 6)))


def test_mean_and_zero_guessers():
    train = np.array([[1, 2, 3, 4, 5, 6], [3, 2, 1, 0, -1, -2]], float)
    np.testing.assert_allclose(mean_guesser(train), [2, 2, 2, 2, 2, 2])
    np.testing.assert_array_equal(zero_guesser(), np.zeros(6))
    preds = constant_predictions(mean_guesser(train), 3)
    assert preds.shape == (3, 6) and np.all(preds == 2)
    # the mean guesser of the test set itself beats the zero guesser on it
    test = np.random.default_rng(1).normal(loc=3.0, size=(100, 6))
    assert rmse_force(constant_predictions(mean_guesser(test), 100), test) < rmse_force(np.zeros((100, 6)), test)


def test_residual_covariance():
    rng = np.random.default_rng(2)
    true = rng.normal(size=(4000, 6))
    pred = true + rng.normal(size=(4000, 6)) * np.array([1, 2, 3, 0.1, 0.2, 0.3])
    cov = residual_covariance(pred, true)
    assert cov.shape == (6, 6)
    np.testing.assert_allclose(np.diag(cov), np.array([1, 2, 3, 0.1, 0.2, 0.3]) ** 2, rtol=0.1)
    assert residual_covariance(pred[:1], true[:1]).shape == (6, 6)


# --- loss and sampling ----------------------------------------------------------------------------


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


def test_wrench_loss_is_force_mse_plus_c_times_torque_mse():
    pred = torch.zeros(2, 6, requires_grad=True)
    target = torch.tensor([[1.0, 1, 1, 2, 2, 2], [1, 1, 1, 0, 0, 0]])
    loss, f, t = wrench_loss(pred, target, c=5.6)
    assert f.item() == pytest.approx(1.0) and t.item() == pytest.approx(2.0)
    assert loss.item() == pytest.approx(1.0 + 5.6 * 2.0)
    loss.backward()
    # d/dpred of mean((p - y)^2) over 6 elements = 2 (p - y) / 6; torque part times c
    np.testing.assert_allclose(pred.grad[0].numpy(), [-1 / 3] * 3 + [-5.6 * 4 / 6] * 3, rtol=1e-6)
    with pytest.raises(ValueError, match=r"\(B, 6\)"):
        wrench_loss(torch.zeros(2, 3), torch.zeros(2, 3), 1.0)


def test_epoch_batch_sampler_is_seeded_sharded_and_resumable():
    a = [b for b in EpochBatchSampler(22, 4, seed=3, epoch=0)]
    assert a == [b for b in EpochBatchSampler(22, 4, seed=3, epoch=0)]
    assert a != [b for b in EpochBatchSampler(22, 4, seed=3, epoch=1)]
    assert len(a) == 5 and all(len(b) == 4 for b in a) and len({i for b in a for i in b}) == 20
    r0 = EpochBatchSampler(22, 4, seed=3, rank=0, world_size=2).indices()
    r1 = EpochBatchSampler(22, 4, seed=3, rank=1, world_size=2).indices()
    assert len(r0) == len(r1) == 11 and set(r0) | set(r1) == set(range(22)) and not set(r0) & set(r1)
    assert [b for b in EpochBatchSampler(22, 4, seed=3, start_batch=2)] == a[2:]
    with pytest.raises(ValueError, match="fewer than batch_size"):
        EpochBatchSampler(3, 4)


def test_train_augment_flip_negates_fy_tx_tz_and_is_seeded():
    aug = TrainAugment(None, hflip=True)
    img = torch.arange(2 * 3 * 4, dtype=torch.float32).reshape(1, 3, 2, 4)[0] / 24
    w = torch.tensor([1.0, 2, 3, 4, 5, 6])
    flips = 0
    for s in range(40):
        im2, w2 = aug(img, w, torch.Generator().manual_seed(s))
        if not torch.equal(w2, w):
            flips += 1
            assert w2.tolist() == [1, -2, 3, -4, 5, -6]
            assert torch.equal(im2, torch.flip(img, [2]))
        again = aug(img, w, torch.Generator().manual_seed(s))[1]
        assert torch.equal(again, w2)
    assert 8 < flips < 32


# --- config ---------------------------------------------------------------------------------------


def test_defaults_are_the_papers_settings():
    c = TrainConfig()
    assert (c.iterations, c.batch_size, c.learning_rate, c.weight_decay) == (300_000, 4, 1e-4, 0.0)
    assert (c.jitter.brightness, c.jitter.contrast, c.jitter.saturation, c.jitter.hue) == (0.5, 0.5, 0.5, 0.0)
    assert c.dropout == 0.0 and TrainConfig(gripper="pneumatic").dropout == 0.25
    assert c.loss_weight_c is None and c.hflip is False and c.amp is False


def test_shipped_configs_reproduce_the_paper():
    tendon, pneu, effort = shipped_config("vfts_tendon"), shipped_config("vfts_pneumatic"), shipped_config("effort_baseline")
    for cfg in (tendon, pneu):
        assert cfg.model == "vfts"
        assert (cfg.iterations, cfg.learning_rate, cfg.batch_size) == (300_000, 1e-4, 4)
        assert cfg.val_split != cfg.test_split
    assert tendon.loss_weight_c == AUTHORS_LOSS_WEIGHT_C["tendon"] == 5.600968717041305
    assert pneu.loss_weight_c == AUTHORS_LOSS_WEIGHT_C["pneumatic"] == 9.293692060212717
    assert tendon.dropout == 0.0 and pneu.dropout == 0.25
    # the crop follows the gripper: left 59 (tendon) or 84 (pneumatic) in the 275x366 resized frame
    from estimator.model.preprocess import crop_box

    assert tendon.preprocess_config().gripper == "tendon" and pneu.preprocess_config().gripper == "pneumatic"
    assert 59 in crop_box(480, 640, tendon.preprocess_config()) and 84 in crop_box(480, 640, pneu.preprocess_config())
    assert effort.model == "effort_mlp" and effort.loss_weight_c == AUTHORS_LOSS_WEIGHT_C["tendon"]
    assert sorted(p.name for p in CONFIG_DIR.glob("*.yaml")) == [
        "effort_baseline.yaml", "vfts_pneumatic.yaml", "vfts_synthetic.yaml", "vfts_tendon.yaml"]
    # the CPU-sized synthetic config: the paper's crop region at 128 px, c from the training data
    synth = load_config(CONFIG_DIR / "vfts_synthetic.yaml")
    pc = synth.preprocess_config()
    assert (pc.resize_short, pc.crop_size, synth.loss_weight_c, synth.pretrained) == (157, 128, None, None)
    assert abs(pc.crop_size / pc.resize_short - 224 / 275) < 0.01 and synth.val_split != synth.test_split


def test_unknown_keys_are_named(tmp_path: Path):
    p = tmp_path / "c.yaml"
    p.write_text("iterations: 10\nlearnig_rate: 0.1\nbatchsize: 2\n")
    with pytest.raises(ValueError, match=r"unknown TrainConfig keys: \['batchsize', 'learnig_rate'\] "
                                         r"\(did you mean 'batch_size' for 'batchsize', 'learning_rate'"):
        load_config(p)
    with pytest.raises(ValueError, match=r"TrainConfig.jitter: unknown JitterConfig keys: \['hues'\]"):
        config_from_dict({"jitter": {"hues": 0.1}})


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [("iterations", "many", "an int"), ("iterations", 1.5, "an int"), ("hflip", "yes", "true or false"),
     ("learning_rate", "fast", "a finite float"), ("data_roots", "data/x", "a list of"), ("batch_size", True, "an int"),
     ("val_split", 3, "a str or None"), ("learning_rate", float("inf"), "a finite float")],
)
def test_wrong_types_name_key_value_and_type(key, value, expected):
    with pytest.raises(ValueError) as err:
        config_from_dict({key: value})
    msg = str(err.value)
    assert f"TrainConfig.{key}" in msg and repr(value) in msg and f"expected {expected}" in msg


def test_bad_values_are_refused():
    with pytest.raises(ValueError, match="model: value 'resnet' is not one of"):
        config_from_dict({"model": "resnet"})
    with pytest.raises(ValueError, match="iterations: value 0 must be >= 1"):
        config_from_dict({"iterations": 0})
    with pytest.raises(ValueError, match="test split"):
        config_from_dict({"val_split": "test"})
    with pytest.raises(ValueError, match="jitter.hue"):
        config_from_dict({"jitter": {"hue": 0.2}})
    with pytest.raises(ValueError, match="preprocess"):
        config_from_dict({"preprocess": {"crop_size": 300}})


def test_overrides_are_parsed_as_yaml(tmp_path: Path):
    assert parse_override("learning_rate=1e-3") == ("learning_rate", 1e-3)  # not the string "1e-3"
    assert parse_override("data_roots=[a, b]") == ("data_roots", ["a", "b"])
    assert parse_override("val_split=null") == ("val_split", None)
    assert parse_override("output_dir=runs/x=1") == ("output_dir", "runs/x=1")
    with pytest.raises(ValueError, match="key=value"):
        parse_override("iterations")
    p = tmp_path / "c.yaml"
    p.write_text("gripper: pneumatic\nlearning_rate: 1e-4\n")
    cfg = load_config(p, dict(parse_override(s) for s in ["iterations=20", "jitter.brightness=0.2", "hflip=true"]))
    assert (cfg.iterations, cfg.jitter.brightness, cfg.jitter.contrast, cfg.hflip) == (20, 0.2, 0.5, True)
    assert cfg.learning_rate == 1e-4 and cfg.dropout == 0.25
    with pytest.raises(ValueError, match="TrainConfig.iterations: expected an int, got 'x'"):
        load_config(p, {"iterations": "x"})
    assert config_from_dict(cfg.to_dict()) == cfg  # round trip


# --- Effort Baseline ------------------------------------------------------------------------------


def test_effort_mlp_has_the_authors_keys_and_loads_their_state_dict(tmp_path: Path):
    m = EffortMLP()
    shapes = {k: tuple(v.shape) for k, v in m.state_dict().items()}
    assert shapes["fc_layers.0.weight"] == (128, 6) and shapes["fc_layers.2.weight"] == (128, 128)
    assert shapes["fc_layers.4.weight"] == (6, 128) and shapes["fc_layers.4.bias"] == (6,)
    assert EFFORT_KEYS == ("lift_effort", "arm_effort", "roll_effort", "pitch_effort", "yaw_effort", "gripper_effort")
    torch.manual_seed(0)
    authors = {k: torch.randn_like(v) for k, v in m.state_dict().items() if k.startswith("fc_layers.")}
    torch.save(authors, tmp_path / "model_0.pth")
    loaded, meta = load_effort_checkpoint(tmp_path / "model_0.pth")
    assert meta["source"] == "authors"
    x = torch.randn(5, 6)
    ref = torch.nn.Sequential(torch.nn.Linear(6, 128), torch.nn.ReLU(), torch.nn.Linear(128, 128), torch.nn.ReLU(),
                              torch.nn.Linear(128, 6))
    ref.load_state_dict({k.removeprefix("fc_layers."): v for k, v in authors.items()})
    torch.testing.assert_close(loaded(x), ref(x))  # raw efforts, as the authors


def test_effort_mlp_standardization_round_trips_through_a_checkpoint(tmp_path: Path):
    m = EffortMLP(input_mean=[10, -2, 0, 1, 0, -2], input_std=[5, 1, 0, 2, 1, 1])
    assert m.input_std[2].item() == 1.0  # zero spread -> left unscaled
    save_effort_checkpoint(tmp_path / "e.pt", m, {"gripper": "tendon", "step": 3})
    m2, meta = load_effort_checkpoint(tmp_path / "e.pt")
    assert meta["step"] == 3
    x = torch.tensor([[12.0, -1, 0.3, 1, 0, -2]])
    torch.testing.assert_close(m2(x), m.eval()(x))
    torch.testing.assert_close(m2(torch.tensor([[10.0, -2, 0, 1, 0, -2]])), m2(torch.tensor([[float("nan")] * 6])))
    with pytest.raises(ValueError, match=r"\(B, 6\)"):
        m2(torch.zeros(1, 5))
