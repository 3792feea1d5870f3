"""Failed estimates and drivers: each fault stops the robot with its own reason, under the force
limit, and a skill that fails in contact leaves the gripper out of contact."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import skills
from controllers import GuardedMoveConfig, SafetyConfig, SafetyMonitor, StopCondition, guarded_move
from controllers.effort_check import EffortCheckConfig, EffortCrossCheck
from controllers.plausibility import FrozenConfig, FrozenDetector
from controllers.retreat import back_off
from controllers.safety import BACKOFF_REASONS, SENSOR_FAULTS, StopReason
from robot_io import DriverError, RunstopError
from robot_io.sim import MockStretch, SimSensorConfig
from skills.harness.faults import FaultySource, inject_driver_fault
from skills.harness.fault_trials import EXPECTED, FAULTS, phase_windows, run_fault_trial

LIMIT_N = 25.0


@pytest.fixture(scope="module")
def grasp_windows() -> dict[str, tuple[float, float]]:
    return phase_windows("grasp", 0)


@pytest.fixture(scope="module")
def clean_windows() -> dict[str, tuple[float, float]]:
    return phase_windows("clean", 0)


# ------------------------------------------------------------------------- every fault, end to end
@pytest.mark.parametrize("fault", FAULTS)
@pytest.mark.parametrize("phase", ["approach", "contact"])
def test_each_fault_stops_grasp_with_its_reason_under_the_limit(fault: str, phase: str, grasp_windows) -> None:
    row = run_fault_trial("grasp", fault, phase, 0, grasp_windows)
    assert row.detected, (row.reason, row.detail)
    assert row.reason == EXPECTED[fault]
    # blind: the effort check waits until the load the estimate misses exceeds four standard
    # deviations of the estimate's error; at the paper's error (the default) that took 0.58 s
    # on the approach and 0.35 s in contact, past the 0.3 s that holds for every other fault.
    # The time is set by how fast the missed load builds, so it grew when the descent slowed
    # to 0.75 cm/s on the touch (0.48 s at 1 cm/s); the motion (4.2 mm) and the peak force
    # (8.6 N) it allows fell (4.5 mm, 9.2 N)
    assert row.stop_s is not None and row.stop_s <= (0.65 if fault == "blind" else 0.3)
    assert row.motion_mm is not None and row.motion_mm < 10.0
    assert row.peak_n < LIMIT_N
    if fault != "runstop":  # a run-stopped robot cannot move until a person releases it
        assert row.left_n < 1.0, "the gripper was left pressing"


@pytest.mark.parametrize("fault", ["frozen", "blind", "stream_lost", "driver_error"])
def test_a_wipe_that_fails_in_contact_lifts_the_cloth_off(fault: str, clean_windows) -> None:
    row = run_fault_trial("clean", fault, "contact", 0, clean_windows)
    assert row.detected and row.reason == EXPECTED[fault], (row.reason, row.detail)
    assert row.peak_n < LIMIT_N
    if fault != "blind":  # its detection time: the test below
        assert row.stop_s <= 0.35 and row.motion_mm < 10.0
    assert row.backed_off_mm == pytest.approx(30.0, abs=1.0)
    assert row.left_n < 0.5


def test_a_blind_estimate_during_a_wipe_is_caught_within_a_few_millimetres() -> None:
    """A blind estimate (it repeats the free-air reading) during a wipe: the controller, reading
    no force, presses on, and the effort check needs an unexplained load over four standard
    deviations of the estimate's error. An early release caught it (seed 0) only after 17.75 s
    and 370 mm of wiping; with the limb approached at 0.75 cm/s and the force regulated along
    the line's normal, seeds 0-11 are caught within 0.18-1.01 s and 1.4-11.1 mm (mean 5.1 mm),
    peak true force 9.0-17.5 N (with the approach a guarded move; before it, 0.20-0.95 s and
    1.7-13.7 mm, mean 5.4 mm, over the same seeds). The 0.35 s of the other faults holds for a
    few seeds only."""
    motion = []
    for seed in range(6):
        row = run_fault_trial("clean", "blind", "contact", seed, phase_windows("clean", seed))
        assert row.detected and row.reason == "effort_mismatch", (seed, row.reason)
        assert row.stop_s is not None and row.stop_s <= 1.0, (seed, row.stop_s)
        assert row.motion_mm is not None and row.motion_mm < 12.0 and row.peak_n < LIMIT_N, (seed, row)
        motion.append(row.motion_mm)
    assert float(np.mean(motion)) < 7.0, motion


def test_the_issue_case_a_frozen_source_no_longer_drives_into_the_bed() -> None:
    """The reported failure: a source that repeats one plausible value with fresh timestamps.
    Before, grasp_blanket descended its whole 30 cm and pressed with ~280 N."""
    robot = MockStretch(seed=0)
    peak = [0.0]
    robot.add_observer(lambda r: peak.__setitem__(0, max(peak[0], float(np.linalg.norm(r.contact_wrench()[:3])))))
    res = skills.grasp_blanket(robot, sensor=FaultySource(robot.wrench_sensor, robot.now, "frozen", at=1.0))
    assert not res.success and res.reason == "frozen_estimate"
    assert peak[0] < 1.0 and res.metrics["backed_off_m"] == pytest.approx(0.03, abs=1e-3)
    assert json.loads(res.to_json())["reason"] == "frozen_estimate"


def test_no_estimate_means_no_motion_and_is_told_apart_from_old() -> None:
    for skill in (skills.grasp_blanket, skills.cover_manikin):
        robot = MockStretch(seed=0)
        if skill is skills.cover_manikin:
            robot.hand_blanket()
        before = robot.get_status().positions()
        res = skill(robot, sensor=FaultySource(robot.wrench_sensor, robot.now, "no_estimate", at=0.0))
        assert res.reason == "no_estimate" and res.duration <= 1.1
        assert robot.get_status().positions() == before
    # a source that delivered once and then only old estimates: stale, not "never"
    robot = MockStretch(seed=0)
    robot.sleep(0.3)
    robot.wrench_sensor.fail()
    robot.sleep(0.5)
    before = robot.get_status().positions()
    res = skills.grasp_blanket(robot)
    assert res.reason == "stale_estimate" and robot.get_status().positions() == before


def test_a_permanent_driver_failure_is_reported_with_the_failed_back_off() -> None:
    robot = inject_driver_fault(MockStretch(seed=0), "driver_error", at=3.0, count=None)
    res = skills.grasp_blanket(robot)
    assert res.reason == "driver_error" and not res.success
    assert "backing off failed" in res.metrics.get("backoff_detail", "")


# ------------------------------------------------------------------------- the pieces
def test_frozen_detector_needs_the_window_and_ignores_a_noiseless_source() -> None:
    det = FrozenDetector(FrozenConfig(window=0.06))
    std = np.full(6, 0.5)
    assert det.update(0.0, 1, np.ones(6), std) is None
    assert det.update(1 / 30, 2, np.ones(6), std) is None
    assert det.update(1 / 30, 2, np.ones(6), std) is None  # a re-read of the same estimate adds nothing
    assert "frozen" in det.update(2 / 30, 3, np.ones(6), std)
    det.reset()
    quiet = np.full(6, 1e-5)  # a noiseless simulation cannot be judged
    assert all(det.update(k / 30, k, np.ones(6), quiet) is None for k in range(10))
    rng = np.random.default_rng(0)
    live = FrozenDetector(FrozenConfig(spread=0.05, spread_window=0.3))
    assert all(live.update(k / 30, k, rng.normal(size=6), np.ones(6)) is None for k in range(300))
    still = FrozenDetector(FrozenConfig(spread=0.05, spread_window=0.3))
    hits = [still.update(k / 30, k, 1e-3 * rng.normal(size=6), np.ones(6)) for k in range(12)]
    assert hits[-1] is not None and all(h is None for h in hits[:9])


def test_effort_check_fires_on_an_unexplained_load_only() -> None:
    robot = MockStretch(seed=0, config=replace(MockStretch(seed=0).config, effort_noise_pct=0.0))
    check = EffortCrossCheck(robot.kinematics, EffortCheckConfig())
    status = robot.get_status()
    zero = np.zeros(6)
    clock = iter(np.arange(1000) / 30)

    def at(st):  # one control cycle later, with the estimate captured now
        t = next(clock)
        return replace(st, time=t), t

    for k in range(8):  # the reference
        st, t = at(status)
        assert check.update(st, zero, t, k) is None
    # the lift carries 15 N more than at the reference
    lift = status.efforts["lift_effort"]
    pressed = replace(status, efforts={**status.efforts, "lift_effort": lift - 15.0 / (4.4 * 75.0) * 100.0})
    r = robot.kinematics.sensor_to_base(status)
    explained = np.r_[r.T @ np.array([0.0, 0.0, 15.0]), 0.0, 0.0, 0.0]
    for k in range(6):  # an estimate that reads the 15 N explains it
        st, t = at(pressed)
        assert check.update(st, explained, t, 10 + k) is None
    check.reset()
    for k in range(8):
        st, t = at(status)
        check.update(st, zero, t, 20 + k)
    out = []
    for k in range(4):  # a blind estimate does not
        st, t = at(pressed)
        out.append(check.update(st, zero, t, 30 + k))
    assert out[-1] is not None and "lift" in out[-1]
    with pytest.raises(ValueError, match="thresholds"):
        EffortCheckConfig(thresholds={"gripper": 1.0})
    with pytest.raises(ValueError, match="explained"):
        EffortCheckConfig(explained=1.5)


def _stretch_body_efforts(loads: np.ndarray, i_max: float, i_ff: float) -> dict[str, float]:
    """What a real Stretch reports (its ``effort_pct`` and servo ``effort``) while it holds the
    joint loads ``loads`` (Jᵀ w: N, N·m along each joint's positive direction), written from
    stretch_body's own rules, not the library's model: each stepper's current is its feed-forward
    (lift) plus what pushes back along the joint (``force_N_per_A`` 75 lift, 55.9 arm), read as
    ``100 * current / iMax``; each servo reports its own torque in its own direction, which for
    the wrist yaw and pitch (``flip_encoder_polarity: 1``) is opposite to the joint's."""
    lift, arm, yaw, pitch, roll = loads[2], loads[3], loads[4], loads[5], loads[6]
    return {"lift_effort": 100.0 * (i_ff - lift / 75.0) / i_max, "arm_effort": 100.0 * (-arm / 55.9) / i_max,
            "roll_effort": 100.0 * -roll / 1.4, "pitch_effort": 100.0 * pitch / 4.1, "yaw_effort": 100.0 * yaw / 1.4,
            "gripper_effort": 0.0}


@pytest.mark.parametrize("model", ["SE3", "RE1"])
def test_effort_check_sees_no_mismatch_on_a_real_stretch_and_the_wrong_sign_at_once(model: str) -> None:
    """Efforts as a real Stretch reports them for a press of the fingertips down on a bed (15 N)
    with friction pushing the gripper in along the arm (5 N) agree with an estimate of that
    wrench, with the robot's own constants (``for_robot``); the same efforts with the lift's or the
    pitch's sign flipped do not."""
    from robot_io.specs import EFFORT_CONSTANTS

    constants = EFFORT_CONSTANTS[model]
    robot = MockStretch(seed=0, config=replace(MockStretch(seed=0).config, model=model, effort_noise_pct=0.0))
    assert robot.effort_constants == constants
    status = robot.get_status()
    r = robot.kinematics.sensor_to_base(status)
    # in the base frame: the bed pushes up (+z), the friction pushes the gripper in (+y: the arm
    # extends along -y), both at the grasp centre's lever from the sensor
    base_force = np.array([0.0, 5.0, 15.0])
    f_sensor = r.T @ base_force
    arm_m = np.array([0.0, 0.0, 0.23])  # sensor origin to the fingertips (docs/conventions.md)
    wrench = np.r_[f_sensor, np.cross(arm_m, f_sensor)]
    loads = robot.kinematics.sensor_jacobian(status).T @ wrench
    assert loads[2] > 10.0 and loads[3] < -3.0  # the bed lifts the lift, the friction pushes the arm in
    at_rest = _stretch_body_efforts(np.zeros_like(loads), constants.lift_i_max_a, constants.lift_i_feedforward_a)
    real = _stretch_body_efforts(loads, constants.lift_i_max_a, constants.lift_i_feedforward_a)
    assert real["lift_effort"] < at_rest["lift_effort"] and real["arm_effort"] > 0.0  # stretch_body's signs

    def run(efforts: dict[str, float], check: EffortCrossCheck) -> str | None:
        out = None
        for k in range(8):  # the reference, at rest in free air
            assert check.update(replace(status, time=k / 30, efforts=at_rest), np.zeros(6), k / 30, k) is None
        for k in range(8, 16):  # pressed, and the estimate reads the press
            out = out or check.update(replace(status, time=k / 30, efforts=efforts), wrench, k / 30, k)
        return out

    assert run(real, EffortCrossCheck.for_robot(robot)) is None
    flipped_lift = {**real, "lift_effort": 2 * at_rest["lift_effort"] - real["lift_effort"]}
    assert "lift" in (run(flipped_lift, EffortCrossCheck.for_robot(robot)) or "")
    flipped_pitch = {**real, "pitch_effort": -real["pitch_effort"]}
    assert "wrist_pitch" in (run(flipped_pitch, EffortCrossCheck.for_robot(robot)) or "")
    check = EffortCrossCheck.for_robot(robot)
    assert check.constants == constants
    assert EffortCrossCheck.for_robot(type("Bare", (), {"kinematics": robot.kinematics})()).constants == EFFORT_CONSTANTS["SE3"]
    with pytest.raises(TypeError, match="EffortConstants"):
        EffortCrossCheck(robot.kinematics, constants={"lift_i_max_a": 4.4})  # type: ignore[arg-type]


def test_no_false_trip_in_normal_skill_runs() -> None:
    """The plausibility checks must not stop healthy runs (the default sensor error)."""
    for seed in range(3):
        robot = MockStretch(seed=seed)
        assert skills.grasp_blanket(robot).reason == "done"
    robot = MockStretch(seed=0)
    robot.hand_blanket()
    assert skills.cover_manikin(robot).reason == "done"


def test_monitor_reasons_are_a_string_enum_a_log_can_count() -> None:
    assert StopReason.FROZEN_ESTIMATE == "frozen_estimate" and f"{StopReason.RUNSTOP}" == "runstop"
    assert json.dumps({"r": StopReason.EFFORT_MISMATCH}) == '{"r": "effort_mismatch"}'
    assert len({r.value for r in StopReason}) == len(StopReason)
    assert SENSOR_FAULTS < BACKOFF_REASONS


def test_stream_lost_is_immediate_and_runstop_commands_are_runstop() -> None:
    robot = MockStretch(seed=0)
    monitor = SafetyMonitor(robot)
    robot.sleep(0.2)
    assert monitor.check(robot.wrench_sensor.read()) is None
    trip = monitor.check(None)
    assert trip is not None and trip.reason == "stream_lost"
    robot = MockStretch(seed=0)
    robot.runstop()
    lift = robot.get_status().position("lift")
    res = guarded_move(robot, robot.wrench_sensor,
                       GuardedMoveConfig(speed=-0.03, stop=StopCondition(force_axis="z", force_threshold=3.0)),
                       joint="lift", max_travel=0.1, timeout=5.0)
    assert res.stop_reason == "runstop" and res.start_time is None and res.backed_off == 0.0
    assert robot.get_status().position("lift") == lift
    # run-stopped in the middle of a move: the move reports that it could not back off
    robot = inject_driver_fault(MockStretch(seed=0), "runstop", at=1.5)
    res = guarded_move(robot, robot.wrench_sensor,
                       GuardedMoveConfig(speed=-0.03, stop=StopCondition(force_axis="z", force_threshold=3.0),
                                         tare=True), joint="lift", max_travel=0.1, timeout=5.0)
    assert res.stop_reason == "runstop" and res.backed_off == 0.0 and "run-stop" in res.backoff_detail


def test_back_off_refuses_bad_input_and_stays_within_limits() -> None:
    robot = MockStretch(seed=0, lift=1.09)
    with pytest.raises(ValueError, match="distance"):
        back_off(robot, {"lift": -1.0}, 0.0)
    with pytest.raises(ValueError, match="gripper"):
        back_off(robot, {"gripper": 1.0}, 0.01)
    res = back_off(robot, {"lift": -1.0}, 0.03)
    assert not res.completed and "soft limit" in res.detail
    assert robot.get_status().position("lift") == pytest.approx(1.1, abs=1e-6)


def test_faulty_source_and_driver_refuse_unknown_kinds() -> None:
    robot = MockStretch(seed=0)
    with pytest.raises(ValueError, match="frozen"):
        FaultySource(robot.wrench_sensor, robot.now, "melted", 0.0)
    with pytest.raises(ValueError, match="runstop"):
        inject_driver_fault(robot, "smoke", 0.0)
    faulty = inject_driver_fault(robot, "driver_error", at=0.0)
    with pytest.raises(DriverError):
        faulty.get_status()
    faulty.get_status()  # one glitch only (count=1)
    robot.get_status()  # the robot behind it never failed
    faulty = inject_driver_fault(robot, "runstop", at=0.05)
    faulty.sleep(0.1)
    assert robot.runstopped and faulty.runstopped
    with pytest.raises(RunstopError):
        faulty.move_to("lift", 0.9)


def test_noiseless_runs_are_not_judged_frozen() -> None:
    """A noiseless simulated sensor repeats exact values at rest; it declares no noise."""
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless())
    assert skills.grasp_blanket(robot).reason == "done"
    assert SafetyMonitor(robot, SafetyConfig(frozen=None, effort_check=None)).check(robot.wrench_sensor.read()) is None


