"""Trials on a real robot: the skills on StretchBodyDriver over the fake stretch_body, the
skill's own verdict in the record and the summary, the wipe plan file, and
``vfts-tasks --robot stretch``: its refusals and runs end to end with the Net F/T (a fake
box on 127.0.0.1) and with the live visual sensor (an untrained VFTS-Net on the USB camera's
fake device) as the wrench source, in lockstep with the simulated clock (tests/lockstep.py).
"""

from __future__ import annotations

import json
import runpy
import sys

import numpy as np
import pytest
import yaml
from fake_netft import FakeNetFT
from fake_stretch import driver_around, fake, started_robot  # noqa: F401 - fake is a fixture
from lockstep import Lockstep

from robot_io.sim import judge, plan_wipe
from skills.wipe_plan import WipePlan
from skills.result import SkillResult
from skills.harness.robot_trials import run_robot_trial
from skills.harness.trials import VERDICT_SKILL, TrialSettings, format_summary, make_robot, run_trial, summarize


def _record_line(rec: dict) -> dict:
    """The record as the log holds it (JSON-safe, read back)."""
    return json.loads(json.dumps(rec, allow_nan=False))


# ------------------------------------------------------------------------------ the library path
def test_a_grasp_trial_on_the_driver_logs_the_skills_verdict(fake) -> None:
    sim = make_robot("grasp", 0, TrialSettings())
    driver = driver_around(started_robot(fake, mock=sim))
    asked: list[str] = []
    rec = _record_line(run_robot_trial("grasp", 0, driver, sim.wrench_sensor, prompt=asked.append))
    assert asked == ["grasp trial 0: set up the blanket on the bed, the gripper open a few cm above its edge"]
    assert rec["result"]["success"] is True and rec["result"]["reason"] == "done", rec["result"]
    assert rec["judged"] is None and rec["verdict"] == VERDICT_SKILL == "skill"
    assert (rec["robot"], rec["model"], rec["wrench_source"]) == ("stretch", "SE3", "SimulatedWrenchSensor")
    assert "plan" not in rec and "scene" not in rec
    assert judge("grasp", sim).success  # the skill was right (a world only the test has)


def test_a_forearm_trial_wipes_the_plan_read_from_a_file(fake, tmp_path) -> None:
    sim = make_robot("forearm", 0, TrialSettings())
    plan = plan_wipe(sim, "forearm")
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(plan.to_dict()))
    loaded = WipePlan.from_yaml(path)
    assert loaded == plan
    driver = driver_around(started_robot(fake, mock=sim))
    rec = _record_line(run_robot_trial("forearm", 3, driver, sim.wrench_sensor, plan=loaded, prompt=None,
                                       wrench_source="sim sensor"))
    assert rec["result"]["success"] is True, rec["result"]
    assert rec["trial"] == 3 and rec["judged"] is None and rec["verdict"] == "skill"
    assert rec["wrench_source"] == "sim sensor" and rec["plan"] == plan.to_dict()
    assert rec["result"]["metrics"]["wiped_fraction"] >= 0.8
    assert judge("forearm", sim).metrics["cleaned_fraction"] > 0.5


def test_a_plan_is_needed_exactly_by_the_cleaning_tasks(fake) -> None:
    sim = make_robot("forearm", 0, TrialSettings())
    driver = driver_around(started_robot(fake, mock=sim))
    before = driver.get_status().positions()
    with pytest.raises(ValueError, match="task forearm wipes a limb: it needs a WipePlan"):
        run_robot_trial("forearm", 0, driver, prompt=None)
    with pytest.raises(ValueError, match="task grasp takes no WipePlan"):
        run_robot_trial("grasp", 0, driver, plan=plan_wipe(sim, "forearm"), prompt=None)
    assert driver.get_status().positions() == before  # refused before anything moved


def test_an_interrupted_prompt_stops_the_robot_and_propagates(fake, monkeypatch) -> None:
    sim = make_robot("grasp", 0, TrialSettings())
    driver = driver_around(started_robot(fake, mock=sim))
    driver.move_by("lift", 0.05)
    stops: list[float] = []
    real_stop = driver.stop
    monkeypatch.setattr(driver, "stop", lambda: (stops.append(driver.now()), real_stop()))

    def operator(message: str) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_robot_trial("grasp", 0, driver, prompt=operator)
    assert len(stops) == 1
    driver.sleep(1.0)
    assert not driver.get_status().is_moving("lift")


