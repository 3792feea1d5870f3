"""Tests of the trainer (estimator.training.trainer, its CLI estimator.cli.train) and estimator.evaluation.evaluate on a tiny
synthetic dataset in the authors' layout.

The images encode the wrench (a bright square whose position follows Fx and Fy), so a few dozen
iterations lower the training loss. A reduced input size (crop 112 of a 128-px resize) keeps the
run short; the preprocessing path is otherwise the released one.
"""

from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from estimator.model.checkpoint import load_checkpoint, load_optimizer_state
from estimator.training.config import TrainConfig, config_from_dict
from estimator.data.layout import write_sample
from estimator.evaluation.evaluate import evaluate_checkpoint
from estimator.evaluation.figures import draw_force_arrows
from estimator.cli.train import main as train_main
from estimator.training.log import METRICS_COLUMNS
from estimator.training.trainer import train

SMALL_INPUT = {"resize_short": 128, "crop_size": 112, "crop_top": 16}


def _image(w: np.ndarray) -> np.ndarray:
    img = np.full((480, 640, 3), 40, np.uint8)
    cx, cy = int(300 - 50 * w[1]), int(285 + 50 * w[0])  # image-right = -Fy, image-down = +Fx
    cv2.rectangle(img, (cx - 30, cy - 30), (cx + 30, cy + 30), (255, 255, 255), -1)
    return img


