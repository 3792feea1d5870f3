"""The scripted task runs: a valid log, the summary, determinism, argument errors, kills and --resume."""

from __future__ import annotations

import json
import re
import runpy
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from controllers import SafetyConfig
from skills.harness.trials import TASKS, TrialSettings, format_summary, run_trial, summarize
from skills.cli.tasks_log import run_fields
from skills.cli.tasks_options import logged_config, parse_args
from skills.cli.tasks_report import ran_on, vfts_line
from skills.cli.tasks_sim import prepare_vfts, sensor_factory

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ["-m", "skills.cli.tasks"]
#: Grasp trials of the kill tests: about 0.13 s each, so a run lasts a few seconds to kill it in.
KILL_TRIALS = 20
KILL_ARGS = ["--tasks", "grasp", "--trials", str(KILL_TRIALS), "--seed", "3"]


def _run(argv: list[str], monkeypatch) -> None:
    monkeypatch.setattr(sys, "argv", ["vfts-tasks", *argv])
    with pytest.raises(SystemExit) as done:
        runpy.run_module("skills.cli.tasks", run_name="__main__", alter_sys=True)
    assert done.value.code == 0


def test_two_trials_per_task_write_a_valid_log(tmp_path, monkeypatch, capsys) -> None:
    log = tmp_path / "runs" / "tasks.jsonl"
    _run(["--trials", "2", "--log", str(log)], monkeypatch)
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert [(r["task"], r["trial"]) for r in lines] == [(t, i) for t in TASKS for i in range(2)]
    for r in lines:
        assert set(r) >= {"task", "trial", "seed", "noise_scale", "scene", "result", "judged"}
        assert isinstance(r["result"]["success"], bool) and r["result"]["reason"]
        assert isinstance(r["judged"]["success"], bool) and r["judged"]["reason"]
        assert r["judged"]["metrics"]["peak_true_force_n"] < 25.0
    # seed 0 at the paper's error: every one of these trials succeeds, in the world and in the
    # skill's own verdict (a run whose trials all failed must not pass this test)
    assert all(r["judged"]["success"] and r["result"]["success"] for r in lines), \
        [(r["task"], r["result"]["reason"], r["judged"]["reason"]) for r in lines]
    out = capsys.readouterr().out
    assert "Grasp Blanket" in out and "Clean Thigh" in out and "trials at noise scale 1" in out
    assert out.count("|      2/2       |") == len(TASKS) and "False success" in out
    # the noise the skills' tares measured: every trial's, and its range in the output
    noise = [r["result"]["metrics"]["noise_at_rest_n"] for r in lines]
    assert all(1.5 < n < 4.0 for n in noise), noise  # the paper's error reads about 3 N at rest
    assert f"force noise at rest, as the skills' tares measured it: {min(noise):.2f}-{max(noise):.2f} N" in out
    # a second run appends: nothing recorded before is lost
    _run(["--trials", "1", "--tasks", "grasp", "--log", str(log)], monkeypatch)
    assert len(log.read_text().splitlines()) == len(lines) + 1


def test_same_seed_same_trial_and_scenes_are_randomized() -> None:
    a = run_trial("grasp", 3, TrialSettings(seed=5))
    b = run_trial("grasp", 3, TrialSettings(seed=5))
    assert a == b
    c = run_trial("grasp", 4, TrialSettings(seed=5))
    assert c["scene"]["bed_height"] != a["scene"]["bed_height"]


def test_a_trial_on_another_sensor_logs_no_noise_scale() -> None:
    """The noise scale is the simulated sensor's; a trial run on a sensor the caller builds (as
    VFTS-Net is) logs it as null rather than a scale that did not apply."""
    own = run_trial("grasp", 0, TrialSettings(seed=2, noise_scale=1.5))
    other = run_trial("grasp", 0, TrialSettings(seed=2, noise_scale=1.5), sensor=lambda robot: robot.wrench_sensor)
    assert own["noise_scale"] == 1.5 and other["noise_scale"] is None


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