def test_the_effort_check_judges_the_measurement_not_the_filter() -> None:
    """A Kalman filter that has not yet followed a touch (its output still near zero) is not a
    blind sensor when its raw measurement reads the load the lift carries; a raw that reads
    nothing is."""
    from robot_io import WrenchEstimate

    def run(raw_reads_load: bool) -> str | None:
        robot = MockStretch(seed=0, config=replace(MockStretch(seed=0).config, effort_noise_pct=0.0))
        monitor = SafetyMonitor(robot, SafetyConfig(frozen=None))
        status = robot.get_status()
        cov = np.diag([0.3**2] * 3 + [0.03**2] * 3)
        r = robot.kinematics.sensor_to_base(status)
        load = np.r_[r.T @ np.array([0.0, 0.0, 15.0]), 0.0, 0.0, 0.0]
        lift = status.efforts["lift_effort"]
        pressed = replace(status, efforts={**status.efforts, "lift_effort": lift - 15.0 / (4.4 * 75.0) * 100.0})
        for k in range(20):
            t = robot.now()
            st = replace(status if k < 8 else pressed, time=t)
            raw = load if (k >= 8 and raw_reads_load) else np.zeros(6)
            est = WrenchEstimate(t=t, wrench=np.zeros(6), covariance=cov, frame="sensor", seq=k, raw=raw)
            trip = monitor.check(est, st)
            if trip is not None:
                return trip.reason
            robot.sleep(1 / 30)
        return None

    assert run(raw_reads_load=True) is None
    assert run(raw_reads_load=False) == "effort_mismatch"


