"""StretchBodyDriver over the fake stretch_body (tests/fake_stretch_body): the conformance suite,
the skills end to end, the efforts, stretch_body's sys.exit, a lost connection, the models, the
lazy import, and the fake's signatures against the real wheel's."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import skills
from robot_io import DriverError, RobotConnectionError
from robot_io.util.config import ConfigError
from robot_io.sim import MockConfig, MockStretch
from conformance import CHECKS, run_conformance
from robot_io.sim import judge_cover, judge_grasp
from robot_io.stretch import (
    LegacyForceModel,
    StretchBodyConfig,
    StretchBodyDriver,
    StretchBodyError,
    authors_efforts,
    fleet_directory,
    legacy_force_n,
)
from skills.harness.trials import TrialSettings, make_robot, run_skill
from robot_io.sim import judge

from fake_stretch import FAKE, SimClock, driver_around, fake, started_robot  # noqa: F401 - fake is a fixture

TESTS = Path(__file__).parent
REPO = TESTS.parent


# ------------------------------------------------------------------------------ conformance
@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
def test_the_driver_over_the_fake_conforms(fake, check) -> None:
    with driver_around(started_robot(fake)) as robot:
        check(robot)


def test_run_conformance_passes_every_check(fake) -> None:
    results = run_conformance(lambda: driver_around(started_robot(fake)))
    assert [r.name for r in results] == [c.__name__ for c in CHECKS]
    assert all(r.passed for r in results), [r for r in results if not r.passed]


def test_commands_go_through_stretch_body_and_push_command(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    driver.move_to("lift", 0.9)
    assert robot.lift._queued is None  # queued by lift.move_to, sent by robot.push_command()
    driver.sleep(0.2)
    assert driver.get_status().is_moving("lift")
    robot.lift.move_to(0.8)  # a command queued but never pushed does nothing
    driver.wait_until_stopped(timeout=5.0)
    assert driver.get_status().position("lift") == pytest.approx(0.9, abs=1e-6)


# ------------------------------------------------------------------------------ skills
def test_grasp_and_cover_run_end_to_end_on_the_fake(fake) -> None:
    sim = MockStretch(seed=0)
    driver = driver_around(started_robot(fake, mock=sim))
    res = skills.grasp_blanket(driver, threshold=3.0)
    assert res.success and res.reason == "done", (res.reason, res.metrics)
    assert judge_grasp(sim).success
    res = skills.cover_manikin(driver, threshold=2.5)
    assert res.success and res.reason == "done", (res.reason, res.metrics)
    assert judge_cover(sim).success


def test_a_cleaning_trial_runs_end_to_end_on_the_fake(fake) -> None:
    sim = make_robot("forearm", 0, TrialSettings())
    driver = driver_around(started_robot(fake, mock=sim))
    res = run_skill("forearm", sim, driver=driver)
    verdict = judge("forearm", sim)
    assert res.success, (res.reason, res.metrics)
    assert verdict.success, verdict.to_dict()


# ------------------------------------------------------------------------------ efforts
def test_the_pre_034_force_against_hand_computed_values() -> None:
    lift = LegacyForceModel(force_n_per_a=75.0, i_feedforward_a=0.54)  # RE1 lift
    arm = LegacyForceModel(force_n_per_a=55.9, i_feedforward_a=0.0)
    assert legacy_force_n(0.54, lift) == pytest.approx(0.0)
    assert legacy_force_n(1.0, lift) == pytest.approx(75.0 * 0.46)  # 34.5 N
    assert legacy_force_n(-0.2, lift) == pytest.approx(-55.5)
    assert legacy_force_n(0.5, arm) == pytest.approx(27.95)
    assert LegacyForceModel.from_params({"force_N_per_A": 75.0, "i_feedforward": 1.2}, 1.0) == LegacyForceModel(75.0, 1.2)
    assert LegacyForceModel.from_params({"i_feedforward": 0}, 55.9) == LegacyForceModel(55.9, 0.0)


def test_status_efforts_and_forces_come_from_stretch_bodys_paths(fake) -> None:
    robot = started_robot(fake, mock=MockStretch(seed=0, lift=0.95, config=MockConfig(effort_noise_pct=0.0)))
    driver = driver_around(robot)
    status = driver.get_status()
    raw = robot.get_status()
    assert status.efforts["lift_effort"] == pytest.approx(raw["lift"]["motor"]["effort_pct"])
    assert status.efforts["arm_effort"] == pytest.approx(raw["arm"]["motor"]["effort_pct"])
    for effort, joint in (("roll_effort", "wrist_roll"), ("pitch_effort", "wrist_pitch"),
                          ("yaw_effort", "wrist_yaw"), ("gripper_effort", "stretch_gripper")):
        assert status.efforts[effort] == pytest.approx(raw["end_of_arm"][joint]["effort"])
    lift_a = raw["lift"]["motor"]["current"]
    assert status.extra["lift_force_N"] == pytest.approx(75.0 * (lift_a - 1.2))
    assert status.extra["arm_force_N"] == pytest.approx(55.9 * raw["arm"]["motor"]["current"])
    # a static SE3 lift holds its feed-forward current: about +27 % and about 0 N
    assert status.efforts["lift_effort"] == pytest.approx(100 * 1.2 / 4.4, abs=2.5)
    assert abs(status.extra["lift_force_N"]) < 10.0


def test_authors_efforts_read_the_pitch_at_the_2022_scale() -> None:
    status = {
        "lift": {"motor": {"current": 1.0}},
        "arm": {"motor": {"current": -0.5}},
        "end_of_arm": {"wrist_roll": {"effort": 1.5}, "wrist_yaw": {"effort": -2.0},
                       "wrist_pitch": {"effort": 5.0, "effort_ticks": 102.4},
                       "stretch_gripper": {"effort": -40.0}},
    }
    models = {"lift": LegacyForceModel(75.0, 0.54), "arm": LegacyForceModel(55.9, 0.0)}
    assert authors_efforts(status, models) == pytest.approx({
        "lift_effort": 34.5, "arm_effort": -27.95, "roll_effort": 1.5, "pitch_effort": 10.0,
        "yaw_effort": -2.0, "gripper_effort": -40.0})


# ------------------------------------------------------------------------------ models
@pytest.mark.parametrize("model, name, i_ff", [("SE3", "SE3", 1.2), ("RE2", "RE2V0", 1.2), ("RE1", "RE1V0", 0.54)])
def test_the_model_comes_from_the_robots_params(fake, model, name, i_ff) -> None:
    robot = started_robot(fake, model=model, mock_kwargs={
        "seed": 0, "lift": 0.95, "config": MockConfig(model=model, effort_noise_pct=0.0)})
    assert robot.params["model_name"] == name
    driver = driver_around(robot)
    assert driver.model_name == model
    assert driver.kinematics.urdf.name.startswith(f"stretch_description_{name}_")  # that model's URDF
    assert set(driver.joint_specs) == set(robot._fake.sim.joint_specs)
    status = driver.get_status()
    assert status.extra["lift_force_N"] == pytest.approx(75.0 * (robot.get_status()["lift"]["motor"]["current"] - i_ff))
    driver.move_by("wrist_pitch", 0.1)
    assert driver.wait_until_stopped(timeout=5.0)


def test_an_unknown_model_or_a_wrist_without_pitch_is_refused(fake) -> None:
    robot = started_robot(fake)
    robot.params["model_name"] = "RE9"
    with pytest.raises(DriverError, match="unsupported Stretch model 'RE9'"):
        driver_around(robot)
    robot = started_robot(fake, model="RE1", tool="tool_stretch_gripper")
    with pytest.raises(DriverError, match="has no wrist_pitch, wrist_roll.*dexterous wrist"):
        driver_around(robot)


def test_a_robot_not_started_or_not_homed_is_refused(fake) -> None:
    import stretch_body.robot

    with pytest.raises(DriverError, match=r"status\['end_of_arm'\] is empty: call robot.startup\(\)"):
        driver_around(stretch_body.robot.Robot())
    with pytest.raises(DriverError, match="not homed: run stretch_robot_home.py"):
        driver_around(started_robot(fake, homed=False))


# ------------------------------------------------------------------------------ opening, sys.exit
def test_open_starts_the_robot_and_close_stops_it(fake) -> None:
    driver = StretchBodyDriver.open()
    assert driver.robot._fake.started
    assert driver.get_status().position("lift") == pytest.approx(0.95)
    driver.close()
    assert not driver.robot._fake.started
    driver.close()  # idempotent


def test_a_shared_robot_is_not_stopped_by_the_driver(fake) -> None:
    robot = started_robot(fake)
    with driver_around(robot) as driver:
        driver.move_by("arm", 0.02)
    assert robot._fake.started  # the user's robot object stays up for other code
    assert robot.get_status()["arm"]["pos"] == pytest.approx(0.3, abs=0.02)


@pytest.mark.parametrize("missing, message", [
    ("HELLO_FLEET_PATH", "HELLO_FLEET_PATH is not set"),
    ("HELLO_FLEET_ID", "HELLO_FLEET_ID is not set"),
    ("dir", "calibration directory .* does not exist"),
    ("stretch_user_params.yaml", "stretch_user_params.yaml is missing"),
])
def test_a_missing_fleet_setting_is_named_before_stretch_body_is_imported(fake, monkeypatch, missing, message) -> None:
    fleet = Path(os.environ["HELLO_FLEET_PATH"]) / os.environ["HELLO_FLEET_ID"]
    if missing.startswith("HELLO_"):
        monkeypatch.delenv(missing)
    elif missing == "dir":
        monkeypatch.setenv("HELLO_FLEET_ID", "stretch-se3-9999")
    else:
        (fleet / missing).unlink()
    with pytest.raises(RobotConnectionError, match=message):
        StretchBodyDriver.open()
    assert "stretch_body.robot" not in sys.modules


def test_fleet_directory_returns_the_checked_directory(tmp_path) -> None:
    (tmp_path / "r1").mkdir()
    for name in ("stretch_configuration_params.yaml", "stretch_user_params.yaml"):
        (tmp_path / "r1" / name).write_text("")
    assert fleet_directory({"HELLO_FLEET_PATH": str(tmp_path), "HELLO_FLEET_ID": "r1"}) == tmp_path / "r1"


def test_sys_exit_while_importing_becomes_a_clear_error(fake) -> None:
    fake.configure(import_exit=True)
    with pytest.raises(RobotConnectionError, match=r"stretch_body exited \(sys.exit\(1\)\) while loading"):
        StretchBodyDriver.open()


def test_sys_exit_in_startup_becomes_a_clear_error(fake) -> None:
    fake.configure(startup_exit=True)
    with pytest.raises(RobotConnectionError, match=r"sys.exit\(1\)\) in Robot.startup"):
        StretchBodyDriver.open()


def test_a_failed_startup_is_a_clear_error(fake) -> None:
    fake.configure(startup_result=False)
    with pytest.raises(RobotConnectionError, match="Robot.startup\\(\\) failed: another process may hold the robot"):
        StretchBodyDriver.open()


def test_sys_exit_in_a_motion_call_stops_the_robot_and_raises(fake, monkeypatch) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    driver.set_velocity("lift", 0.05)
    driver.sleep(0.3)
    real_move_to = robot.arm.move_to
    # what an RE1 with out-of-date contact parameters does inside move_to
    monkeypatch.setattr(robot.arm, "move_to", lambda x_m, **kw: real_move_to(x_m, contact_thresh_pos_N=40.0, **kw))
    with pytest.raises(StretchBodyError, match=r"sys.exit\(1\)\) in arm.move_to.*RE1_migrate_contacts"):
        driver.move_to("arm", 0.35)
    driver.sleep(0.5)
    assert not driver.get_status().is_moving()


# ------------------------------------------------------------------------------ lost connection
def test_a_status_that_raises_stops_the_robot_and_raises(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    driver.set_velocity("arm", 0.05)
    driver.sleep(0.2)
    robot._fake.disconnect()
    with pytest.raises(RobotConnectionError, match="lost the connection.*get_status\\(\\) raised OSError"):
        driver.get_status()
    sim = robot._fake.sim
    sim.sleep(1.0)
    assert not sim.get_status().is_moving()  # the stop went out although the status did not come in


def test_a_stale_status_stops_the_robot_and_raises(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    driver.set_velocity("lift", 0.05)
    driver.sleep(0.2)
    robot._fake.stall_status()  # stretch_body's status thread stops: the timestamps freeze
    t0 = driver.now()
    with pytest.raises(RobotConnectionError, match=r"lost the connection.*lift status has not changed for 0.6"):
        while driver.now() - t0 < 2.0:
            driver.get_status()
            driver.sleep(0.1)
    assert driver.now() - t0 == pytest.approx(0.6)  # the first read more than 0.5 s after the freeze
    sim = robot._fake.sim
    sim.sleep(1.0)
    assert not sim.get_status().is_moving()


def test_stale_after_s_comes_from_a_yaml_config(fake, tmp_path) -> None:
    path = tmp_path / "stretch.yaml"
    path.write_text("stale_after_s: 0.3\n", encoding="utf-8")
    config = StretchBodyConfig.from_yaml(path)
    assert config == StretchBodyConfig(stale_after_s=0.3)
    robot = started_robot(fake)
    driver = driver_around(robot, config=config)
    robot._fake.stall_status()
    t0 = driver.now()
    with pytest.raises(RobotConnectionError, match=r"lift status has not changed for 0.4.*limit 0.3 s"):
        while driver.now() - t0 < 2.0:
            driver.get_status()
            driver.sleep(0.1)


@pytest.mark.parametrize("name", ["stale_after_s", "runstop_confirm_s", "settle_s", "target_tolerance", "still_speed"])
def test_a_bad_stretch_body_setting_is_refused_naming_it(name) -> None:
    with pytest.raises(ValueError, match=rf"StretchBodyConfig\.{name} must be > 0, got 0"):
        StretchBodyConfig(**{name: 0.0})
    with pytest.raises(ConfigError, match=rf"StretchBodyConfig\.{name}: expected a finite float.*got nan"):
        StretchBodyConfig(**{name: float("nan")})
    with pytest.raises(ConfigError, match=rf"StretchBodyConfig\.{name}: expected a finite float.*got 'fast'"):
        StretchBodyConfig.from_dict({name: "fast"})


def test_the_run_stop_is_read_from_the_pimu(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    robot.pimu.runstop_event_trigger()  # the button (or other code) engages it
    robot.push_command()
    assert driver.runstopped and driver.get_status().runstop
    assert robot.get_status()["pimu"]["runstop_event"]
    driver.reset_runstop()
    assert not robot.get_status()["pimu"]["runstop_event"]


def test_no_camera_is_a_clear_error(fake) -> None:
    driver = StretchBodyDriver(started_robot(fake))
    with pytest.raises(DriverError, match="no camera"):
        driver.get_frame()
    assert driver.wrench_sensor is None


# ------------------------------------------------------------------------------ lazy import
def test_importing_robot_io_does_not_import_stretch_body() -> None:
    code = ("import sys, robot_io, robot_io.stretch, skills, controllers; "
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'stretch_body')))")
    out = subprocess.run([sys.executable, "-c", "import json; " + code], capture_output=True, text=True,
                         cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)}, check=True)
    assert json.loads(out.stdout) == []


# ------------------------------------------------------------------------------ the real wheel
def test_the_fakes_signatures_and_status_layout_match_the_real_wheel(tmp_path) -> None:
    """Runs tests/real_stretch_body_probe.py in a subprocess (the real package, its hardware
    imports stubbed) and compares what it reports with the fake's."""
    env = {k: v for k, v in os.environ.items() if k not in ("HELLO_FLEET_PATH", "HELLO_FLEET_ID")}
    env["PYTHONPATH"] = str(REPO)
    probe = TESTS / "real_stretch_body_probe.py"
    real = subprocess.run([sys.executable, str(probe), "--real", str(tmp_path / "real")], capture_output=True,
                          text=True, cwd=tmp_path, env=env)
    if real.returncode == 3:
        pytest.skip(real.stdout.strip() or "the real stretch_body wheel is not installed")
    assert real.returncode == 0, real.stderr[-3000:]
    env["PYTHONPATH"] = os.pathsep.join([str(FAKE), str(REPO)])
    fake_out = subprocess.run([sys.executable, str(probe), "--fake", str(tmp_path / "fake")], capture_output=True,
                              text=True, cwd=tmp_path, env=env)
    assert fake_out.returncode == 0, fake_out.stderr[-3000:]
    r, f = json.loads(real.stdout), json.loads(fake_out.stdout)
    assert f["origin"].startswith(str(FAKE)) and not r["origin"].startswith(str(FAKE))
    assert f["signatures"] == r["signatures"]
    assert f["status_keys"] == r["status_keys"]
    # every public method the fake gives a class the driver touches exists in the real wheel with
    # the same signature (the fake invents no API and no argument)
    fake_methods, real_methods = f["public_methods"], r["public_methods"]
    invented = sorted(set(fake_methods) - set(real_methods))
    assert not invented, f"the fake has methods the real stretch_body lacks: {invented}"
    differ = {k: (fake_methods[k], real_methods[k]) for k in fake_methods if fake_methods[k] != real_methods[k]}
    assert not differ, f"fake vs real signatures: {differ}"