def test_summary_counts_the_skills_wrong_verdicts() -> None:
    """The judge's verdict is the success; the skill's own verdict beside it gives the false
    successes (said done, was not) and false failures (said failed, was done)."""
    def rec(task, own, true, cleaned=None):  # type: ignore[no-untyped-def]
        judged = {"success": true, "reason": "done" if true else "not_clean", "metrics": {}}
        if cleaned is not None:
            judged["metrics"]["cleaned_fraction"] = cleaned
        return {"task": task, "result": {"success": own, "metrics": {}}, "judged": judged}

    s = summarize([rec("thigh", True, True, 0.9), rec("thigh", True, False, 0.5), rec("thigh", False, True, 0.85),
                   rec("thigh", False, False, 0.1), rec("grasp", True, False)])
    t = s["thigh"]
    assert (t["trials"], t["successes"], t["own_successes"], t["false_successes"], t["false_failures"]) == (4, 2, 2, 1, 1)
    assert t["mean_cleaned"] == pytest.approx(0.5875)  # the judge's cleaned fractions
    assert s["grasp"]["false_successes"] == 1 and s["grasp"]["successes"] == 0
    row = next(line for line in format_summary(s).splitlines() if line.startswith("Clean Thigh"))
    assert row.split("|")[1].strip() == "2/4" and [c.strip() for c in row.split("|")[3:]] == ["1", "1"]


def test_bad_arguments_are_refused(monkeypatch, capsys) -> None:
    monkeypatch.setattr(sys, "argv", ["vfts-tasks", "--tasks", "grasp,juggle"])
    with pytest.raises(SystemExit) as done:
        runpy.run_module("skills.cli.tasks", run_name="__main__", alter_sys=True)
    assert done.value.code == 2
    assert "unknown task(s) juggle" in capsys.readouterr().err


def _one_line_error(capsys) -> str:
    """The stderr of a refused run: exactly one line, ``vfts-tasks: ...``, no traceback."""
    err = capsys.readouterr().err
    assert err.startswith("vfts-tasks: ") and err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err and "usage:" not in err
    return err


def _refused(argv, capsys) -> str:
    with pytest.raises(SystemExit) as done:
        parse_args(argv)
    assert done.value.code == 2
    return _one_line_error(capsys)


# the config's own checks (skills.harness.trials.TrialsConfig), its fields named as the options
@pytest.mark.parametrize("argv, message", [
    (["--tasks", ""], "--tasks is empty; choose from grasp, cover, forearm, thigh"),
    (["--tasks", ","], "--tasks is empty"),
    (["--tasks", "grasp,juggle"], "--tasks: unknown task(s) juggle; choose from"),
    (["--tasks", "grasp,cover,grasp"], "--tasks names grasp more than once; give each task once"),
    (["--trials", "0"], "--trials must be at least 1, got 0"),
    (["--noise-scale", "nan"], "--noise-scale: expected a finite float, got nan"),
    (["--noise-scale", "inf"], "--noise-scale: expected a finite float, got inf"),
    (["--noise-scale", "-1"], "--noise-scale must be >= 0, got -1.0"),
    (["--seed", "-3"], "--seed must be >= 0, got -3"),
    (["--latency-frames", "-1"], "--latency-frames must be >= 0, got -1"),
    (["--estimator", "vfts", "--checkpoint", "net.pt", "--latency-frames", "0"],
     "--latency-frames must be >= 1 with --estimator vfts (an estimate follows its frame), got 0"),
    (["--backend", "onnx"], "--backend onnx needs --onnx (a model written by vfts-export)"),
    (["--onnx", "model.onnx"], "--onnx is read only by --backend onnx; add --backend onnx (or drop --onnx)"),
    (["--estimator", "vfts"], "--estimator vfts needs --checkpoint (a VFTS-Net checkpoint file)"),
    # the files the options name, and argparse's own mistakes
    (["--backend", "onnx", "--onnx", "no/such/model.onnx"], "ONNX model not found: no/such/model.onnx"),
    (["--estimator", "vfts", "--checkpoint", "no/such/net.pt"], "checkpoint not found: no/such/net.pt"),
    (["--seed", "abc"], "argument --seed: invalid int value: 'abc'"),
    (["--estimator", "onnx"], "argument --estimator: invalid choice: 'onnx'"),
])
def test_each_argument_mistake_is_one_line_and_exit_status_2(argv, message, capsys) -> None:
    assert message in _refused(argv, capsys)


