"""vfts-synth: synthetic sessions in the authors' layout, read back by the dataset reader."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from estimator.data.layout import read_robot_state
from estimator.data.index import scan_dataset
from estimator.data.splits import split_by_folder
from estimator.synthetic.config import SynthConfig
from estimator.synthetic.generate import generate_dataset
from estimator.cli.synth import main
from robot_io.sim.backgrounds import ENVIRONMENTS

TRAIN, TEST = ENVIRONMENTS[0], ENVIRONMENTS[-1]


def _config(**kw) -> SynthConfig:
    base = dict(train_environments=(TRAIN,), test_environments=(TEST,), sessions_per_environment=1,
                session_seconds=6.0, seed=3)
    base.update(kw)
    return SynthConfig(**base)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> tuple[Path, dict]:
    root = tmp_path_factory.mktemp("synth")
    reports = generate_dataset(root, _config())
    return root, reports


def test_sessions_read_back_with_every_sample_paired(dataset) -> None:
    root, reports = dataset
    for split in ("train", "test"):
        index = scan_dataset(root, split)
        n_files = {k: len(list((root / split).glob(f"*/{k}/*"))) for k in ("cam", "ft", "robot_state")}
        assert len(index) == n_files["cam"] == n_files["ft"] == n_files["robot_state"] == reports[split].samples
        assert reports[split].samples >= 6.0 * 30 - 2  # every camera frame of the session
    splits = split_by_folder(root, val_fraction=0.0)
    assert len(splits.test) == reports["test"].samples
    # whole environments are held out: the test split's sessions are all of the test environment
    assert {p.name.rsplit("_", 2)[0] for p in (root / "test").iterdir()} == {TEST}
    assert {p.name.rsplit("_", 2)[0] for p in (root / "train").iterdir()} == {TRAIN}


def test_the_robot_state_has_the_recorders_keys_and_the_wrench_stays_under_the_limit(dataset) -> None:
    root, reports = dataset
    state_file = sorted((root / "train").glob("*/robot_state/*.txt"))[10]
    state = read_robot_state(state_file)
    assert list(state) == ["lift_effort", "arm_effort", "roll_effort", "pitch_effort", "yaw_effort", "gripper_effort",
                           "x", "theta", "z", "y", "roll", "pitch", "yaw", "gripper"]
    assert all(np.isfinite(v) for v in state.values())
    w = np.array(reports["train"].wrenches + reports["test"].wrenches)
    f = np.linalg.norm(w[:, :3], axis=1)
    assert f.max() <= 25.0
    assert (f > 3.0).mean() > 0.1, "the protocol must press on things, not only move in free air"
    assert np.all(np.ptp(w, axis=0) > 0), "every wrench component must vary"
    stats = reports["train"].stats()
    assert set(stats["axes"]) == {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"} and stats["samples"] == reports["train"].samples
    assert "Fz" in reports["train"].format()


def test_the_same_seed_writes_the_same_data(dataset, tmp_path) -> None:
    root, _ = dataset
    again = tmp_path / "again"
    generate_dataset(again, _config())
    a = sorted((root / "train").glob("*/ft/*.npy"))
    b = sorted((again / "train").glob("*/ft/*.npy"))
    assert [p.name for p in a] == [p.name for p in b]
    assert all(np.array_equal(np.load(x), np.load(y)) for x, y in zip(a[::17], b[::17]))
    ia = sorted((root / "train").glob("*/cam/*.jpg"))[::23]
    ib = sorted((again / "train").glob("*/cam/*.jpg"))[::23]
    assert all(x.read_bytes() == y.read_bytes() for x, y in zip(ia, ib))


def test_nothing_is_overwritten_and_bad_settings_are_named(dataset) -> None:
    root, _ = dataset
    with pytest.raises(FileExistsError, match="exists already"):
        generate_dataset(root, _config())
    with pytest.raises(ValueError, match="unknown environment"):
        SynthConfig(test_environments=("moon",))
    with pytest.raises(ValueError, match="both train and test"):
        SynthConfig(train_environments=(TRAIN,), test_environments=(TRAIN,))
    with pytest.raises(ValueError, match="gripper"):
        SynthConfig(gripper="hydraulic")
    with pytest.raises(ValueError, match="colour"):
        SynthConfig.from_dict({"colour": "red"})
    with pytest.raises(ValueError, match="session_seconds"):
        SynthConfig(session_seconds=0)


def test_a_randomized_background_trains_only_when_named() -> None:
    assert "patterned" not in SynthConfig().train_environments
    cfg = SynthConfig(train_environments=("bed_sheets", "patterned"))
    assert cfg.train_environments == ("bed_sheets", "patterned") and "patterned" not in cfg.test_environments
    with pytest.raises(ValueError, match="unknown environment"):
        SynthConfig(train_environments=("bed_sheets", "patternd"))


def test_the_cli_writes_a_report(tmp_path, capsys) -> None:
    out = tmp_path / "cli"
    code = main(["--out", str(out), "--seconds", "2", "--sessions", "1", "--gripper", "pneumatic",
                 "--train-environments", TRAIN, "--test-environments", TEST])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert report["splits"]["train"]["samples"] > 50 and report["config"]["gripper"] == "pneumatic"
    captured = capsys.readouterr()
    assert "samples/min" in captured.out
    # stderr is no terminal here: the progress bar is not drawn, no \r frames of it are left
    assert "\r" not in captured.out + captured.err and captured.err == ""
    assert main(["--out", str(out), "--seconds", "2"]) == 2  # exists: refused, nothing overwritten


def test_the_cli_answers_a_mistake_in_one_line_before_writing_anything(tmp_path, capsys) -> None:
    """A root that is a file or cannot be made, a negative seed, a missing or bad config file:
    one line ``vfts-synth: ...`` on stderr, status 2, no traceback and no sample written."""
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "list.yaml").write_text("- 1\n")
    quick = ["--seconds", "1", "--sessions", "1", "--train-environments", TRAIN, "--test-environments", TEST]
    cases = [
        (["--out", str(tmp_path / "a_file")], f"dataset root {tmp_path / 'a_file'} is a file, not a folder"),
        (["--out", str(tmp_path / "a_file" / "d")], f"dataset root {tmp_path / 'a_file' / 'd'} cannot be created: "
                                                    "Not a directory"),
        (["--out", str(tmp_path / "d"), "--seed", "-1"], "SynthConfig.seed must be an int >= 0, got -1"),
        (["--out", str(tmp_path / "d"), "--config", str(tmp_path / "none.yaml")],
         f"SynthConfig file not found: {str(tmp_path / 'none.yaml')!r}"),
        (["--out", str(tmp_path / "d"), "--config", str(tmp_path / "list.yaml")],
         f"SynthConfig file {str(tmp_path / 'list.yaml')!r} must hold a mapping"),
    ]
    for argv, message in cases:
        with pytest.raises(SystemExit) as exc:
            raise SystemExit(main(argv + quick))
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith(f"vfts-synth: {message}") and err.count("\n") == 1, err
    assert not (tmp_path / "d").exists()


def test_a_press_past_the_guard_backs_off_and_abandons_the_episode(tmp_path) -> None:
    from estimator.synthetic.report import SplitReport
    from estimator.synthetic.session import Session, TooHard
    from robot_io.sim import MockStretch

    robot = MockStretch(seed=0)
    session = Session(tmp_path / "s", robot, 1.7e9, 30.0, 25.0, 95, SplitReport("train"), None)
    robot.set_velocity("lift", -0.03)  # straight into the bed, as a careless episode would
    with pytest.raises(TooHard):
        for _ in range(600):
            session.step()
    f = [float(np.linalg.norm(w[:3])) for w in session.report.wrenches]
    assert max(f) <= 25.0 and f[-1] < 10.0  # it stopped, raised the lift, and recorded all of it


def test_the_wipe_episode_presses_a_held_cloth_on_a_limb_and_slides_along_it(tmp_path) -> None:
    """The cleaning skill's contact (a held cloth pointed down, a few N, sliding) is in the data."""
    reports = generate_dataset(tmp_path, _config(session_seconds=25.0, episode_weights={"wipe_limb": 1.0}))
    root = tmp_path / "train"
    w = np.array(reports["train"].wrenches)
    states = [read_robot_state(p) for p in sorted(root.glob("*/robot_state/*.txt"))]
    pitch = np.array([s["pitch"] for s in states])
    x = np.array([s["x"] for s in states])
    grip = np.array([s["gripper_effort"] for s in states])
    down = pitch < -1.2
    assert down.mean() > 0.5, "the cloth points straight down for most of the session"
    # in free air at one pitch the sensor reads a constant (the weight's change since the level
    # pose): contact is where the reading departs from it
    free = np.median(w[down], axis=0)
    pressing = down & (np.linalg.norm(w[:, :3] - free[:3], axis=1) > 1.5)
    assert pressing.mean() > 0.2, "much of a wiping session is spent pressing on the limb"
    assert np.ptp(x[pressing]) > 0.05, "the base slides the cloth along the limb while pressing"
    assert np.all(grip[pressing] < -20), "the cloth is held (the gripper squeezes) while wiping"


