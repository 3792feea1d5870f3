"""The bad inputs of docs/errors.md, each answered as that table says: nothing a user gave is lost,
nothing hangs, nothing absurd runs, no traceback. (The closed driver and the zero poll are in
tests/test_conformance.py, with the suite that checks them for every driver.)"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

from skills.cli import tasks as run_tasks  # noqa: E402

from estimator.data.layout import write_sample  # noqa: E402
from robot_io.util.config import YAML_MAX_DEPTH, YAML_MAX_NODES, ConfigError, read_yaml  # noqa: E402

#: A few lines standing for 10**9 values once the aliases are expanded.
ALIAS_BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(8))


def _one_line_exit_2(fn, capsys, *argv) -> str:
    """Run a ``main`` (returns or exits 2); its stderr, checked to be one line."""
    try:
        code = fn(list(argv))
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def _run_tasks(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit) as done:
        run_tasks.main(list(argv))
    err = capsys.readouterr().err
    assert done.value.code == 2 and err.count("\n") == 1, err
    return err


# ------------------------------------------------------------------------- data lost (the logs)
def test_a_file_that_is_no_trial_log_is_refused_and_left_as_it_is(tmp_path, capsys) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_bytes(b"bed height 0.55 m, blanket 40 cm from the edge")  # no newline at the end
    other = tmp_path / "other.jsonl"
    other.write_bytes(b'{"epoch": 1, "loss": 0.3}\n{"epoch": 2, "loss": 0.2}')
    for path, extra in ((notes, []), (notes, ["--resume"]), (other, ["--resume"]), (other, [])):
        before = path.read_bytes()
        err = _run_tasks(capsys, "--tasks", "grasp", "--trials", "1", "--log", str(path), *extra)
        assert f"--log: {path} is not a trial log (line 1 is not a trial record" in err
        assert path.read_bytes() == before


def test_a_partial_tail_is_cut_only_in_a_file_of_trial_records(tmp_path) -> None:
    from skills.harness.trial_log import NotATrialLog, repair_tail
    from skills.harness.trials import run_trial

    record = json.dumps(run_trial("grasp", 0)) + "\n"
    log = tmp_path / "tasks.jsonl"
    log.write_text(record + "my own note\n" + record[:30])  # a foreign line, then a partial record
    before = log.read_bytes()
    with pytest.raises(NotATrialLog, match=r"line 3\) is unterminated but line 2 is not a trial record"):
        repair_tail(log)
    assert log.read_bytes() == before
    log.write_text(record + "a note without a newline")  # a tail that no record write leaves
    with pytest.raises(NotATrialLog, match="does not begin as a trial record"):
        repair_tail(log)
    log.write_text(record + record[:30])  # what a kill during a write leaves: cut
    assert "cut off a partial last line" in repair_tail(log)
    assert log.read_text() == record
    log.write_text(record[:12])  # killed during the first write: a prefix of a record, cut
    assert "cut off" in repair_tail(log) and log.read_bytes() == b""


def test_vfts_export_refuses_to_write_over_its_checkpoint_or_a_file_it_did_not_write(tmp_path, capsys) -> None:
    from estimator.cli.export import main as export_main

    ckpt = tmp_path / "model.pt"
    ckpt.write_bytes(b"PK\x03\x04 a torch checkpoint")
    err = _one_line_exit_2(export_main, capsys, str(ckpt), str(tmp_path / "." / "model.pt"))
    assert "is the checkpoint it reads; give another output path" in err
    notes = tmp_path / "notes.onnx"
    notes.write_text("not a model")
    err = _one_line_exit_2(export_main, capsys, str(ckpt), str(notes))
    assert f"ONNX output {notes} exists and is not an ONNX model; give another path, or --overwrite" in err
    assert ckpt.read_bytes() == b"PK\x03\x04 a torch checkpoint" and notes.read_text() == "not a model"


def test_looks_like_onnx_tells_a_model_from_other_files(tmp_path) -> None:
    from estimator.deployment.export import looks_like_onnx

    (tmp_path / "m.onnx").write_bytes(b"\x08\x08\x12\x07pytorch")  # ir_version 8, then producer_name
    (tmp_path / "t.pt").write_bytes(b"PK\x03\x04")
    assert looks_like_onnx(tmp_path / "m.onnx") and not looks_like_onnx(tmp_path / "t.pt")
    assert not looks_like_onnx(tmp_path / "missing.onnx")


def _dataset(root: Path, n: int = 4, sessions: tuple[str, ...] = ("test/s0",)) -> list[tuple[Path, Path]]:
    """A tiny dataset in the authors' layout: (image, F/T file) of each sample."""
    rng = np.random.default_rng(0)
    out = []
    for session in sessions:
        for k in range(n):
            w = rng.uniform(-2, 2, 6)
            t = 1663012345.0 + k / 10
            image = np.full((480, 640, 3), 60 + 20 * k, np.uint8)
            img, ft, _ = write_sample(root / session, t, image, t + 0.005, w)
            out.append((img, ft))
    return out