# ------------------------------------------------------------------------------ the real wheel's behaviour
def test_stop_halts_a_moving_wrist_joint_which_a_zero_step_does_not(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    sim = robot._fake.sim
    # the fake mirrors DynamixelHelloXL430.move_by: a zero step leaves a yaw move running
    driver.move_to("wrist_yaw", 3.5, speed=1.0)
    driver.sleep(0.3)
    robot.end_of_arm.move_by("wrist_yaw", 0.0)
    driver.sleep(0.3)
    assert sim.get_status().is_moving("wrist_yaw")
    driver.stop()  # quick_stop
    at_stop = sim.get_status().position("wrist_yaw")
    driver.sleep(1.0)
    assert sim.get_status().position("wrist_yaw") == pytest.approx(at_stop, abs=0.15)
    assert sim.get_status().position("wrist_yaw") < 3.0
    assert not driver.get_status().is_moving("wrist_yaw")
    # a servo in velocity mode: quick_stop keeps its goal velocity, the driver's move_to holds it
    driver.set_velocity("wrist_roll", 0.5)
    driver.sleep(0.3)
    driver.stop()
    driver.sleep(0.3)
    held = sim.get_status().position("wrist_roll")
    driver.sleep(1.0)
    assert sim.get_status().position("wrist_roll") == pytest.approx(held, abs=1e-3)
    assert not robot.end_of_arm.get_joint("wrist_roll").in_vel_mode


def test_base_theta_is_unwrapped_and_turns_the_short_way(fake) -> None:
    robot = started_robot(fake, mock_kwargs={"seed": 0, "lift": 0.95, "base_theta": 6.2 - 2 * 3.141592653589793})
    driver = driver_around(robot)
    assert robot.get_status()["base"]["theta"] == pytest.approx(6.2)  # stretch_body wraps to [0, 2π)
    assert driver.get_status().position("base_theta") == pytest.approx(6.2 - 2 * 3.141592653589793)
    driver.move_to("base_theta", 0.1)
    assert driver.wait_until_stopped(timeout=10.0)
    sim_theta = robot._fake.sim.get_status().position("base_theta")
    assert sim_theta == pytest.approx(0.1, abs=0.01)  # +0.18 rad, not -6.1
    assert robot.get_status()["base"]["theta"] == pytest.approx(0.1, abs=0.01)
    driver.set_velocity("base_theta", 1.0)
    driver.sleep(7.0)  # more than a turn
    driver.stop()
    driver.wait_until_stopped(timeout=5.0)
    theta = driver.get_status().position("base_theta")
    assert theta > 6.5 and theta == pytest.approx(robot._fake.sim.get_status().position("base_theta"), abs=1e-6)
    assert 0.0 <= robot.get_status()["base"]["theta"] < 6.3


def test_base_translation_and_rotation_never_replace_each_other(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    sim = robot._fake.sim
    # the fake mirrors Base: both wheels take one command, the later replaces the earlier
    robot.base.set_translate_velocity(0.05)
    robot.push_command()
    robot.base.set_rotational_velocity(0.2)
    robot.push_command()
    driver.sleep(0.5)
    assert sim.get_status().velocity("base_x") == pytest.approx(0.0) and sim.get_status().is_moving("base_theta")
    driver.stop()
    driver.wait_until_stopped(timeout=5.0)
    # position commands: refused while the other base joint moves
    driver.move_by("base_x", 0.1)
    with pytest.raises(DriverError, match="base_x is still moving.*one command"):
        driver.move_by("base_theta", 0.2)
    assert driver.wait_until_stopped(timeout=5.0)
    driver.move_by("base_theta", 0.2)  # once it stopped, fine
    assert driver.wait_until_stopped(timeout=5.0)
    # velocities: composed with Base.set_velocity
    driver.set_velocity("base_x", 0.05)
    driver.set_velocity("base_theta", 0.2)
    driver.sleep(1.0)
    s = sim.get_status()
    assert s.velocity("base_x") == pytest.approx(0.05, abs=1e-3) and s.velocity("base_theta") == pytest.approx(0.2, abs=1e-3)
    with pytest.raises(DriverError, match="base_theta is still moving"):
        driver.move_by("base_x", 0.1)
    driver.stop()
    assert driver.wait_until_stopped(timeout=5.0)


def test_reset_runstop_waits_until_every_joint_accepts_commands(fake) -> None:
    robot = started_robot(fake)
    sim = robot._fake.sim
    # the fake mirrors the sentry: right after the pimu's reset a servo command is dropped
    robot.pimu.runstop_event_trigger()
    robot.push_command()
    robot.pimu.runstop_event_reset()
    robot.push_command()
    yaw = sim.get_status().position("wrist_yaw")
    robot.end_of_arm.move_to("wrist_yaw", yaw + 0.5)
    sim.sleep(0.5)
    assert sim.get_status().position("wrist_yaw") == pytest.approx(yaw)
    driver = driver_around(robot)
    driver.runstop()
    t0 = driver.now()
    driver.reset_runstop()
    assert driver.now() - t0 >= fake.SENTRY_RELEASE_S - 1e-9
    driver.move_by("wrist_yaw", 0.3)
    driver.move_by("lift", -0.05)
    assert driver.wait_until_stopped(timeout=5.0)
    assert sim.get_status().position("wrist_yaw") == pytest.approx(yaw + 0.3, abs=0.02)
    assert sim.get_status().position("lift") == pytest.approx(0.9, abs=0.01)


def test_a_joint_that_lost_its_homing_refuses_commands(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    robot.lift.motor.status["pos_calibrated"] = False  # e.g. the lift's board rebooted
    robot.lift.move_to(0.5)  # the fake mirrors PrismaticJoint.move_to: dropped
    robot.push_command()
    driver.sleep(0.3)
    assert not driver.get_status().is_moving("lift")
    with pytest.raises(DriverError, match="lift is not homed"):
        driver.move_to("lift", 0.5)
    robot.end_of_arm.get_joint("wrist_pitch").is_calibrated = False
    with pytest.raises(DriverError, match="wrist_pitch is not homed"):
        driver.move_by("wrist_pitch", 0.1)
    assert not robot.is_homed()
    driver.move_by("arm", 0.02)  # the others still move
    assert driver.wait_until_stopped(timeout=5.0)


@pytest.mark.parametrize("model, upper", [("SE3", 100.0), ("RE2", 53.91), ("RE1", 53.91)])
def test_ranges_and_effort_constants_come_from_the_models_params(fake, model, upper) -> None:
    from robot_io.specs import EFFORT_CONSTANTS

    robot = started_robot(fake, model=model, mock_kwargs={"seed": 0, "lift": 0.95, "config": MockConfig(model=model)})
    driver = driver_around(robot)
    assert driver.spec("gripper").upper == pytest.approx(upper, abs=0.01)  # StretchGripper's range_t
    assert driver.effort_constants == EFFORT_CONSTANTS[model]
    driver.open_gripper()
    assert driver.wait_until_stopped(timeout=5.0)
    assert driver.get_status().position("gripper") == pytest.approx(upper, abs=0.5)


def test_effort_to_joint_force_takes_the_models_constants() -> None:
    from robot_io.specs import EFFORT_CONSTANTS, effort_to_joint_force, joint_force_to_effort

    re1 = EFFORT_CONSTANTS["RE1"]
    assert (re1.lift_i_max_a, re1.lift_i_feedforward_a) == (3.2, 0.54)
    assert effort_to_joint_force("lift", 20.0, re1) == pytest.approx(75.0 * (0.54 - 0.2 * 3.2))
    assert effort_to_joint_force("arm", -10.0, re1) == pytest.approx(55.9 * 0.1 * 3.2)
    assert effort_to_joint_force("lift", 20.0) == pytest.approx(75.0 * (1.2 - 0.2 * 4.4))  # SE3 by default
    assert joint_force_to_effort("lift", effort_to_joint_force("lift", 20.0, re1), re1) == pytest.approx(20.0)


def test_a_squeezing_gripper_reports_no_negative_aperture(fake) -> None:
    robot = started_robot(fake)
    driver = driver_around(robot)
    driver.move_to("gripper", -50.0)
    driver.wait_until_stopped(timeout=5.0)
    raw = robot.get_status()["end_of_arm"]["stretch_gripper"]["gripper_conversion"]["aperture_m"]
    assert raw < 0.0  # GripperConversion is linear in pct
    assert driver.get_status().gripper_aperture_m == 0.0