@pytest.mark.parametrize("text, message", [
    ("limb: forearm\n", "needs either 'lines'"),
    ("lines: [{start: [0, 0, 0.7], direction: [1, 0, 0]}]\nlimbs: x\n", r"unknown WipePlan keys: \['limbs'\]"),
    ("lines: [{start: [0, 0, 0.7], direction: [1, 0, 0], lenght: 0.2}]\n", r"lines\[0\]: unknown WipeLine keys: \['lenght'\]"),
    ("lines: [{start: [0, 0, 0.7], direction: [0, 0, 0]}]\n", r"lines\[0\]: WipeLine.direction must be a non-zero"),
    ("lines: [{start: [0, 0, 0.7]}]\n", r"lines\[0\] needs 'direction'"),
    ("across: {start: [0, 0, 0.7], direction: [1, 0, 0], offsets: [0]}\n", r"unknown WipePlan.across keys: \['offsets'\]"),
    ("lines: [\n", "not valid YAML"),
])
def test_a_bad_plan_file_is_refused_by_name(tmp_path, text, message) -> None:
    path = tmp_path / "plan.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as info:
        WipePlan.from_yaml(path)
    assert str(path) in str(info.value)


def test_a_plan_across_the_limb_from_one_start_point() -> None:
    plan = WipePlan.from_dict({"limb": "thigh", "across": {"start": [0.1, -0.6, 0.78], "direction": [1, 0, 0],
                                                             "lateral_offsets": [-0.03, 0.0, 0.03], "length": 0.25}})
    assert plan == WipePlan.across([0.1, -0.6, 0.78], [1, 0, 0], [-0.03, 0.0, 0.03], length=0.25, limb="thigh")
    assert [line.direction[0] for line in plan.lines] == [1.0, -1.0, 1.0]
    assert WipePlan.from_dict(plan.to_dict()) == plan


# ------------------------------------------------------------------------------ the summary
def _robot_record(task: str, success: bool) -> dict:
    result = SkillResult(task, success, "done" if success else "no_contact", 1.0, {})
    return {"task": task, "trial": 0, "robot": "stretch", "result": result.to_dict(with_trace=False),
            "judged": None, "verdict": "skill"}


def test_the_summary_counts_the_skills_verdict_on_the_real_robot() -> None:
    s = summarize([_robot_record("grasp", True), _robot_record("grasp", False), _robot_record("grasp", True)])
    g = s["grasp"]
    assert (g["trials"], g["successes"], g["own_successes"], g["skill_verdicts"]) == (3, 2, 2, 3)
    text = format_summary(s)
    row = next(line for line in text.splitlines() if line.startswith("Grasp Blanket"))
    assert row.split("|")[1].strip() == "2/3" and [c.strip() for c in row.split("|")[3:]] == ["n/a", "n/a"]
    assert text.splitlines()[-1] == ("Success on the real robot is the skill's own verdict (no world to judge "
                                     "it: false success/failure n/a)")


def test_simulated_records_say_the_world_judged_them() -> None:
    rec = run_trial("grasp", 0, TrialSettings())
    assert rec["verdict"] == "world" and rec["judged"] is not None
    text = format_summary(summarize([rec]))
    assert "n/a" not in text and "skill's own verdict" not in text


# ------------------------------------------------------------------------------ the command line
def _cli(argv: list[str], monkeypatch) -> int:
    monkeypatch.setattr(sys, "argv", ["vfts-tasks", *argv])
    with pytest.raises(SystemExit) as done:
        runpy.run_module("skills.cli.tasks", run_name="__main__", alter_sys=True)
    return int(done.value.code)


def _refused(argv: list[str], monkeypatch, capsys) -> str:
    assert _cli(argv, monkeypatch) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vfts-tasks: "), err
    return err


STRETCH = ["--robot", "stretch", "--estimator", "netft", "--tasks", "grasp", "--trials", "1", "--yes"]


def test_the_simulated_sensor_is_refused_on_the_real_robot(monkeypatch, capsys, tmp_path) -> None:
    err = _refused(["--robot", "stretch", "--estimator", "sim", "--log", str(tmp_path / "l.jsonl")], monkeypatch, capsys)
    assert "--estimator sim is the simulated sensor, which --robot stretch does not have" in err
    assert not (tmp_path / "l.jsonl").exists()