def test_vfts_train_refuses_an_earlier_runs_output_dir_without_overwrite(tmp_path, capsys) -> None:
    from estimator.training.config import TrainConfig
    from estimator.cli.train import main as train_main
    from estimator.training.trainer import check_inputs

    _dataset(tmp_path / "data", sessions=("train/s0", "train/s1", "val/s0"))
    run = tmp_path / "run"
    run.mkdir()
    (run / "best.pt").write_bytes(b"an earlier run's weights")
    (run / "metrics.csv").write_text("step,loss\n")
    err = _one_line_exit_2(train_main, capsys, "--config", "vfts_synthetic", "--set", f"data_roots=[{tmp_path / 'data'}]",
                           "--set", f"output_dir={run}")
    assert f"output_dir {run} already holds best.pt, metrics.csv of an earlier run" in err and "--overwrite" in err
    assert (run / "best.pt").read_bytes() == b"an earlier run's weights"
    cfg = TrainConfig(data_roots=[str(tmp_path / "data")], output_dir=str(run))
    check_inputs(cfg, overwrite=True)  # asked for: accepted
    fresh = TrainConfig(data_roots=[str(tmp_path / "data")], output_dir=str(tmp_path / "fresh"))
    check_inputs(fresh)


# ------------------------------------------------------------------------------ hangs (configs)
def test_a_yaml_alias_bomb_is_refused_at_once_by_every_config_loader(tmp_path, capsys) -> None:
    from estimator.training.config import load_config
    from robot_io.sim.scene import SceneConfig
    from skills.harness.trials import TrialsConfig

    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(ALIAS_BOMB)
    started = time.perf_counter()
    expected = f"refused, more than {YAML_MAX_NODES} values once its aliases are expanded"
    for load in (read_yaml, TrialsConfig.from_yaml, SceneConfig.from_yaml, load_config):
        with pytest.raises(ConfigError, match=expected) as info:
            load(bomb)
        assert str(bomb) in str(info.value) and len(str(info.value)) < 300
    err = _run_tasks(capsys, "--config", str(bomb))
    assert expected in err and str(bomb) in err
    from estimator.cli.train import main as train_main

    assert expected in _one_line_exit_2(train_main, capsys, "--config", str(bomb))
    assert time.perf_counter() - started < 5.0


def test_deep_or_self_referring_yaml_is_one_line_naming_the_file(tmp_path) -> None:
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "[" * 20000 + "]" * 20000 + "\n")
    with pytest.raises(ConfigError, match=rf"deep.yaml': refused, nested more than {YAML_MAX_DEPTH} levels deep"):
        read_yaml(deep)
    loop = tmp_path / "loop.yaml"
    loop.write_text("a: &a [1, *a]\n")
    with pytest.raises(ConfigError, match="loop.yaml': refused, an alias refers to a node it is inside"):
        read_yaml(loop)
    shared = tmp_path / "shared.yaml"  # aliases within the budget still work
    shared.write_text("base: &b {x: 1e-4}\nother: *b\n")
    assert read_yaml(shared) == {"base": {"x": 1e-4}, "other": {"x": 1e-4}}