def _lift_trip(estimate_n, effort_n, steps: int):  # type: ignore[no-untyped-def]
    """Feed the safety monitor ``steps`` cycles at rest in which the estimate puts
    ``estimate_n(k)`` N of upward push on the lift and its effort reports ``effort_n(k)`` N;
    returns (cycle, trip) of the first trip, or (steps, None)."""
    from robot_io import WrenchEstimate

    robot = MockStretch(seed=0, config=replace(MockStretch(seed=0).config, effort_noise_pct=0.0))
    monitor = SafetyMonitor(robot, SafetyConfig(frozen=None))
    status = robot.get_status()
    cov = np.diag([0.3**2] * 3 + [0.03**2] * 3)
    r = robot.kinematics.sensor_to_base(status)
    lift = status.efforts["lift_effort"]
    per_newton = 100.0 / (4.4 * 75.0)  # effort % per N of load on the lift
    for k in range(steps):
        w = np.r_[r.T @ np.array([0.0, 0.0, estimate_n(k)]), 0.0, 0.0, 0.0]
        st = replace(status, time=robot.now(), efforts={**status.efforts, "lift_effort": lift - effort_n(k) * per_newton})
        trip = monitor.check(WrenchEstimate(t=robot.now(), wrench=w, covariance=cov, frame="sensor", seq=k, raw=w), st)
        if trip is not None:
            return k, trip
        robot.sleep(1 / 30)
    return steps, None