def test_rooms_per_session_shows_its_own_rooms_in_equal_spans(tmp_path) -> None:
    """Each of a session's rooms fills its share of the session; the rooms are the session's own
    (no other session draws them) and the same settings give the same frames."""
    from estimator.synthetic.generate import record_session
    from estimator.synthetic.report import SplitReport

    def corners(folder: Path) -> np.ndarray:  # the top-left background patch of every frame
        import cv2

        frames = sorted((folder / "cam").glob("*.jpg"))
        return np.array([cv2.imread(str(f))[4:100, 4:140].astype(float) for f in frames])

    def changes(patches: np.ndarray) -> np.ndarray:  # frames whose background differs from the last
        return np.flatnonzero(np.abs(np.diff(patches, axis=0)).mean(axis=(1, 2, 3)) > 8.0) + 1

    env = "kitchen"  # tiles: another room turns and scales the grid, so every pixel changes
    cfg = _config(train_environments=(env,), session_seconds=4.0, rooms_per_session=4)
    record_session(tmp_path / "a", env, cfg, 0, 3, SplitReport("train"))
    record_session(tmp_path / "b", env, cfg, 1, 3, SplitReport("train"))
    record_session(tmp_path / "one", env, _config(train_environments=(env,), session_seconds=4.0), 0, 3,
                   SplitReport("train"))
    a, b, one = corners(tmp_path / "a"), corners(tmp_path / "b"), corners(tmp_path / "one")
    jumps = changes(a)
    assert len(jumps) == 3 and np.all(np.abs(jumps - np.array([1, 2, 3]) * len(a) / 4) <= 2)
    assert len(changes(one)) == 0  # one room: the background never changes
    assert np.abs(a[0] - one[0]).mean() < 8.0  # the first room of session 0 is variant 1 either way
    firsts_a = [a[s + 1] for s in (0, *jumps)]
    firsts_b = [b[s + 1] for s in (0, *jumps)]
    assert min(np.abs(x - y).mean() for x in firsts_a for y in firsts_b) > 8.0  # session 1: other rooms
    record_session(tmp_path / "a2", env, cfg, 0, 3, SplitReport("train"))
    assert np.array_equal(corners(tmp_path / "a2"), a)
    with pytest.raises(ValueError, match="rooms_per_session"):
        _config(rooms_per_session=0)