def test_a_long_value_is_shortened_in_the_message(tmp_path) -> None:
    from skills.harness.trials import TrialsConfig

    big = tmp_path / "big.yaml"
    big.write_text("seed: [" + ", ".join(["1"] * 50000) + "]\n")
    with pytest.raises(ConfigError, match=r"TrialsConfig.seed: expected an int, got \[1, 1, .*\(a list of 50000 items\)"
                       ) as info:
        TrialsConfig.from_yaml(big)
    assert len(str(info.value)) < 300


def test_a_folder_given_as_a_config_is_named_as_a_folder(tmp_path, capsys) -> None:
    from estimator.cli.train import main as train_main

    assert "is a folder, not a file" in _one_line_exit_2(train_main, capsys, "--config", str(tmp_path))
    assert f"{tmp_path}' is not a file" in _run_tasks(capsys, "--config", str(tmp_path))


# ------------------------------------------------------------------------- silently accepted
@pytest.mark.parametrize("argv, message", [
    (["--noise-scale", "1e308"], "--noise-scale must be in [0, 100] (times the paper's error), got 1e+308"),
    (["--latency-frames", "100000"], "--latency-frames must be in [0, 30] (camera frames at 30 Hz), got 100000"),
    (["--tasks", "grasp", "--tasks", "cover"], "--tasks given twice (grasp, then cover): only the last would be used"),
    (["--trials", "2", "--trials=3"], "--trials given twice (2, then 3)"),
    (["--checkpoint", "pyproject.toml"], "--checkpoint is read only by --estimator vfts"),
    (["--backend", "onnx", "--onnx", "pyproject.toml"], "--backend onnx is read only by --estimator vfts"),
])
def test_run_tasks_refuses_what_it_cannot_meaningfully_run(argv, message, capsys, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    assert message in _run_tasks(capsys, *argv)


def test_the_latency_the_skills_are_being_made_to_work_at_is_accepted() -> None:
    from skills.harness.trials import MAX_LATENCY_FRAMES, TrialsConfig, TrialSettings

    assert MAX_LATENCY_FRAMES >= 12
    for frames in (4, 8, 12, MAX_LATENCY_FRAMES):
        assert TrialSettings(latency_frames=frames).sensor().latency_frames == frames
        TrialsConfig(latency_frames=frames).check_run()
    with pytest.raises(ValueError, match="TrialSettings.noise_scale must be in"):
        TrialSettings(noise_scale=1e308)


def test_an_identical_repeat_loses_nothing_and_is_accepted() -> None:
    args = run_tasks.parse_args(["--tasks", "grasp", "--tasks", "grasp", "--trials", "1"])
    assert args.tasks == ["grasp"] and args.trials == 1


def test_a_dataset_root_given_twice_is_refused(tmp_path, capsys) -> None:
    from estimator.cli.evaluate import main as eval_main
    from estimator.data.index import scan_dataset

    _dataset(tmp_path / "d")
    (tmp_path / "link").symlink_to(tmp_path / "d")
    assert len(scan_dataset([tmp_path / "d"], "test").samples) == 4
    for other in (tmp_path / "d", tmp_path / "link", tmp_path / "d" / ".." / "d"):
        with pytest.raises(ValueError, match=r"dataset root .* is given twice.*its samples would count twice"):
            scan_dataset([tmp_path / "d", other], "test")
    ckpt = tmp_path / "net.pt"
    ckpt.write_bytes(b"x")
    err = _one_line_exit_2(eval_main, capsys, "--checkpoint", str(ckpt), "--data", str(tmp_path / "d"),
                           "--data", str(tmp_path / "d"), "--out", str(tmp_path / "e"))
    assert "is given twice" in err or "not a readable checkpoint" in err  # whichever is read first: one line


# ------------------------------------------------------------------------ dataset oddities
def test_a_bad_ft_file_is_named_with_its_reason_and_a_huge_frame_is_reported(tmp_path) -> None:
    import torch

    from estimator.model.checkpoint import CheckpointMeta, library_version, save_checkpoint
    from estimator.evaluation.evaluate import evaluate_checkpoint
    from estimator.model.net import VFTSNet
    from estimator.model.preprocess import PreprocessConfig

    samples = _dataset(tmp_path / "d", n=5)
    np.save(samples[1][1], np.zeros(3))  # wrong shape
    np.save(samples[2][1], np.array([0, 0, np.nan, 0, 0, 0.0]))  # NaN
    cv2.imwrite(str(samples[3][0]), np.full((2000, 2000, 3), 90, np.uint8))  # far from 640x480
    torch.manual_seed(0)
    ckpt = tmp_path / "net.pt"
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=[0.0] * 6, residual_cov=None, library_version=library_version())
    save_checkpoint(ckpt, VFTSNet().eval(), meta)
    result = evaluate_checkpoint(ckpt, tmp_path / "d", "test", tmp_path / "eval", figures=False)
    assert len(result.true) == 3 and result.left_out == [str(samples[1][0]), str(samples[2][0])]
    shape, nan = (result.left_out_reasons[str(samples[k][0])] for k in (1, 2))
    assert shape.startswith(f"{samples[1][1]} (") and "must have shape (6,)" in shape and "got shape (3,)" in shape
    assert nan.startswith(f"{samples[2][1]} (") and "non-finite values in Fz" in nan
    assert result.odd_frames == [f"{samples[3][0]}: 2000x2000"]
    report = (tmp_path / "eval" / "report.md").read_text()
    assert f"- {samples[1][0]}: {shape}" in report
    assert "far from the camera's 480x640 (H x W) frame size (1 sample(s))" in report
    assert f"- {samples[3][0]}: 2000x2000" in report


