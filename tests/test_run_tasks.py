"""The scripted task runs: a valid log, the summary, determinism, argument errors."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import pytest

from skills.trials import TASKS, TrialSettings, format_summary, run_trial, summarize

ROOT = Path(__file__).resolve().parents[1]


def _run(argv: list[str], monkeypatch) -> None:
    monkeypatch.setattr(sys, "argv", ["run_tasks.py", *argv])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(ROOT / "examples" / "run_tasks.py"), run_name="__main__")
    assert done.value.code == 0


def test_two_trials_per_task_write_a_valid_log(tmp_path, monkeypatch, capsys) -> None:
    log = tmp_path / "runs" / "tasks.jsonl"
    _run(["--trials", "2", "--log", str(log)], monkeypatch)
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert [(r["task"], r["trial"]) for r in lines] == [(t, i) for t in TASKS for i in range(2)]
    for r in lines:
        assert set(r) >= {"task", "trial", "seed", "noise_scale", "scene", "result"}
        assert isinstance(r["result"]["success"], bool) and r["result"]["reason"]
    out = capsys.readouterr().out
    assert "Grasp Blanket" in out and "Clean Thigh" in out and "trials at noise scale 1" in out
    # a second run appends: nothing recorded before is lost
    _run(["--trials", "1", "--tasks", "grasp", "--log", str(log)], monkeypatch)
    assert len(log.read_text().splitlines()) == len(lines) + 1


def test_same_seed_same_trial_and_scenes_are_randomized() -> None:
    a = run_trial("grasp", 3, TrialSettings(seed=5))
    b = run_trial("grasp", 3, TrialSettings(seed=5))
    assert a == b
    c = run_trial("grasp", 4, TrialSettings(seed=5))
    assert c["scene"]["bed_height"] != a["scene"]["bed_height"]


def test_summary_counts_and_formats() -> None:
    recs = [
        {"task": "grasp", "result": {"success": True, "metrics": {}}},
        {"task": "grasp", "result": {"success": False, "metrics": {}}},
        {"task": "forearm", "result": {"success": True, "metrics": {"cleaned_fraction": 0.9}}},
        {"task": "forearm", "result": {"success": True, "metrics": {"cleaned_fraction": 0.7}}},
    ]
    s = summarize(recs)
    assert s["grasp"]["successes"] == 1 and s["grasp"]["trials"] == 2
    assert s["forearm"]["mean_cleaned"] == pytest.approx(0.8)
    text = format_summary(s)
    assert "1/2" in text and "80.0 %" in text


def test_bad_arguments_are_refused(monkeypatch, capsys) -> None:
    monkeypatch.setattr(sys, "argv", ["run_tasks.py", "--tasks", "grasp,juggle"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(ROOT / "examples" / "run_tasks.py"), run_name="__main__")
    assert done.value.code == 2
    assert "unknown task(s) juggle" in capsys.readouterr().err


def test_vfts_estimator_option(tmp_path, monkeypatch, capsys) -> None:
    import torch

    from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, save_checkpoint
    from estimator.checkpoint import library_version
    from estimator.live import VisualWrenchSensor
    from robot_io import MockStretch

    monkeypatch.setattr(sys, "argv", ["run_tasks.py", "--estimator", "vfts"])
    with pytest.raises(SystemExit):
        runpy.run_path(str(ROOT / "examples" / "run_tasks.py"), run_name="__main__")
    assert "--estimator vfts needs --checkpoint" in capsys.readouterr().err
    torch.manual_seed(0)
    ckpt = tmp_path / "net.pt"
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=None, library_version=library_version())
    save_checkpoint(ckpt, VFTSNet().eval(), meta)
    ns = runpy.run_path(str(ROOT / "examples" / "run_tasks.py"))
    args = ns["parse_args"](["--estimator", "vfts", "--checkpoint", str(ckpt)])
    factory = ns["_sensor_factory"](args)
    robot = MockStretch(seed=0)
    sensor = factory(robot)
    assert isinstance(sensor, VisualWrenchSensor)
    robot.sleep(0.1)
    est = sensor.read()  # VFTS-Net on the simulated camera's newest frame
    assert est is not None and est.t == robot.get_frame().t and sensor.frames_processed == 1
    assert ns["_sensor_factory"](ns["parse_args"]([])) is None  # the simulated sensor by default