def test_a_mistake_from_the_command_line_is_one_line_and_exit_status_2(tmp_path) -> None:
    """As a user runs it: no usage block, no traceback, status 2, nothing logged."""
    done = subprocess.run([sys.executable, *SCRIPT, "--tasks", "grasp,grasp", "--log", str(tmp_path / "x.jsonl")],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == "vfts-tasks: --tasks names grasp more than once; give each task once\n"
    assert not (tmp_path / "x.jsonl").exists()


def test_a_log_path_that_cannot_be_created_is_one_line(tmp_path, capsys) -> None:
    (tmp_path / "a_file").write_text("x")
    err = _refused(["--log", str(tmp_path / "a_file" / "tasks.jsonl")], capsys)
    assert f"--log folder {tmp_path / 'a_file'} is a file, not a folder" in err
    err = _refused(["--log", str(tmp_path)], capsys)
    assert f"--log {tmp_path} is a folder, not a file" in err


def test_a_log_in_an_unwritable_folder_or_an_unwritable_log_is_one_line(tmp_path, monkeypatch, capsys) -> None:
    # os.access is asked (as root a chmod would not stop the writes): the folder, then the file, refuse
    folder = tmp_path / "ro"
    folder.mkdir()
    (folder / "old.jsonl").write_text("")
    monkeypatch.setattr("os.access", lambda path, mode: Path(path) != folder)
    assert f"--log folder {folder} is not writable" in _refused(["--log", str(folder / "tasks.jsonl")], capsys)
    monkeypatch.setattr("os.access", lambda path, mode: Path(path) != folder / "old.jsonl")
    assert f"--log {folder / 'old.jsonl'} is not writable" in _refused(["--log", str(folder / "old.jsonl")], capsys)


def test_a_task_named_twice_is_refused_not_run_once(capsys) -> None:
    assert "--tasks names grasp more than once" in _refused(["--tasks", "grasp,grasp, cover"], capsys)
    assert parse_args(["--tasks", " grasp, cover"]).tasks == ["grasp", "cover"]


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory) -> Path:
    """An untrained VFTS-Net checkpoint of the tendon gripper."""
    import torch

    from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, save_checkpoint
    from estimator.model.checkpoint import library_version

    torch.manual_seed(0)
    ckpt = tmp_path_factory.mktemp("ckpt") / "net.pt"
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=None, library_version=library_version())
    save_checkpoint(ckpt, VFTSNet().eval(), meta)
    return ckpt


@pytest.mark.parametrize("extra, message", [
    ([], "--checkpoint: checkpoint '{bad}' is not a readable checkpoint"),
    (["--backend", "onnx", "--onnx", "{bad}"], "--onnx: {bad} is not a readable ONNX model"),
    (["--gripper", "pneumatic"], "--gripper pneumatic but {ckpt} was trained on the tendon gripper; drop --gripper"),
])
def test_a_checkpoint_or_model_that_cannot_be_used_is_one_line_before_any_trial(extra, message, tiny_checkpoint,
                                                                                tmp_path, capsys) -> None:
    pytest.importorskip("onnxruntime")
    bad = tmp_path / "garbage.bin"
    bad.write_bytes(b"not a model")
    ckpt = bad if not extra else tiny_checkpoint
    extra = [a.format(bad=bad) for a in extra]
    args = parse_args(["--estimator", "vfts", "--checkpoint", str(ckpt), "--latency-frames", "1",
                       "--log", str(tmp_path / "x.jsonl"), *extra])
    with pytest.raises(SystemExit) as done:
        prepare_vfts(args)
    assert done.value.code == 2
    assert message.format(bad=bad, ckpt=ckpt) in _one_line_error(capsys)