# ----------------------------------------------------------------- tracebacks (the scripts)
SCRIPTS = sorted(p for d in ("examples", "benchmarks") for p in (ROOT / d).glob("*.py") if not p.name.startswith("_"))


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_script_answers_an_unknown_option_in_one_line_with_status_2(script, capsys, monkeypatch) -> None:
    from robot_io.util.cli import run_script

    spec = importlib.util.spec_from_file_location(f"_script_{script.stem}", script)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # a dataclass looks its module up there
    spec.loader.exec_module(module)
    monkeypatch.setattr(sys, "argv", [str(script), "--no-such-option"])
    with pytest.raises(SystemExit) as done:
        run_script(script.stem, module.main)
    err = capsys.readouterr().err
    assert done.value.code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"{script.stem}: ")  # the unknown option, or a required one it lacks
    assert f'raise SystemExit(run_script("{script.stem}", main))' in script.read_text()


@pytest.mark.parametrize("argv, message", [
    (["examples/lower_onto_bed.py", "--threshold", "1e6"], "lower_onto_bed: StopCondition.force_threshold = 1e+06 N"),
    (["examples/lower_onto_bed.py", "--noise-scale", "1e308"], "lower_onto_bed: argument --noise-scale: must be in"),
    (["-m", "skills.cli.robustness", "--trials", "0"], "vfts-robustness: argument --trials: must be at least 1, got 0"),
    (["examples/trace_trial.py", "--checkpoint", "pyproject.toml"], "trace_trial: checkpoint 'pyproject.toml' is not"),
])
def test_the_examples_that_gave_tracebacks_answer_in_one_line(argv, message) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, *argv], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == "", done.stderr
    assert done.stderr.startswith(message) and done.stderr.count("\n") == 1, done.stderr


def test_vfts_record_answers_ctrl_c_during_start_up_in_one_line(tmp_path, capsys, monkeypatch) -> None:
    import estimator.cli.record as record_cli

    def interrupted(args):  # Ctrl-C while the robot opens
        raise KeyboardInterrupt

    monkeypatch.setattr(record_cli, "_open", interrupted)
    assert record_cli.main(["--root", str(tmp_path / "rec")]) == 130
    assert capsys.readouterr().err == "vfts-record: interrupted during start-up; nothing was recorded\n"