def test_an_offset_learned_from_friction_does_not_trip_when_the_joint_slips() -> None:
    """A held joint's effort stays inside its friction band while the estimate's load on it
    grows; the check learns that as an offset. When the joint slips and its effort suddenly
    reads the load the estimate has read all along, nothing is unexplained: the offset must
    not turn into a mismatch (it did on the pneumatic cover trials, at the wrist)."""
    ramp = lambda k: min(k, 150) / 150 * 5.0  # noqa: E731  N: the estimate's load grows to 5 N
    k, trip = _lift_trip(ramp, lambda k: 0.0 if k < 180 else 5.0 + 4.0, 260)  # then slips, a little over
    assert trip is None, trip.detail
    # the same slip with an estimate that never saw the load is still caught
    k, trip = _lift_trip(lambda k: 0.0, lambda k: 0.0 if k < 180 else 9.0, 260)
    assert trip is not None and trip.reason == "effort_mismatch" and k >= 180


def test_a_slowly_blinding_estimate_is_not_absorbed_without_end() -> None:
    """The learned offset is bounded (half the joint's threshold), so an estimate whose reading
    of a slowly growing load lags further and further behind is eventually caught."""
    k, trip = _lift_trip(lambda k: 0.0, lambda k: k / 30 * 1.0, 900)  # 1 N/s the estimate never sees
    assert trip is not None and trip.reason == "effort_mismatch", "a slow 1 N/s load was absorbed for 30 s"
    assert k / 30 < 12.0, f"caught only after {k / 30:.1f} s"