def test_a_vfts_run_logs_and_prints_no_noise_scale_but_its_latency(tiny_checkpoint, tmp_path) -> None:
    """VFTS-Net's error is its own: its config logs the noise scale null (as the record does) and
    reads back as a run of the same settings; the latency it prints and logs is its own."""
    from skills.harness.trials import TrialsConfig

    args = parse_args(["--estimator", "vfts", "--checkpoint", str(tiny_checkpoint), "--latency-frames", "3"])
    logged = logged_config(args)
    assert logged["noise_scale"] is None and run_fields(args)["noise_scale"] is None
    assert logged["latency_frames"] == 3 and "log" not in logged
    again = tmp_path / "again.yaml"
    again.write_text(yaml.safe_dump(logged))
    assert TrialsConfig.from_yaml(again).noise_scale is None
    back = parse_args(["--config", str(again)])  # the logged config repeats the run
    assert logged_config(back) == logged and back.noise_scale == 1.0
    assert ran_on(args) == "on VFTS-Net (3 camera frame(s) latency)"
    assert "noise" not in vfts_line(args)
    assert "latency as --latency-frames gives it, estimates delivered 3 camera frame(s) (100 ms)" in vfts_line(args)
    args.inference_ms = 40.0
    assert "measured 40.0 ms per frame, estimates delivered 3" in vfts_line(args)
    # the simulated sensor's run logs and prints its noise scale
    sim = parse_args(["--noise-scale", "2"])
    assert logged_config(sim)["noise_scale"] == 2.0 and ran_on(sim) == "at noise scale 2"


def test_vfts_estimator_option(tmp_path, monkeypatch, capsys) -> None:
    import torch

    from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, save_checkpoint
    from estimator.model.checkpoint import library_version
    from estimator.deployment.live import VisualWrenchSensor
    from robot_io.sim import MockStretch

    monkeypatch.setattr(sys, "argv", ["vfts-tasks", "--estimator", "vfts"])
    with pytest.raises(SystemExit):
        runpy.run_module("skills.cli.tasks", run_name="__main__", alter_sys=True)
    assert "--estimator vfts needs --checkpoint" in capsys.readouterr().err
    torch.manual_seed(0)
    ckpt = tmp_path / "net.pt"
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=None, library_version=library_version())
    save_checkpoint(ckpt, VFTSNet().eval(), meta)
    args = parse_args(["--estimator", "vfts", "--checkpoint", str(ckpt)])
    factory = sensor_factory(args)
    robot = MockStretch(seed=0)
    sensor = factory(robot)
    assert isinstance(sensor, VisualWrenchSensor)
    # the latency is the measured inference time in whole camera frames, at least one
    assert args.latency_frames >= 1 and args.inference_ms > 0 and args.gripper == "tendon"
    assert sensor.config.delivery_delay == pytest.approx(args.latency_frames / 30)
    robot.sleep(0.1)
    frame_t = robot.get_frame().t
    assert sensor.read() is None  # computed, but not delivered before its latency has passed
    assert sensor.frames_processed == 1
    robot.sleep(args.latency_frames / 30 - (robot.now() - frame_t) - 0.015)  # the clock moves in 10 ms steps
    assert sensor.read() is None  # still early
    robot.sleep(0.02)
    est = sensor.read()  # VFTS-Net on the frame captured a latency ago
    assert est is not None and est.t == frame_t and args.latency_frames / 30 <= est.age <= args.latency_frames / 30 + 0.021
    fixed = parse_args(["--estimator", "vfts", "--checkpoint", str(ckpt), "--latency-frames", "3"])
    assert sensor_factory(fixed)(robot).config.delivery_delay == pytest.approx(0.1)
    assert fixed.inference_ms is None  # nothing measured when the latency is given
    assert sensor_factory(parse_args([])) is None  # the simulated sensor by default
    # the simulated sensor's noise scale does not apply to VFTS-Net: logged as null, refused alone
    fields = run_fields(fixed)
    assert fields["noise_scale"] is None and fields["latency_frames"] == 3 and fields["estimator"] == "vfts"
    assert run_fields(parse_args([]))["noise_scale"] == 1.0
    with pytest.raises(SystemExit):
        parse_args(["--estimator", "vfts", "--checkpoint", str(ckpt), "--noise-scale", "2"])
    assert "applies only to the simulated-sensor run beside it" in capsys.readouterr().err
    assert parse_args(["--estimator", "vfts", "--checkpoint", str(ckpt), "--noise-scale", "2",
                       "--beside-sim"]).noise_scale == 2.0


# ---------------------------------------------------------------------------- kills and --resume


def _log_lines(log: Path) -> list[dict]:
    """Every line of ``log``, each of which must be complete, valid JSON."""
    data = log.read_bytes()
    assert data.endswith(b"\n"), "the log ends in a partial line"
    return [json.loads(line) for line in data.decode().splitlines()]


def _by_trial(records: list[dict]) -> dict[tuple[str, int], dict]:
    return {(r["task"], r["trial"]): r for r in records}