def make_dataset(root: Path, sessions: dict[str, int], n: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    for split, count in sessions.items():
        for s in range(count):
            for k in range(n):
                fx, fy = rng.uniform(-2.5, 2.5, 2)
                w = np.array([fx, fy, -4 + fx, 0.1 * fy, -0.1 * fx, 0.02 * fx * fy])
                t = 1663012345.0 + 1000 * s + k / 10
                state = {"lift_effort": 10 + 3 * fx, "arm_effort": -2 + fy, "roll_effort": 0.1,
                         "pitch_effort": fx, "yaw_effort": fy, "gripper_effort": -2.0}
                write_sample(root / split / f"{split}_{s}", t, _image(w), t + 0.008, w, state=state)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("vfts_data")
    make_dataset(root, {"train": 3, "test": 1}, n=8)
    return root


def _config(dataset: Path, out: Path, **kw) -> TrainConfig:
    base = dict(data_roots=[str(dataset)], val_split=None, val_fraction=0.3, iterations=20, batch_size=4,
                val_every=10, log_every=4, val_batch_size=8, output_dir=str(out), device="cpu",
                preprocess=SMALL_INPUT, progress=False, seed=0, learning_rate=1e-3)
    base.update(kw)
    return config_from_dict(base)


@pytest.fixture(scope="module")
def trained(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    torch.set_num_threads(2)
    return train(_config(dataset, out)), out


def test_training_lowers_the_loss_and_logs_metrics(trained):
    result, out = trained
    losses = [float(r["train_loss"]) for r in result.history if r["train_loss"] not in ("", None)]
    assert len(losses) == 6  # iterations 4, 8, 10 (validation), 12, 16, 20 (validation)
    assert np.mean(losses[-2:]) < 0.7 * losses[0], losses
    assert result.step == 20 and result.n_train == 16 and result.n_val == 8
    with open(out / "metrics.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0].keys()) == METRICS_COLUMNS
    val_rows = [r for r in rows if r["val_loss"]]
    assert [int(r["iteration"]) for r in val_rows] == [10, 20]
    for r in val_rows:  # val_loss = f_mse + c t_mse on the validation set
        assert float(r["val_loss"]) == pytest.approx(float(r["f_mse"]) + result.loss_weight_c * float(r["t_mse"]))
    assert (out / "config.yaml").is_file()


def test_best_checkpoint_loads_with_its_meta(trained, dataset):
    result, out = trained
    model, meta = load_checkpoint(result.best_path)
    assert meta.step == result.best_step and meta.val_loss == pytest.approx(result.best_val_loss)
    assert meta.gripper == "tendon" and meta.preprocess.crop_size == 112 and meta.dropout == 0.0
    from estimator.data.index import scan_dataset, wrench_array
    from estimator.training.loss import loss_weight_c
    from estimator.data.splits import split_by_session

    train_s, val_s = split_by_session(scan_dataset(dataset, "train"), val_fraction=0.3, seed=0)
    # c computed on the training samples only (loss_weight_c: null), and their mean wrench
    assert meta.loss_weight_c == pytest.approx(loss_weight_c(wrench_array(train_s)))
    np.testing.assert_allclose(meta.target_mean, wrench_array(train_s).mean(axis=0), rtol=1e-6)
    cov = np.array(meta.residual_cov)
    assert cov.shape == (6, 6) and np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > -1e-9)
    assert meta.config["train_config"]["iterations"] == 20 and meta.config["n_val"] == len(val_s)
    assert load_optimizer_state(result.best_path) is None
    assert load_optimizer_state(result.last_path)["optimizer"]["state"]  # Adam moments for resume
    x = torch.rand(1, 3, 112, 112)
    assert model(x).shape == (1, 6)


def test_resume_continues_from_last_step(trained, dataset, tmp_path):
    result, out = trained
    cfg = _config(dataset, out, iterations=24, val_every=4, resume=str(result.last_path))
    resumed = train(cfg)
    assert resumed.step == 24
    _, meta = load_checkpoint(resumed.last_path)
    assert meta.step == 24
    with open(out / "metrics.csv", newline="") as fh:
        iters = [int(r["iteration"]) for r in csv.DictReader(fh)]
    assert iters[-1] == 24 and max(iters[:-1]) == 20  # appended after the first run's rows
    assert resumed.best_val_loss <= result.best_val_loss


def test_evaluate_writes_the_report_and_figures(trained, dataset, tmp_path):
    result, _ = trained
    res = evaluate_checkpoint(result.best_path, dataset, "test", tmp_path / "eval", arrow_frames=2)
    methods = [r["method"] for r in res.rows]
    assert methods == ["Zero-Guesser", "Mean-Guesser", "VFTS-Net"]
    assert res.pred.shape == res.true.shape == (8, 6)
    md = (tmp_path / "eval" / "report.md").read_text()
    assert "RMSE_F (N)" in md and "RMSE_F Euclidean (N)" in md and "Mean-Guesser" in md and "Tendon-Act." in md
    with open(tmp_path / "eval" / "report.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["method"] for r in rows] == methods and {"rmse_f_axes", "rmse_t_axes", "rmse_f", "rmse_t", "rmse_Fx", "rmse_Tz"} <= set(rows[0])
    vfts = res.metrics["VFTS-Net"]
    from estimator.evaluation.metrics import rmse_force

    assert vfts["rmse_f"] == pytest.approx(rmse_force(res.pred, res.true))
    assert float(rows[-1]["rmse_f_axes"]) == pytest.approx(vfts["rmse_f"] / np.sqrt(3), rel=1e-5)
    pngs = sorted(p.name for p in (tmp_path / "eval").glob("*.png"))
    assert pngs == ["arrows_0.png", "arrows_1.png", "ft_vs_time_test_0.png", "hist2d.png"]
    for p in pngs:
        img = cv2.imread(str(tmp_path / "eval" / p))
        assert img is not None and img.shape[0] > 100 and img.std() > 1


def test_a_corrupt_test_image_is_left_out_of_the_metrics_and_named_in_the_report(trained, dataset, tmp_path):
    """Metrics with one corrupt sample equal those computed without it (it is not replaced by
    its neighbour), and the report names it."""
    import shutil

    result, _ = trained
    copy = tmp_path / "data"
    shutil.copytree(dataset / "test", copy / "test")
    images = sorted((copy / "test").rglob("*.jpg"))
    bad = images[3]
    bad.write_bytes(b"not a jpeg")
    with_bad = evaluate_checkpoint(result.best_path, copy, "test", tmp_path / "eval", figures=False)
    bad.unlink()  # the same split without that sample (its F/T file is left unpaired)
    without = evaluate_checkpoint(result.best_path, copy, "test", None, figures=False)
    assert len(with_bad.true) == len(without.true) == len(images) - 1
    np.testing.assert_allclose(with_bad.pred, without.pred, rtol=1e-6, atol=1e-7)
    assert with_bad.metrics["VFTS-Net"]["rmse_f"] == pytest.approx(without.metrics["VFTS-Net"]["rmse_f"], rel=1e-9)
    assert with_bad.left_out == [str(bad)] and without.left_out == []
    assert f"- {bad}" in (tmp_path / "eval" / "report.md").read_text()


def test_an_unreadable_training_image_is_reported_by_path_at_the_end_of_its_epoch(dataset, tmp_path, capsys):
    """Found in a DataLoader worker process, the corrupt file still reaches the training log,
    once, by path; the run goes on."""
    import shutil

    from estimator.training.validation_split import split_for_training

    copy = tmp_path / "data"
    shutil.copytree(dataset / "train", copy / "train")
    cfg = _config(copy, tmp_path / "run", iterations=8, val_every=8, progress=True, workers=1)
    train_samples, _, _ = split_for_training(cfg)
    bad = train_samples[5].image_path  # a training sample: 8 steps of 4 cover its 16 twice
    bad.write_bytes(b"not a jpeg")
    res = train(cfg)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "unreadable training sample" in ln]
    assert res.step == 8 and res.skipped == 1
    assert len(lines) == 1 and lines[0].startswith("epoch 0: 1 unreadable training sample(s) skipped: ")
    assert f"{bad} (image unreadable" in lines[0]


def test_effort_baseline_trains_and_is_evaluated(dataset, trained, tmp_path):
    result, _ = trained
    cfg = _config(dataset, tmp_path / "effort", model="effort_mlp", iterations=30, val_every=30, batch_size=8)
    eres = train(cfg)
    assert eres.best_path.is_file()
    res = evaluate_checkpoint(result.best_path, dataset, "test", tmp_path / "eval", effort_checkpoint=eres.best_path,
                              figures=False)
    assert [r["method"] for r in res.rows] == ["Zero-Guesser", "Mean-Guesser", "Effort Baseline", "VFTS-Net"]
    assert np.isfinite(res.metrics["Effort Baseline"]["rmse_f"])


def test_cli_refuses_bad_config_and_validation_on_test(tmp_path, capsys):
    p = tmp_path / "c.yaml"
    p.write_text("iterations: ten\n")
    assert train_main(["--config", str(p)]) == 2
    assert "TrainConfig.iterations: expected an int, got 'ten'" in capsys.readouterr().err
    assert train_main(["--config", str(p), "--set", "iterations=5", "--set", "val_split=test"]) == 2
    assert "test split" in capsys.readouterr().err


def test_cli_answers_bad_inputs_in_one_line_before_training(dataset, tmp_path, capsys):
    """A missing data root, a root without the split, and an output path that is a file: one line
    on stderr naming the problem, status 2, no traceback and no training started."""
    (tmp_path / "empty").mkdir()
    (tmp_path / "a_file").write_text("x")
    cfg = tmp_path / "c.yaml"
    cfg.write_text("iterations: 2\nval_split: null\nprogress: false\n")
    cases = [
        ([f"data_roots=[{tmp_path / 'missing'}]", f"output_dir={tmp_path / 'o1'}"], f"dataset root {tmp_path / 'missing'} does not exist"),
        ([f"data_roots=[{tmp_path / 'empty'}]", f"output_dir={tmp_path / 'o2'}"], f"split folder {tmp_path / 'empty' / 'train'} does not exist"),
        ([f"data_roots=[{dataset}]", f"output_dir={tmp_path / 'a_file'}"], f"output_dir {tmp_path / 'a_file'} is a file, not a folder"),
        ([f"data_roots=[{dataset}]", f"output_dir={tmp_path / 'a_file' / 'run'}"],
         f"output_dir {tmp_path / 'a_file' / 'run'} cannot be created: Not a directory"),
        ([f"data_roots=[{dataset}]", f"output_dir={tmp_path / 'o3'}", f"pretrained={tmp_path / 'resnet18.pth'}"],
         f"pretrained: {tmp_path / 'resnet18.pth'} not found"),
        ([f"data_roots=[{dataset}]", f"output_dir={tmp_path / 'o4'}", f"resume={tmp_path / 'empty'}"],
         f"resume: {tmp_path / 'empty'} is not a file"),
        ([f"data_roots=[{dataset}]", f"output_dir={tmp_path / 'o5'}", "seed=-1"],
         f"invalid config in {str(cfg)!r} with overrides of data_roots, output_dir, seed: seed: value -1 must be >= 0"),
    ]
    for sets, message in cases:
        argv = ["--config", str(cfg)] + [a for s in sets for a in ("--set", s)]
        assert train_main(argv) == 2
        err = capsys.readouterr().err
        assert err.strip() == f"vfts-train: {message}"
    assert not any((tmp_path / f"o{k}").exists() for k in range(1, 6))


def test_cli_answers_a_mistake_found_once_training_has_started_in_one_line(dataset, tmp_path, capsys):
    """A pretrained file that is there but is not a ResNet-18 is found when the model is built:
    still one line and status 2."""
    (tmp_path / "resnet18.pth").write_bytes(b"not a torch file")
    argv = ["--config", "vfts_tendon", "--set", f"data_roots=[{dataset}]", "--set", "val_split=null",
            "--set", f"output_dir={tmp_path / 'run'}", "--set", f"pretrained={tmp_path / 'resnet18.pth'}",
            "--set", "progress=false", "--set", "device=cpu", "--set", "workers=0"]
    assert train_main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vfts-train: torchvision resnet18 weights file {str(tmp_path / 'resnet18.pth')!r} is not "
                          "a readable checkpoint") and err.count("\n") == 1


def test_a_shipped_config_is_found_by_name_from_any_folder_and_the_help_lists_them(dataset, tmp_path, monkeypatch,
                                                                                  capsys):
    from estimator.training.config import shipped_config_names

    monkeypatch.chdir(tmp_path)  # not the repository: the name is resolved in the package
    assert train_main(["--config", "vfts_tendon", "--set", "data_roots=[nowhere]"]) == 2
    assert capsys.readouterr().err == "vfts-train: dataset root nowhere does not exist\n"  # the config was read
    with pytest.raises(SystemExit) as exc:
        train_main(["--help"])
    assert exc.value.code == 0
    help_text = " ".join(capsys.readouterr().out.split())
    assert all(name in help_text for name in shipped_config_names()) and len(shipped_config_names()) == 4
    assert "vfts-synth --out data/synth_try" in help_text and "--config vfts_synthetic" in help_text
    assert "pretrained: null, so the backbone starts from random weights" in help_text


def test_the_training_log_says_the_backbone_is_random_and_what_validation_holds(trained):
    """train.log holds the run's messages even without the progress bar (progress: false)."""
    result, out = trained
    log = (out / "train.log").read_text().splitlines()
    assert log[0] == f"training vfts (tendon) on 16 samples; c = {result.loss_weight_c:.6g}; device cpu"
    assert log[1] == "validation: 1 of 3 'train' sessions held out (8 of 24 samples, 33.3 %) for val_fraction 0.3 (seed 0)"
    assert any(line.startswith("backbone: random initialization (pretrained: null)") for line in log)
    assert any(line.startswith("iteration 20: val loss") for line in log)


def test_the_validation_report_says_what_was_held_out_and_a_greedy_split_is_refused(dataset, tmp_path, capsys):
    from estimator.training.validation_split import split_for_training

    # three sessions of 8: val_fraction 0.3 holds out one whole session, a third of the samples
    train_s, val_s, how = split_for_training(_config(dataset, tmp_path / "o", val_fraction=0.3))
    assert (len(train_s), len(val_s)) == (16, 8)
    assert how == "1 of 3 'train' sessions held out (8 of 24 samples, 33.3 %) for val_fraction 0.3 (seed 0)"
    # 0.34 needs a second session (one is 33 %): two thirds would go to validation. The hint is a
    # val_fraction the config accepts and that holds out one session
    with pytest.raises(ValueError, match=r"too little to train on: 2 of 3 'train' sessions held out \(16 of 24 "
                                         r"samples, 66\.7 %\) for val_fraction 0\.34, more than 50%; set val_fraction "
                                         r"to 0\.333 or less to hold out one session \(33\.3 % of the samples\)"):
        split_for_training(_config(dataset, tmp_path / "o", val_fraction=0.34))
    _, val_s, how = split_for_training(_config(dataset, tmp_path / "o", val_fraction=0.333))
    assert len(val_s) == 8 and how.startswith("1 of 3 'train' sessions held out (8 of 24 samples")
    # a val folder: its count is given
    both = tmp_path / "both"
    make_dataset(both, {"train": 1, "val": 1}, n=3)
    assert split_for_training(_config(both, tmp_path / "o", val_split="val"))[2] == "split 'val' (3 samples)"
    # one session cannot be split; the hint is one the config accepts (val_fraction=0 is not)
    one = tmp_path / "one"
    make_dataset(one, {"train": 1}, n=4)
    with pytest.raises(ValueError, match="set val_split: val") as exc:
        split_for_training(_config(one, tmp_path / "o"))
    assert "val_fraction=0" not in str(exc.value)


def test_eval_cli_answers_bad_inputs_in_one_line(dataset, tmp_path, capsys):
    from estimator.cli.evaluate import main as eval_main

    (tmp_path / "a_file").write_text("x")
    assert eval_main(["--checkpoint", str(tmp_path / "none.pt"), "--data", str(dataset)]) == 2
    assert capsys.readouterr().err.strip() == f"vfts-eval: checkpoint not found: {tmp_path / 'none.pt'}"
    ckpt = tmp_path / "c.pt"
    ckpt.write_bytes(b"")
    assert eval_main(["--checkpoint", str(ckpt), "--data", str(dataset), "--out", str(tmp_path / "a_file")]) == 2
    assert capsys.readouterr().err.strip() == f"vfts-eval: --out {tmp_path / 'a_file'} is a file, not a folder"
    assert eval_main(["--checkpoint", str(tmp_path), "--data", str(dataset)]) == 2
    assert capsys.readouterr().err == f"vfts-eval: checkpoint {tmp_path} is a folder, not a file (give its best.pt)\n"
    assert eval_main(["--checkpoint", str(ckpt), "--data", str(dataset), "--out", str(tmp_path / "a_file" / "e")]) == 2
    assert capsys.readouterr().err == f"vfts-eval: --out {tmp_path / 'a_file' / 'e'} cannot be created: Not a directory\n"
    from estimator import CheckpointMeta, VFTSNet, save_checkpoint

    net = VFTSNet()
    save_checkpoint(ckpt, net, CheckpointMeta.authors_defaults("tendon"))
    assert eval_main(["--checkpoint", str(ckpt), "--data", str(tmp_path / "nowhere")]) == 2
    assert capsys.readouterr().err == f"vfts-eval: dataset root {tmp_path / 'nowhere'} does not exist\n"
    with torch.no_grad():
        net.fc_layers[1].bias[4] = float("inf")
    save_checkpoint(ckpt, net, CheckpointMeta.authors_defaults("tendon"))
    assert eval_main(["--checkpoint", str(ckpt), "--data", str(dataset), "--out", str(tmp_path / "e")]) == 2
    assert capsys.readouterr().err == (f"vfts-eval: {str(ckpt)!r}: tensor 'fc_layers.1.bias' holds 1 non-finite "
                                       "value(s) (NaN or inf) of 6; the checkpoint is corrupt or its training diverged\n")


def test_eval_cli_names_a_split_with_no_readable_image_in_one_line(trained, dataset, tmp_path, capsys):
    import shutil

    from estimator.cli.evaluate import main as eval_main

    result, _ = trained
    shutil.copytree(dataset / "test", tmp_path / "data" / "test")
    for p in (tmp_path / "data" / "test").rglob("*.jpg"):
        p.write_bytes(b"")
    assert eval_main(["--checkpoint", str(result.best_path), "--data", str(tmp_path / "data"), "--no-figures",
                      "--out", str(tmp_path / "e")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vfts-eval: none of the 8 samples is readable") and err.count("\n") == 1


def test_force_arrows_follow_the_authors_convention():
    img = np.zeros((200, 200, 3), np.uint8)
    # +Fx only: the ground-truth (green) arrow points down from the centre
    out = draw_force_arrows(img, pred=np.zeros(6), true=np.array([3.0, 0, 0, 0, 0, 0]), scale=20)
    green = (out[:, :, 1] > 150) & (out[:, :, 2] < 100)
    ys, xs = np.nonzero(green[60:])  # skip the text rows
    assert ys.mean() + 60 > 100 and abs(xs.mean() - 100) < 5
    # +Fy only: it points left (image-right = -Fy)
    out = draw_force_arrows(img, pred=np.zeros(6), true=np.array([0, 3.0, 0, 0, 0, 0]), scale=20)
    ys, xs = np.nonzero((out[60:, :, 1] > 150) & (out[60:, :, 2] < 100))
    assert xs.mean() < 100 and abs(ys.mean() + 60 - 100) < 5


def test_cosine_schedule_decays_the_learning_rate_and_is_logged(dataset, tmp_path):
    from estimator.training.config import learning_rate_at

    cfg = _config(dataset, tmp_path, lr_schedule="cosine", iterations=8, val_every=8, log_every=2)
    assert learning_rate_at(cfg, 0) == pytest.approx(1e-3)
    assert learning_rate_at(cfg, 4) == pytest.approx(1e-3 * (0.05 + 0.95 * 0.5))
    assert learning_rate_at(cfg, 8) == pytest.approx(5e-5)
    assert learning_rate_at(_config(dataset, tmp_path), 15) == 1e-3  # constant, the authors' schedule
    result = train(cfg)
    lrs = [float(r["lr"]) for r in result.history if r.get("lr") not in ("", None)]
    assert lrs == sorted(lrs, reverse=True) and lrs[-1] < 0.2 * 1e-3, lrs
    with pytest.raises(ValueError, match="lr_schedule"):
        _config(dataset, tmp_path, lr_schedule="step")


def test_an_unreadable_validation_image_is_left_out_of_the_validation_loss_and_logged(dataset, tmp_path):
    """The saved validation loss and residual covariance are those of the validation set without
    the corrupt sample (its neighbour is not counted twice), and train.log names it."""
    import functools
    import shutil

    from estimator.evaluation.evaluate import predict_samples
    from estimator.evaluation.metrics import evaluate_arrays, residual_covariance
    from estimator.model.preprocess import preprocess
    from estimator.training.validation_split import split_for_training

    copy = tmp_path / "data"
    shutil.copytree(dataset / "train", copy / "train")
    cfg = _config(copy, tmp_path / "run", iterations=4, val_every=4, log_every=4)
    _, val_samples, _ = split_for_training(cfg)
    bad = val_samples[2].image_path
    bad.write_bytes(b"not a jpeg")
    res = train(cfg)
    model, meta = load_checkpoint(res.last_path)
    kept = [s for s in val_samples if s.image_path != bad]
    pred, true, used = predict_samples(model, kept, transform=functools.partial(preprocess, cfg=meta.preprocess))
    assert len(used) == len(val_samples) - 1
    m = evaluate_arrays(pred, true)
    assert meta.val_loss == pytest.approx(m["f_mse"] + res.loss_weight_c * m["t_mse"], rel=1e-5)
    np.testing.assert_allclose(meta.residual_cov, residual_covariance(pred, true), rtol=1e-4, atol=1e-9)
    log = (tmp_path / "run" / "train.log").read_text()
    assert (f"validation at iteration 4: 1 unreadable validation sample(s) left out: {bad} (image unreadable)"
            in log)


def test_python_dash_m_answers_in_one_line_as_the_console_script_does(tmp_path):
    """``python -m estimator.cli.train`` (docs/training.md's command) from another folder: the
    answer to a mistake is the one line, without runpy's "found in sys.modules" warning before it."""
    import os
    import subprocess
    import sys

    repo = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(repo) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, "-m", "estimator.cli.train", "--config", "vfts_tendon", "--set",
                           "data_roots=[nowhere]"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert proc.stderr == "vfts-train: dataset root nowhere does not exist\n"