def test_no_fleet_directory_is_one_line(monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setenv("HELLO_FLEET_PATH", str(tmp_path / "stretch_user"))
    monkeypatch.setenv("HELLO_FLEET_ID", "stretch-se3-0000")
    err = _refused([*STRETCH, "--log", str(tmp_path / "l.jsonl")], monkeypatch, capsys)
    assert "--robot stretch: the robot's calibration directory" in err and "does not exist" in err
    monkeypatch.delenv("HELLO_FLEET_ID")
    assert "HELLO_FLEET_ID is not set" in _refused([*STRETCH, "--log", str(tmp_path / "l.jsonl")], monkeypatch, capsys)


def test_no_stretch_body_is_one_line(fake, monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setitem(sys.modules, "stretch_body", None)  # as if not installed
    err = _refused([*STRETCH, "--log", str(tmp_path / "l.jsonl")], monkeypatch, capsys)
    assert "--robot stretch: stretch_body is not installed in this Python" in err


@pytest.mark.parametrize("plan, message", [
    (None, "--tasks forearm on --robot stretch needs --plan"),
    ("missing.yaml", "--plan: WipePlan file not found"),
    ("bad.yaml", "unknown WipeLine keys: ['lenght']"),
])
def test_a_missing_or_invalid_plan_is_one_line(fake, monkeypatch, capsys, tmp_path, plan, message) -> None:
    (tmp_path / "bad.yaml").write_text("lines: [{start: [0, 0, 0.7], direction: [1, 0, 0], lenght: 0.2}]\n")
    argv = ["--robot", "stretch", "--estimator", "netft", "--tasks", "forearm", "--yes", "--log", str(tmp_path / "l.jsonl")]
    if plan is not None:
        argv += ["--plan", str(tmp_path / plan)]
    assert message in _refused(argv, monkeypatch, capsys)


@pytest.mark.parametrize("box, message", [
    ({"torque_unit": "ozf-in"}, "--estimator netft: the Net F/T reports its torques in 'ozf-in' (scfgtu in "
                                "http://127.0.0.1:{port}/netftapi2.xml), a unit this client does not convert"),
    ({"http_mode": "404"}, "--estimator netft: cannot read the Net F/T's counts and units from "
                           "http://127.0.0.1:{port}/netftapi2.xml: HTTP 404 Not Found"),
])
def test_a_netft_box_whose_scaling_cannot_be_used_is_one_line(fake, monkeypatch, capsys, tmp_path, box,
                                                              message) -> None:
    sim = make_robot("grasp", 0, TrialSettings())
    fake.configure(mock=sim)
    with FakeNetFT(rate_hz=None, **box) as srv:
        Lockstep(sim, srv).patch(monkeypatch)
        err = _refused([*STRETCH, "--log", str(tmp_path / "l.jsonl")], monkeypatch, capsys)
        assert message.format(port=srv.http_port) in err and srv.commands == []  # nothing streamed


def test_run_tasks_on_the_fake_stretch_with_the_netft(fake, monkeypatch, capsys, tmp_path) -> None:
    sim = make_robot("grasp", 0, TrialSettings())
    fake.configure(mock=sim)
    log = tmp_path / "tasks.jsonl"
    with FakeNetFT(wrench=lambda: sim.true_wrench("sensor"), rate_hz=None, noise_std=(0.02, 0.001), seed=0) as srv:
        lock, port = Lockstep(sim, srv), srv.port
        lock.patch(monkeypatch)
        assert _cli([*STRETCH, "--log", str(log)], monkeypatch) == 0
        assert lock.client is not None and lock.client.stats.records > 30
        assert lock.client.stats.malformed == lock.client.stats.lost == lock.client.stats.status_errors == 0
    assert not sim.get_status().is_moving()
    out = capsys.readouterr().out
    [rec] = [json.loads(line) for line in log.read_text().splitlines()]
    assert rec["result"]["success"] is True, rec["result"]
    assert rec["judged"] is None and rec["verdict"] == "skill" and rec["robot"] == "stretch" and rec["model"] == "SE3"
    assert rec["wrench_source"] == f"netft 127.0.0.1:{port}" and rec["estimator"] == "netft"
    assert rec["netft_host"] == "192.168.1.1" and rec["noise_scale"] is None and rec["config"]["robot"] == "stretch"
    assert "robot: the SE3 over stretch_body with netft 127.0.0.1" in out
    assert f"netft: 1e+06 counts/N, 1e+06 counts/N-m, from http://127.0.0.1:{srv.http_port}/netftapi2.xml\n" in out
    assert "grasp trial 0: success (done), the skill's own verdict" in out
    assert "|      1/1       |" in out and "n/a" in out and "skill's own verdict (no world to judge it" in out
    assert np.isfinite(rec["result"]["metrics"]["noise_at_rest_n"])
    assert not fake.current().started  # the driver's exit ended the stretch_body session


def test_run_tasks_on_the_fake_stretch_with_the_live_visual_sensor(fake, monkeypatch, capsys, tmp_path) -> None:
    """``--estimator vfts`` end to end: VFTS-Net (untrained, small input) on the USB camera, the
    camera on a fake device showing the simulated gripper in lockstep with the simulated clock
    (tests/lockstep.py); the untrained network's trial may fail: the run still ends, logged."""
    import torch

    from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, save_checkpoint
    from estimator.model.checkpoint import library_version

    torch.manual_seed(0)
    ckpt = tmp_path / "tiny.pt"
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(resize_short=128, crop_size=112, crop_top=16),
                          dropout=0.0, loss_weight_c=None, target_mean=None, residual_cov=None,
                          library_version=library_version())
    save_checkpoint(ckpt, VFTSNet().eval(), meta)
    sim = make_robot("grasp", 0, TrialSettings())
    fake.configure(mock=sim)
    log = tmp_path / "tasks.jsonl"
    lock = Lockstep(sim)
    lock.patch(monkeypatch)
    argv = ["--robot", "stretch", "--estimator", "vfts", "--checkpoint", str(ckpt), "--tasks", "grasp",
            "--trials", "1", "--yes", "--camera", "0", "--log", str(log)]  # an index given is taken
    assert _cli(argv, monkeypatch) == 0
    assert lock.sensor is not None and lock.sensor.error is None and lock.sensor.frames_processed > 10
    assert lock.camera is not None and not lock.camera.running  # closed at the end
    assert not fake.current().started  # the driver's exit ended the stretch_body session
    out = capsys.readouterr().out
    [rec] = [json.loads(line) for line in log.read_text().splitlines()]
    assert rec["robot"] == "stretch" and rec["verdict"] == "skill" and rec["judged"] is None
    assert rec["wrench_source"] == "vfts torch on camera 0" and rec["estimator"] == "vfts"
    assert rec["checkpoint"] == str(ckpt) and rec["config"]["robot"] == "stretch"
    assert "robot: the SE3 over stretch_body with vfts torch on camera 0" in out
    verdict = "success" if rec["result"]["success"] else "failure"
    assert f"grasp trial 0: {verdict} ({rec['result']['reason']}), the skill's own verdict" in out


# ------------------------------------------------------------------------------ the gripper camera
@pytest.mark.parametrize("names", [["usb-Arducam_USB_Camera-video-index0", "usb-Arducam_USB_Camera-video-index1",
                                    "usb-Intel_R__RealSense_TM__Depth_Camera_D435i-video-index0"], None])
def test_vfts_on_the_real_robot_without_a_camera_names_the_stable_devices(fake, monkeypatch, capsys, tmp_path,
                                                                          names) -> None:
    """Index 0 is a Stretch's head camera: without --camera the run is refused, listing what is
    under /dev/v4l/by-id (here a folder of the test's), or saying there is nothing."""
    import robot_io.usb_camera

    by_id = tmp_path / "by-id"
    if names is not None:
        by_id.mkdir()
        for name in names:
            (by_id / name).write_text("")
    monkeypatch.setattr(robot_io.usb_camera, "BY_ID_DIR", by_id)
    argv = ["--robot", "stretch", "--estimator", "vfts", "--checkpoint", str(tmp_path / "net.pt"), "--tasks", "grasp",
            "--yes", "--log", str(tmp_path / "l.jsonl")]
    (tmp_path / "net.pt").write_bytes(b"")  # never read: the refusal comes first
    err = _refused(argv, monkeypatch, capsys)
    head = ("vfts-tasks: --robot stretch --estimator vfts: no --camera given, and device 0 is a Stretch's head camera, "
            f"not the gripper's; give --camera {by_id}/...-video-index0, the gripper camera's stable name; ")
    found = (f"found under {by_id}: {', '.join(names)}\n" if names is not None
             else f"none found under {by_id}: is the gripper camera plugged in?\n")
    assert err == head + found
    assert not (tmp_path / "l.jsonl").exists()


def test_the_force_limit_reaches_the_skill_on_the_real_robot_and_is_logged(fake, monkeypatch, tmp_path) -> None:
    import functools

    import skills.harness.robot_trials as robot_trials

    given: list[object] = []
    real = robot_trials.grasp_blanket

    @functools.wraps(real)
    def spy(driver, *args, **kwargs):  # type: ignore[no-untyped-def]
        given.append(kwargs.get("safety"))
        return real(driver, *args, **kwargs)

    monkeypatch.setattr(robot_trials, "grasp_blanket", spy)
    sim = make_robot("grasp", 0, TrialSettings())
    fake.configure(mock=sim)
    log = tmp_path / "tasks.jsonl"
    with FakeNetFT(wrench=lambda: sim.true_wrench("sensor"), rate_hz=None, noise_std=(0.02, 0.001), seed=0) as srv:
        Lockstep(sim, srv).patch(monkeypatch)
        assert _cli([*STRETCH, "--force-limit", "18", "--log", str(log)], monkeypatch) == 0
    [rec] = [json.loads(line) for line in log.read_text().splitlines()]
    assert [s.force_limit for s in given] == [18.0]
    assert rec["force_limit"] == rec["config"]["force_limit"] == 18.0 and rec["result"]["success"] is True