def _grasp_summary(out: str) -> tuple[int, int]:
    """(successes, trials) of the summary's Grasp Blanket row."""
    row = next(line for line in out.splitlines() if line.startswith("Grasp Blanket"))
    successes, trials = re.search(r"(\d+)/(\d+)", row).groups()
    return int(successes), int(trials)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> dict[tuple[str, int], dict]:
    """The records of an uninterrupted run with the kill tests' settings (a fresh process, as theirs)."""
    log = tmp_path_factory.mktemp("whole") / "tasks.jsonl"
    done = subprocess.run([sys.executable, *SCRIPT, *KILL_ARGS, "--log", str(log)], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    return _by_trial(_log_lines(log))


def _start_and_wait(log: Path, min_lines: int = 2, timeout: float = 30.0) -> subprocess.Popen:
    """Start vfts-tasks on ``log``; return once the log has ``min_lines`` complete lines."""
    # Ctrl-C reaches the script as it would from a terminal, even when the tests themselves run in
    # the background (where SIGINT is ignored, and Python keeps an ignored SIGINT ignored)
    proc = subprocess.Popen([sys.executable, *SCRIPT, *KILL_ARGS, "--log", str(log)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + timeout
    while not (log.exists() and log.read_bytes().count(b"\n") >= min_lines):
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"vfts-tasks exited ({proc.returncode}) before it could be killed:\n{err[-2000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            proc.communicate()
            pytest.fail(f"no {min_lines} complete log lines within {timeout} s")
        time.sleep(0.01)
    return proc


def _resume_and_check(log: Path, uninterrupted: dict) -> None:
    """--resume runs only the missing trials; then the log holds each trial once, as uninterrupted."""
    before = _log_lines(log)
    assert 2 <= len(before) < KILL_TRIALS
    done = subprocess.run([sys.executable, *SCRIPT, *KILL_ARGS, "--log", str(log), "--resume"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"resumed {len(before)} trial(s) from the log; ran {KILL_TRIALS - len(before)}" in done.stdout
    successes = sum(r["result"]["success"] for r in uninterrupted.values())
    assert _grasp_summary(done.stdout) == (successes, KILL_TRIALS)  # the summary covers all requested trials
    after = _log_lines(log)
    assert after[: len(before)] == before  # nothing logged is rewritten
    keys = [(r["task"], r["trial"]) for r in after]
    assert sorted(keys) == [("grasp", i) for i in range(KILL_TRIALS)]  # every trial exactly once
    for key, rec in _by_trial(after).items():
        assert rec["result"] == uninterrupted[key]["result"], key  # deterministic, kill or not
        assert rec == uninterrupted[key], key


def test_sigkill_mid_run_keeps_finished_trials_and_resume_completes(tmp_path, uninterrupted) -> None:
    log = tmp_path / "tasks.jsonl"
    proc = _start_and_wait(log)
    proc.kill()  # SIGKILL: no cleanup at all
    proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    _resume_and_check(log, uninterrupted)


def test_sigint_exits_130_with_a_resume_hint(tmp_path, uninterrupted) -> None:
    log = tmp_path / "tasks.jsonl"
    proc = _start_and_wait(log)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert "Traceback" not in err
    logged = len(_log_lines(log))
    assert f"interrupted: {logged} trial(s) of this run logged to {log}" in err
    assert "--resume to continue" in err
    _resume_and_check(log, uninterrupted)


def test_partial_last_line_is_cut_and_the_run_continues(tmp_path, monkeypatch, capsys, uninterrupted) -> None:
    log = tmp_path / "tasks.jsonl"
    first = [json.dumps(uninterrupted[("grasp", i)]) + "\n" for i in range(2)]
    log.write_text("".join(first) + first[0][:37])  # a kill during the third write
    _run([*KILL_ARGS[:2], "--trials", "4", *KILL_ARGS[4:], "--log", str(log), "--resume"], monkeypatch)
    captured = capsys.readouterr()
    assert "cut off a partial last line (line 3, 37 bytes" in captured.err
    assert "resumed 2 trial(s) from the log; ran 2" in captured.out
    assert log.read_text().startswith("".join(first))  # complete lines untouched
    after = _log_lines(log)
    assert [(r["task"], r["trial"]) for r in after] == [("grasp", i) for i in range(4)]
    # the same trials, logged by a run of 4 instead of 20 (the config says so)
    assert all({**r, "config": None} == {**uninterrupted[(r["task"], r["trial"])], "config": None} for r in after)
    assert {r["config"]["trials"] for r in after} == {20, 4}
    # without --resume too: the tail is cut before appending, so the new line stays readable
    log.write_text(log.read_text() + "{\"task\": \"gr")
    _run([*KILL_ARGS[:2], "--trials", "1", *KILL_ARGS[4:], "--log", str(log)], monkeypatch)
    assert "cut off a partial last line (line 5" in capsys.readouterr().err
    assert len(_log_lines(log)) == 5


def test_resume_skips_corrupt_lines_other_settings_and_duplicates(tmp_path, monkeypatch, capsys, uninterrupted) -> None:
    log = tmp_path / "tasks.jsonl"
    t0, t1 = uninterrupted[("grasp", 0)], uninterrupted[("grasp", 1)]
    lines = [t0, "garbage{", {**t1, "noise_scale": 0.5}, t0, {**t1, "base_seed": 4}]
    log.write_text("".join((x if isinstance(x, str) else json.dumps(x)) + "\n" for x in lines))
    original = log.read_text()
    _run([*KILL_ARGS[:2], "--trials", "3", *KILL_ARGS[4:], "--log", str(log), "--resume"], monkeypatch)
    captured = capsys.readouterr()
    assert "line 2 is not a valid trial record" in captured.err
    assert "2 logged record(s) of the requested trials have other settings" in captured.err
    assert "resumed 1 trial(s) from the log; ran 2" in captured.out  # trial 0 counts once
    assert _grasp_summary(captured.out)[1] == 3
    assert log.read_text().startswith(original)
    new = [json.loads(x) for x in log.read_text().splitlines()[len(lines):]]
    assert [{**r, "config": None} for r in new] == [{**uninterrupted[("grasp", i)], "config": None} for i in (1, 2)]


def test_resume_without_a_log_starts_fresh(tmp_path, monkeypatch, capsys) -> None:
    log = tmp_path / "new" / "tasks.jsonl"
    _run(["--tasks", "grasp", "--trials", "1", "--log", str(log), "--resume"], monkeypatch)
    captured = capsys.readouterr()
    assert f"no log at {log} yet; starting fresh" in captured.err
    assert "resumed 0 trial(s) from the log; ran 1" in captured.out
    (rec,) = _log_lines(log)
    assert rec["base_seed"] == 0 and rec["estimator"] == "sim" and rec["checkpoint"] is None


def test_repair_tail_keeps_a_whole_record_missing_only_its_newline(tmp_path) -> None:
    from skills.harness.trial_log import repair_tail

    log = tmp_path / "tasks.jsonl"
    assert repair_tail(log) is None  # no log: nothing to do
    rec = json.dumps(run_trial("grasp", 0))
    log.write_text(rec + "\n" + rec)
    assert "added the newline" in repair_tail(log)
    assert log.read_text() == rec + "\n" + rec + "\n"
    assert repair_tail(log) is None


def test_the_gripper_picks_the_simulated_sensors_error_and_is_logged(tmp_path, monkeypatch) -> None:
    from robot_io import default_error_std

    log = tmp_path / "tasks.jsonl"
    _run(["--tasks", "grasp", "--trials", "1", "--gripper", "pneumatic", "--log", str(log)], monkeypatch)
    rec = json.loads(log.read_text().splitlines()[0])
    assert rec["gripper"] == "pneumatic"
    assert rec["sensor_error"] == pytest.approx(list(default_error_std("pneumatic")), abs=1e-6)
    assert rec["sensor_error"] != pytest.approx(list(default_error_std("tendon")), abs=1e-3)


def test_records_from_the_earlier_error_model_are_not_resumed_as_this_one(tmp_path, monkeypatch, capsys,
                                                                          uninterrupted) -> None:
    """Logs written before the error was derived from the paper's table (no ``sensor_error``)
    ran the simulated sensor with the rounded figures (0.705, 0.543, ...): another model, so
    --resume runs those trials again; a VFTS-Net record without the field still matches."""
    from skills.harness.trial_log import settings_match

    log = tmp_path / "tasks.jsonl"
    old = {k: v for k, v in uninterrupted[("grasp", 0)].items() if k not in ("sensor_error", "gripper")}
    log.write_text(json.dumps(old) + "\n")
    _run([*KILL_ARGS[:2], "--trials", "1", *KILL_ARGS[4:], "--log", str(log), "--resume"], monkeypatch)
    assert "resumed 0 trial(s) from the log; ran 1" in capsys.readouterr().out
    vfts = {**old, "estimator": "vfts", "noise_scale": None}
    assert settings_match(vfts, {"estimator": "vfts", "sensor_error": None, "gripper": "tendon"})
    assert not settings_match(old, {"estimator": "sim", "sensor_error": list(uninterrupted[("grasp", 0)]["sensor_error"])})


def test_a_trials_config_runs_and_a_logged_config_repeats_the_run(tmp_path, monkeypatch, capsys) -> None:
    import yaml

    cfg = tmp_path / "trials.yaml"
    cfg.write_text("trials: 3\ntasks: [grasp]\nseed: 4\nnoise_scale: 0.5\n")
    log = tmp_path / "a.jsonl"
    _run(["--config", str(cfg), "--trials", "1", "--log", str(log)], monkeypatch)  # the option overrides the file
    (rec,) = [json.loads(line) for line in log.read_text().splitlines()]
    assert rec["base_seed"] == 4 and rec["noise_scale"] == 0.5 and rec["config"]["trials"] == 1
    assert rec["config"]["tasks"] == ["grasp"] and "log" not in rec["config"]
    # the logged config, written back as YAML, repeats the trial exactly
    again = tmp_path / "again.yaml"
    again.write_text(yaml.safe_dump({**rec["config"], "log": str(tmp_path / "b.jsonl")}))
    _run(["--config", str(again)], monkeypatch)
    (rec2,) = [json.loads(line) for line in (tmp_path / "b.jsonl").read_text().splitlines()]
    assert rec2["result"] == rec["result"] and rec2["judged"] == rec["judged"]


@pytest.mark.parametrize("text, words", [
    ("trials: 2\ntaks: [grasp]\n", ["taks", "tasks"]),
    ("trials: two\n", ["trials", "int"]),
    ("tasks: [grasp, grasp]\n", ["grasp", "more than once"]),
    ("noise_scale: .nan\n", ["noise_scale", "finite"]),
    ("trials: [1\n", ["line", "not valid YAML"]),
    ("- 1\n", ["must hold a mapping"]),
    (None, ["TrialsConfig file not found"]),
])
def test_a_bad_trials_config_is_one_clear_error(tmp_path, monkeypatch, capsys, text, words) -> None:
    cfg = tmp_path / "trials.yaml"
    if text is not None:
        cfg.write_text(text)
    monkeypatch.setattr(sys, "argv", ["vfts-tasks", "--config", str(cfg), "--log", str(tmp_path / "x.jsonl")])
    with pytest.raises(SystemExit) as done:
        runpy.run_module("skills.cli.tasks", run_name="__main__", alter_sys=True)
    assert done.value.code == 2
    err = _one_line_error(capsys)
    assert all(w in err for w in words) and str(cfg) in err and err.count(str(cfg)) == 1, err
    assert not (tmp_path / "x.jsonl").exists()


# ----------------------------------------------------------------------------- --force-limit
@pytest.mark.parametrize("argv, message", [
    (["--force-limit", "30"], "vfts-tasks: --force-limit must be > 0 and at most the library's default, 25 N (a run "
                              "may lower the limit, not raise it), got 30\n"),
    (["--force-limit", "0"], "vfts-tasks: argument --force-limit: must be a finite number > 0, got 0\n"),
    (["--force-limit", "nan"], "vfts-tasks: argument --force-limit: must be a finite number > 0, got nan\n"),
    (["--force-limit", "4"], "vfts-tasks: --force-limit 4 N is at or below the CoverConfig.probe_pull (8 N) the cover "
                             "task's skill works at: the monitor would stop the robot before the skill could reach it\n"),
    (["--force-limit", "5", "--tasks", "forearm"], "vfts-tasks: --force-limit 5 N is at or below the contact_force (5 N) "
                                                   "the forearm task's skill works at"),
])
def test_a_force_limit_above_the_librarys_or_below_a_skills_forces_is_one_line(argv, message, capsys) -> None:
    assert _refused(argv, capsys).startswith(message)


def test_a_run_at_a_lower_force_limit_gives_it_to_every_skill_and_logs_it(tmp_path, monkeypatch) -> None:
    import functools

    import skills.harness.trials as trials

    given: list[object] = []
    real = trials.grasp_blanket

    @functools.wraps(real)  # its signature too: the skill's default threshold is read from it
    def spy(robot, *args, **kwargs):  # type: ignore[no-untyped-def]
        given.append(kwargs.get("safety"))
        return real(robot, *args, **kwargs)

    monkeypatch.setattr(trials, "grasp_blanket", spy)
    log = tmp_path / "low.jsonl"
    _run(["--tasks", "grasp", "--trials", "2", "--force-limit", "20", "--log", str(log)], monkeypatch)
    assert [s.force_limit for s in given] == [20.0, 20.0]  # the rest of SafetyConfig is the library's
    assert all(s == replace(SafetyConfig(), force_limit=20.0) for s in given)
    recs = _log_lines(log)
    assert [(r["force_limit"], r["config"]["force_limit"]) for r in recs] == [(20.0, 20.0)] * 2
    # without the option the skills get the library's limit, and the records say 25 N
    _run(["--tasks", "grasp", "--trials", "1", "--log", str(tmp_path / "default.jsonl")], monkeypatch)
    assert given[-1] == SafetyConfig()
    (rec,) = _log_lines(tmp_path / "default.jsonl")
    assert rec["force_limit"] == rec["config"]["force_limit"] == 25.0


def test_the_monitor_stops_a_grasp_at_a_force_limit_just_above_its_threshold(tmp_path, monkeypatch) -> None:
    """Exact estimates (noise 0): the 3 N grasp at the library's 25 N succeeds; at a 3.5 N limit the
    press through the blanket onto the bed passes it, and the safety monitor stops the skill."""
    common = ["--tasks", "grasp", "--trials", "1", "--noise-scale", "0"]
    _run([*common, "--log", str(tmp_path / "a.jsonl")], monkeypatch)
    _run([*common, "--force-limit", "3.5", "--log", str(tmp_path / "b.jsonl")], monkeypatch)
    (free,), (low,) = _log_lines(tmp_path / "a.jsonl"), _log_lines(tmp_path / "b.jsonl")
    assert free["result"]["success"] and free["result"]["reason"] == "done"
    assert not low["result"]["success"] and low["result"]["reason"] == "force_limit", low["result"]
    assert low["force_limit"] == 3.5


def test_resume_counts_only_the_records_of_the_same_force_limit(tmp_path, monkeypatch, capsys) -> None:
    log = tmp_path / "tasks.jsonl"
    _run(["--tasks", "grasp", "--trials", "1", "--force-limit", "20", "--log", str(log)], monkeypatch)
    capsys.readouterr()
    _run(["--tasks", "grasp", "--trials", "1", "--resume", "--log", str(log)], monkeypatch)
    assert "1 logged record(s) of the requested trials have other settings; not counted" in capsys.readouterr().err
    assert [r["force_limit"] for r in _log_lines(log)] == [20.0, 25.0]
    _run(["--tasks", "grasp", "--trials", "1", "--resume", "--force-limit", "20", "--log", str(log)], monkeypatch)
    assert len(_log_lines(log)) == 2  # that trial is logged at 20 N already


def test_a_run_captured_to_files_holds_no_progress_frames(tmp_path) -> None:
    """Into a file the progress bar is not drawn (tqdm sees no terminal): no ``\\r``, only the tool's lines."""
    out, err = tmp_path / "out.txt", tmp_path / "err.txt"
    with out.open("w") as o, err.open("w") as e:
        done = subprocess.run([sys.executable, *SCRIPT, "--tasks", "grasp", "--trials", "2", "--log",
                               str(tmp_path / "t.jsonl")], cwd=ROOT, stdout=o, stderr=e, timeout=120)
    assert done.returncode == 0, err.read_text()[-2000:]
    assert "\r" not in out.read_text() and "\r" not in err.read_text()
    assert err.read_text() == "" and "|      2/2       |" in out.read_text()