def test_the_cover_pull_episode_pulls_taut_presses_and_lets_go_as_the_cover_skill_does(tmp_path) -> None:
    """The cover skill's contacts are in the data: a held blanket pulled taut (several N), then
    lowered onto the mattress and let go there, where the opening fingertips twist the wrist."""
    from estimator.synthetic.generate import record_session
    from estimator.synthetic.report import SplitReport

    config = SynthConfig(gripper="tendon", episode_weights={"cover_pull": 1.0}, session_seconds=18.0)
    twists, pulls = [], []
    for index in (1, 2):  # two sessions: the 20 % of episodes that skip the lowering cannot hide both
        report = SplitReport("train")
        record_session(tmp_path / f"s{index}", "bed_sheets", config, index, 0, report)
        w = np.array(report.wrenches)
        states = [read_robot_state(p) for p in sorted((tmp_path / f"s{index}").glob("robot_state/*.txt"))]
        grip = np.array([s["gripper_effort"] for s in states])
        force = np.linalg.norm(w[:, :3] - w[0, :3], axis=1)  # change since the still start
        pulls.append(float(force[grip < -20].max()))  # while the gripper squeezes the blanket
        twists.append(float(np.abs(w[:, 5]).max()))
        assert np.linalg.norm(w[:, :3], axis=1).max() <= 25.0
    assert max(pulls) > 5.0, f"a held blanket pulled taut: {pulls} N"
    assert max(twists) > 0.1, f"fingers opening on the mattress twist the wrist: {twists} N·m"


def test_the_robot_states_lift_effort_has_stretch_bodys_sign(tmp_path) -> None:
    """A synthetic robot state holds the lift's motor force in N as a real Stretch's recording
    does (docs/conventions.md): negative while the gripper presses down on the bed, minus the
    bed's upward push (the feed-forward carries the arm; effort noise 0.5 %: 1.65 N)."""
    from estimator.synthetic.report import SplitReport
    from estimator.synthetic.session import Session
    from robot_io.sim import MockStretch
    from robot_io.sim.mock import FINGERTIP_RADIUS_M

    # over the bare mattress (tests/test_sim_mock.py's press pose), fingertips 1 cm above it
    robot = MockStretch(seed=0, base_x=1.2, lift=0.9, arm=0.3, wrist_pitch=-1.57, gripper=0.0)
    q = robot.kinematics.configuration(robot.get_status().positions())
    tip = min(robot.kinematics.fk(q, f, "odom").translation[2] for f in ("fingertip_left", "fingertip_right"))
    robot.move_to("lift", 0.9 - (tip - robot.scene.bed_height - FINGERTIP_RADIUS_M) + 0.01)
    assert robot.wait_until_stopped(timeout=20)
    session = Session(tmp_path / "s", robot, robot.now(), 30.0, 25.0, 95, SplitReport("train"), None)
    robot.set_velocity("lift", -0.02)  # down onto the bed
    up: list[float] = []  # the bed's vertical push on the gripper at each written sample (N)
    while not up or up[-1] < 8.0:
        n = session.samples
        session.step()
        if session.samples > n:
            r = robot.kinematics.sensor_to_base(robot.get_status())
            up.append(float((r @ robot.true_contact_wrench()[:3])[2]))
        assert len(up) < 120, "never reached the bed"
    robot.stop()
    lift = np.array([read_robot_state(p)["lift_effort"] for p in sorted((tmp_path / "s" / "robot_state").glob("*.txt"))])
    fz = np.array(up)
    assert len(lift) == len(fz)
    assert np.all(lift[fz > 6.0] < 0.0) and np.abs(lift + fz).max() < 4 * 1.65
