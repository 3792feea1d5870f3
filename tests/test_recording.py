"""Recording sessions in the authors' layout (estimator.data.recording, vfts-record) on the simulated
Stretch: the layout the dataset reader pairs, crash safety, skipped readings, errors, and a
recorded session training through vfts-train unchanged."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from estimator.data.layout import parse_stem, read_robot_state
from estimator.data.index import scan_dataset, wrench_array
from estimator.cli.record import main as record_main
from estimator.data.recording import LEVEL_POSE, RecorderConfig, RecordingError, SessionRecorder, next_session_dir
from robot_io import WrenchEstimate
from robot_io.sim import MockStretch
from robot_io.sim.ft_sensor import SimForceTorqueSensor
from controllers.press_cycle import PressCycle
from fake_stretch import fake  # noqa: F401 - a fixture

AUTHORS_KEYS = ["lift_effort", "arm_effort", "roll_effort", "pitch_effort", "yaw_effort", "gripper_effort",
                "x", "theta", "z", "y", "roll", "pitch", "yaw", "gripper"]


def _recorder(root: Path, samples: int = 40, **kw):
    robot = MockStretch(seed=3)
    labels = SimForceTorqueSensor(robot)
    return robot, labels, SessionRecorder(robot, robot, labels, root, RecorderConfig(samples=samples, **kw))


def test_a_mock_session_is_the_authors_layout_and_pairs_completely(tmp_path) -> None:
    robot, labels, rec = _recorder(tmp_path, samples=120)
    operator = PressCycle(robot)
    summary = rec.record_session(step=operator.step)
    assert summary.path == tmp_path / "train" / "session_0" and summary.samples == 120 and summary.complete
    # levelled for the bias (pitch 0), then back to the operator's pose (the start's -45 deg)
    assert LEVEL_POSE["wrist_pitch"] == 0.0 and operator.pose["wrist_pitch"] == pytest.approx(-np.pi / 4)
    assert robot.get_status().position("wrist_pitch") == pytest.approx(-np.pi / 4, abs=2e-3)
    assert operator.presses >= 1
    assert summary.bias == pytest.approx([0.0] * 6, abs=1e-9)  # the reading at the level pose, biased
    cams = sorted((summary.path / "cam").iterdir())
    fts = sorted((summary.path / "ft").iterdir())
    states = sorted((summary.path / "robot_state").iterdir())
    assert len(cams) == len(fts) == len(states) == 120
    assert [p.stem for p in fts] == [p.stem for p in states]  # the state shares the F/T's stem
    gaps = [parse_stem(f.stem) - parse_stem(c.stem) for c, f in zip(cams, fts)]
    assert max(abs(g) for g in gaps) <= 0.05 + 1e-3  # every reading within max_label_gap_s of its frame
    state = json.loads(states[0].read_text())
    assert list(state) == AUTHORS_KEYS and read_robot_state(states[0]) is not None
    assert cv2.imread(str(cams[0])).shape == (480, 640, 3)
    index = scan_dataset([tmp_path], "train")
    assert len(index.samples) == 120 and not index.unpaired
    force = np.linalg.norm(wrench_array(index)[:, :3], axis=1)
    assert force.max() > 3.0  # the wrist pitched away from its biased pose (and pressed): labels vary
    meta = json.loads((summary.path / "session.json").read_text())
    assert meta["complete"] and meta["samples"] == 120 and meta["recorder"]["samples"] == 120
    assert set(meta["label_minus_frame_s"]) == {"mean", "std", "min", "max"}
    assert abs(meta["label_minus_frame_s"]["mean"]) < 0.05


def test_a_mock_sessions_robot_state_has_stretch_bodys_signs(tmp_path, monkeypatch) -> None:
    """The recorded lift and arm efforts are stretch_body's motor force in N (up to 0.3.4): the
    gripper pressing down on the bed gives a negative lift effort, about minus the contact's
    vertical force (the feed-forward carries the arm's weight), as a real Stretch's recording does."""
    import estimator.data.recording

    robot, labels, rec = _recorder(tmp_path, samples=120)
    contact_z: list[float] = []  # base-frame vertical contact force at each written sample (N)
    real_state_record = estimator.data.recording.state_record

    def spy(status, constants=None):  # type: ignore[no-untyped-def]
        r = robot.kinematics.sensor_to_base(status)
        contact_z.append(float((r @ robot.true_contact_wrench()[:3])[2]))
        return real_state_record(status, constants)

    monkeypatch.setattr(estimator.data.recording, "state_record", spy)
    summary = rec.record_session(step=PressCycle(robot).step)
    lift = np.array([read_robot_state(p)["lift_effort"] for p in sorted((summary.path / "robot_state").iterdir())])
    fz = np.array(contact_z)
    assert len(lift) == len(fz) == 120 and fz.max() > 3.0  # it pressed: the bed pushes up
    pressed = fz > 3.0
    assert np.all(lift[pressed] < 0.0)  # the motor pushes down beyond its feed-forward
    # minus the contact force, to the effort noise (0.5 % of 4.4 A at 75 N/A: 1.65 N) and the
    # lift axis' tilt from vertical (none)
    assert np.abs(lift + fz).max() < 4 * 1.65
    assert np.corrcoef(lift, fz)[0, 1] < -0.9  # they move together, opposite in sign


def test_sessions_are_numbered_as_the_authors_did(tmp_path) -> None:
    assert next_session_dir(tmp_path, "train", "press") == tmp_path / "train" / "press_0"
    (tmp_path / "train" / "press_0").mkdir(parents=True)
    (tmp_path / "train" / "other_0").mkdir()
    assert next_session_dir(tmp_path, "train", "press") == tmp_path / "train" / "press_1"


def test_a_recording_killed_mid_session_keeps_every_completed_sample(tmp_path, monkeypatch) -> None:
    """A kill between samples keeps them all; a crash while a sample's files are written leaves
    no torn file: that sample's image (written last) is missing, the others pair."""
    robot, labels, rec = _recorder(tmp_path, samples=100, level=False)
    count = [0]

    def killed(status, label) -> None:
        count[0] += 1
        if count[0] > 12:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rec.record_session(step=killed)
    session = tmp_path / "train" / "session_0"
    assert len(scan_dataset([tmp_path], "train").samples) == 12
    assert json.loads((session / "session.json").read_text())["complete"] is False

    import estimator.data.layout as layout

    real_replace, calls = layout.os.replace, [0]

    def crash_on_the_seventh_image(src, dst) -> None:
        if str(dst).endswith(".jpg"):
            calls[0] += 1
            if calls[0] == 7:
                raise OSError("power lost")
        real_replace(src, dst)

    monkeypatch.setattr(layout.os, "replace", crash_on_the_seventh_image)
    _, _, rec2 = _recorder(tmp_path / "b", samples=100, level=False)
    with pytest.raises(OSError, match="power lost"):
        rec2.record_session()
    index = scan_dataset([tmp_path / "b"], "train")
    assert len(index.samples) == 6
    assert all(cv2.imread(str(s.image_path)) is not None for s in index.samples)  # none torn
    assert sorted(why for _, why in index.unpaired) == ["F/T without image", "robot state without paired F/T"]


def test_stale_and_invalid_readings_are_skipped_and_counted(tmp_path) -> None:
    robot, labels, _ = _recorder(tmp_path)

    class Flaky:
        def __init__(self) -> None:
            self.n = 0

        def read(self) -> WrenchEstimate:
            est = labels.read()
            self.n += 1
            return replace(est, invalid="status_0x2") if self.n % 4 == 0 else est

        def bias(self) -> None:
            labels.bias()

    rec = SessionRecorder(robot, robot, Flaky(), tmp_path, RecorderConfig(samples=30))
    summary = rec.record_session()
    assert summary.samples == 30 and summary.skipped.get("invalid_label:status_0x2", 0) > 0
    assert len(scan_dataset([tmp_path], "train").samples) == 30


def test_a_frozen_camera_ends_the_session_with_a_clear_error_and_keeps_the_samples(tmp_path) -> None:
    robot, labels, _ = _recorder(tmp_path)

    class Frozen:
        def __init__(self) -> None:
            self.frames = 0

        def get_frame(self):
            if self.frames < 5:
                self.frames += 1
                self.last = robot.get_frame()
            return self.last

    rec = SessionRecorder(robot, Frozen(), labels, tmp_path, RecorderConfig(samples=30, wait_s=0.5))
    with pytest.raises(RecordingError, match="no new camera frame within 0.5 s"):
        rec.record_session()
    assert len(scan_dataset([tmp_path], "train").samples) == 5


def test_bad_settings_are_refused_by_name(tmp_path) -> None:
    for kw, match in (({"split": "val"}, "split"), ({"samples": 0}, "samples"), ({"prefix": "../x"}, "prefix"),
                      ({"rate_hz": 0.0}, "rate_hz"), ({"stem_style": "iso"}, "stem_style")):
        with pytest.raises(ValueError, match=match):
            RecorderConfig(**kw)
    (tmp_path / "file").write_text("")
    robot = MockStretch(seed=0)
    with pytest.raises(ValueError, match="is a file"):
        SessionRecorder(robot, robot, SimForceTorqueSensor(robot), tmp_path / "file")


def test_vfts_record_writes_sessions_and_answers_mistakes_in_one_line(tmp_path, capsys) -> None:
    assert record_main(["--root", str(tmp_path), "--sessions", "2", "--samples", "20", "--prefix", "press"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 and out[1].startswith(f"recorded 20 samples to {tmp_path / 'train' / 'press_1'}")
    assert len(scan_dataset([tmp_path], "train").samples) == 40
    (tmp_path / "a_file").write_text("")
    for argv, says in ((["--root", str(tmp_path), "--sessions", "0"], "--sessions must be at least 1, got 0"),
                       (["--root", str(tmp_path / "a_file")], "is a file"),
                       (["--root", str(tmp_path), "--seed", "-1"], "--seed must be"),
                       (["--root", str(tmp_path), "--split", "val"], "argument --split: invalid choice")):
        with pytest.raises(SystemExit) as exit_:
            record_main(argv)
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and err.startswith("vfts-record: ") and says in err and err.count("\n") == 1


def test_a_recorded_mock_session_trains_through_vfts_train_unchanged(tmp_path, capsys) -> None:
    from estimator.cli.train import main as train_main

    root = tmp_path / "data"
    assert record_main(["--root", str(root), "--sessions", "2", "--samples", "12"]) == 0
    out = tmp_path / "run"
    argv = ["--config", "vfts_synthetic", "--set", f"data_roots=[{root}]", "--set", "iterations=2",
            "--set", "val_every=2", "--set", "batch_size=4", "--set", "val_batch_size=4", "--set", "progress=false",
            "--set", f"output_dir={out}", "--set", "pretrained=null", "--set", "val_fraction=0.5"]
    assert train_main(argv) == 0, capsys.readouterr().err
    assert (out / "best.pt").is_file()


def test_recording_from_a_real_robot_without_its_camera_is_one_line(tmp_path, capsys) -> None:
    """--robot stretch opens the camera first; on a machine without one (CI) that is the one line."""
    with pytest.raises(SystemExit) as exit_:
        record_main(["--root", str(tmp_path), "--robot", "stretch", "--camera", "/dev/no-such-camera"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.startswith("vfts-record: camera /dev/no-such-camera") and err.count("\n") == 1


def test_recording_from_a_real_robot_without_a_camera_names_the_stable_devices(tmp_path, capsys,
                                                                                monkeypatch) -> None:
    """Index 0 is a Stretch's head camera: without --camera, one line listing /dev/v4l/by-id
    (here a folder of the test's), before anything opens."""
    import robot_io.usb_camera

    by_id = tmp_path / "by-id"
    by_id.mkdir()
    (by_id / "usb-Arducam_USB_Camera-video-index0").write_text("")
    monkeypatch.setattr(robot_io.usb_camera, "BY_ID_DIR", by_id)
    with pytest.raises(SystemExit) as exit_:
        record_main(["--root", str(tmp_path / "data"), "--robot", "stretch"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err == (
        "vfts-record: --robot stretch: no --camera given, and device 0 is a Stretch's head camera, not the "
        f"gripper's; give --camera {by_id}/...-video-index0, the gripper camera's stable name; found under "
        f"{by_id}: usb-Arducam_USB_Camera-video-index0\n")
    assert not (tmp_path / "data").exists()


def test_the_robot_state_takes_the_drivers_authors_efforts_when_it_gives_them() -> None:
    """A real Stretch's driver gives the six efforts as the authors recorded them (lift and arm in
    N the stretch_body <= 0.3.4 way); the recorder writes those, not its own model's."""
    from estimator.data.layout import state_record

    status = MockStretch(seed=0).get_status()
    own = state_record(status)
    authors = {"lift_effort": 12.3, "arm_effort": -3.1, "roll_effort": 0.4, "pitch_effort": -5.2,
               "yaw_effort": 0.1, "gripper_effort": -2.0}
    given = state_record(replace(status, extra={**status.extra, "authors_efforts": authors}))
    assert list(given) == AUTHORS_KEYS
    assert {k: given[k] for k in authors} == authors
    assert {k: v for k, v in given.items() if k not in authors} == {k: v for k, v in own.items() if k not in authors}


def test_vfts_record_on_the_fake_stretch_with_the_netft_and_the_usb_camera(fake, monkeypatch, tmp_path,
                                                                            capsys) -> None:
    """``vfts-record --robot stretch`` end to end: the stretch_body driver over the fake stretch_body,
    the USB camera on a fake device showing the simulated gripper, the Net F/T a fake box streaming
    the simulation's wrench, all in lockstep with the simulated clock (tests/lockstep.py)."""
    import estimator.data.recording
    from fake_netft import FakeNetFT
    from lockstep import Lockstep
    from estimator.data.layout import load_wrench
    from robot_io.specs import effort_to_joint_force
    from robot_io.stretch import LegacyForceModel, legacy_force_n

    sim = MockStretch(seed=0, lift=0.95)
    fake.configure(mock=sim)
    felt: list[tuple[float, np.ndarray]] = []  # (sim time, wrench) of every record the box made

    def wrench() -> np.ndarray:
        felt.append((sim.now(), sim.true_wrench("sensor").copy()))
        return felt[-1][1]

    states: list[tuple[object, dict]] = []  # (status, state record) of every sample written
    real_state_record = estimator.data.recording.state_record

    def spy(status, constants=None):  # type: ignore[no-untyped-def]
        states.append((status, real_state_record(status, constants)))
        return states[-1][1]

    monkeypatch.setattr(estimator.data.recording, "state_record", spy)
    root = tmp_path / "data"
    with FakeNetFT(wrench=wrench, rate_hz=None, seed=0) as srv:
        lock = Lockstep(sim, srv)
        lock.patch(monkeypatch)
        code = record_main(["--root", str(root), "--robot", "stretch", "--sessions", "1", "--samples", "20",
                            "--operator", "press", "--camera", "0"])  # an index given is taken
        bias = srv._bias / 1e6  # what the box subtracts since the recorder's bias (N, N·m)
    out = capsys.readouterr().out
    assert code == 0
    session = root / "train" / "session_0"
    assert out.startswith(f"recorded 20 samples to {session} (skipped: ") and out.count("\n") == 1, out
    assert lock.client is not None and lock.client.stats.malformed == lock.client.stats.lost == 0
    assert lock.camera is not None and not lock.camera.running  # closed at the end
    assert not fake.current().started  # the driver's close ended the stretch_body session
    sim.sleep(1.0)
    assert not sim.get_status().is_moving()  # stopped at the end (it decelerates)

    index = scan_dataset([root], "train")
    assert len(index.samples) == 20 and not index.unpaired
    meta = json.loads((session / "session.json").read_text())
    assert meta["complete"] and meta["samples"] == 20 and meta["recorder"]["samples"] == 20
    assert meta["bias"] == pytest.approx([0.0] * 6, abs=1e-5)  # the box's reading after its bias
    assert meta["label_scaling"] == {  # read from the fake box's netftapi2.xml
        "counts_per_force": 1e6, "counts_per_torque": 1e6, "force_unit": "N", "torque_unit": "N-m",
        "source": f"http://127.0.0.1:{srv.http_port}/netftapi2.xml", "counts_per_newton": 1e6,
        "counts_per_newton_metre": 1e6}
    assert abs(meta["label_minus_frame_s"]["mean"]) < 0.05
    assert np.linalg.norm(wrench_array(index)[:, :3], axis=1).max() > 1.0  # the press: labels vary

    # each label is the record the fake box sent at its time, less the bias
    times = np.array([t for t, _ in felt])
    for ft in sorted((session / "ft").iterdir()):
        t = parse_stem(ft.stem) - meta["epoch_offset_s"]
        k = int(np.argmin(np.abs(times - t)))
        assert abs(times[k] - t) < 1e-3
        assert load_wrench(ft) == pytest.approx(felt[k][1] - bias, abs=1e-4)
    cams = sorted((session / "cam").iterdir())
    assert cv2.imread(str(cams[0])).shape == (480, 640, 3)

    # the robot states carry the stretch_body driver's authors_efforts: lift and arm in N from
    # the motor currents the legacy way (SE3: lift 75.0 N/A less 1.2 A feed-forward, arm 55.9 N/A)
    files = sorted((session / "robot_state").iterdir())
    assert len(files) == len(states) == 20
    for path, (status, record) in zip(files, states):
        state = read_robot_state(path)
        assert state is not None and list(json.loads(path.read_text())) == AUTHORS_KEYS
        assert state == pytest.approx(record)
        lift_n = legacy_force_n(status.extra["lift_current_A"], LegacyForceModel(75.0, 1.2))
        assert state["lift_effort"] == pytest.approx(lift_n, abs=1e-9)
        assert state["arm_effort"] == pytest.approx(legacy_force_n(status.extra["arm_current_A"],
                                                                   LegacyForceModel(55.9, 0.0)), abs=1e-9)
    status, _ = states[-1]
    sim_model = effort_to_joint_force("lift", status.efforts["lift_effort"])
    assert abs(read_robot_state(files[-1])["lift_effort"] - sim_model) > 1.0  # not the simulated model's
    # one convention: the record the simulated Stretch's own efforts give (no authors_efforts) is
    # the driver's, lift and arm to rounding, pitch to the fake's whole ticks (0.5 / 10.24 %)
    pressed = 0
    for status, record in states:
        own = real_state_record(replace(status, extra={}))
        assert own["lift_effort"] == pytest.approx(record["lift_effort"], abs=1e-9)
        assert own["arm_effort"] == pytest.approx(record["arm_effort"], abs=1e-9)
        assert own["pitch_effort"] == pytest.approx(record["pitch_effort"], abs=0.05)
        pressed += record["lift_effort"] < -1.0  # the press: the motor pushes down past its feed-forward
    assert pressed > 0