def test_an_effort_mismatch_names_the_offset_the_check_had_learned() -> None:
    """A slow drift between the effort's load and the estimate's is learned as an offset; when a
    shortfall then trips the check, its message gives that offset, so a stale offset can be told
    from a blind estimate."""
    from robot_io import WrenchEstimate

    robot = MockStretch(seed=0, config=replace(MockStretch(seed=0).config, effort_noise_pct=0.0))
    monitor = SafetyMonitor(robot, SafetyConfig(frozen=None))
    status = robot.get_status()
    cov = np.diag([0.3**2] * 3 + [0.03**2] * 3)
    lift = status.efforts["lift_effort"]
    per_newton = 100.0 / (4.4 * 75.0)  # effort % per N of load on the lift
    trip = None
    for k in range(200):
        drift = min(k, 120) / 120 * 2.5  # N: 2.5 N over 4 s, then held
        load = drift + (14.0 if k >= 160 else 0.0)  # then 14 N the estimate does not see
        st = replace(status, time=robot.now(), efforts={**status.efforts, "lift_effort": lift - load * per_newton})
        est = WrenchEstimate(t=robot.now(), wrench=np.zeros(6), covariance=cov, frame="sensor", seq=k, raw=np.zeros(6))
        trip = monitor.check(est, st)
        if trip is not None:
            break
        robot.sleep(1 / 30)
    assert trip is not None and trip.reason == "effort_mismatch" and k >= 160
    assert "after a learned offset of +" in trip.detail, trip.detail
    offset = float(trip.detail.split("learned offset of ")[1].split()[0])
    assert 1.0 < offset < 3.0, trip.detail
