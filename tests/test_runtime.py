"""The controllers' shared runtime (controllers/runtime.py) and Cartesian map (controllers/cartesian.py)."""

from __future__ import annotations

import numpy as np
import pytest

import skills
from controllers import CompensatedWrench, ControlAbort, GravityCompensation, SafetyMonitor
from controllers.cartesian import CARTESIAN_JOINTS, cartesian_block, cartesian_to_joints, solve_cartesian
from controllers.runtime import (
    base_frame_source,
    collect_at_rest,
    run_tare,
    tare_timeout,
    wait_for_estimate,
    wait_until_still,
)
from robot_io import WrenchEstimate
from bare_clock import Clock
from robot_io.sim import MockStretch


class Scripted:
    """A source that gives None ``misses`` times, then ``estimate`` forever."""

    def __init__(self, estimate: WrenchEstimate | None, misses: int) -> None:
        self.estimate, self.misses, self.reads = estimate, misses, 0

    def read(self) -> WrenchEstimate | None:
        self.reads += 1
        return None if self.reads <= self.misses else self.estimate


def _estimate(frame: str = "sensor", t: float = 0.0) -> WrenchEstimate:
    return WrenchEstimate(t=t, wrench=np.zeros(6), covariance=np.eye(6), frame=frame)


# ------------------------------------------------------------------------------------------ abort
def test_the_abort_carries_reason_and_detail_and_is_the_skills_abort() -> None:
    abort = ControlAbort("stale_estimate", "no new estimate within 1 s")
    assert abort.reason == "stale_estimate" and abort.detail == "no new estimate within 1 s"
    assert str(abort) == "stale_estimate: no new estimate within 1 s"
    assert str(ControlAbort("timeout")) == "timeout" and ControlAbort("timeout").detail == ""
    assert skills.common.ControlAbort is ControlAbort  # the skills end on the controllers' one abort


# ------------------------------------------------------------------------------- base-frame source
def test_a_sensor_frame_source_is_wrapped_into_the_base_frame() -> None:
    robot = MockStretch(seed=0)
    src = base_frame_source(robot.wrench_sensor, robot, "sensor")
    assert isinstance(src, CompensatedWrench) and src.frame == "base" and src.gravity is None
    assert src.source is robot.wrench_sensor
    with_default = base_frame_source(robot.wrench_sensor, robot, "sensor", default_gravity=True)
    assert isinstance(with_default.gravity, GravityCompensation)  # type: ignore[union-attr]
    given = GravityCompensation(robot.kinematics)
    assert base_frame_source(robot.wrench_sensor, robot, "sensor", given).gravity is given  # type: ignore[union-attr]


def test_a_base_frame_source_is_used_as_it_is_and_gravity_for_it_refused() -> None:
    robot = MockStretch(seed=0)
    base = CompensatedWrench(robot.wrench_sensor, robot, "base")
    assert base_frame_source(base, robot, None) is base
    plain = Scripted(_estimate("base"), 0)
    assert base_frame_source(plain, robot, "base", default_gravity=True) is plain  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="sensor-frame source"):
        base_frame_source(plain, robot, "base", GravityCompensation(robot.kinematics))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="must give frame 'base', got 'wrist'"):
        base_frame_source(CompensatedWrench(robot.wrench_sensor, robot, "wrist"), robot, None)


def test_the_base_frame_source_refuses_an_unknown_frame_naming_it() -> None:
    robot = MockStretch(seed=0)
    with pytest.raises(ValueError, match="'camera'; expected one of 'sensor', 'base'"):
        base_frame_source(Scripted(_estimate("camera"), 0), robot, "camera")  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------- the tare
def test_one_tare_timeout_rule() -> None:
    assert tare_timeout(60, 1 / 30) == pytest.approx(8.0)  # 4 times 60 frames at 30 Hz
    assert tare_timeout(5, 1 / 30) == 2.0  # at least 2 s
    assert tare_timeout(240, 1 / 30) == pytest.approx(32.0)


def test_a_tare_that_times_out_aborts_stale_or_no_estimate() -> None:
    robot = MockStretch(seed=0)
    monitor = SafetyMonitor(robot)

    def late() -> None:
        raise TimeoutError("only 3 of 60 fresh estimates arrived within 8 s")

    with pytest.raises(ControlAbort) as got:
        run_tare(robot, monitor, late, Scripted(None, 0), "tare: ")  # type: ignore[arg-type]
    assert got.value.reason == "no_estimate" and got.value.detail == "tare: only 3 of 60 fresh estimates arrived within 8 s"
    robot.sleep(0.5)  # the sensor has delivered by now
    with pytest.raises(ControlAbort) as got:
        run_tare(robot, monitor, late, robot.wrench_sensor)
    assert got.value.reason == "stale_estimate"
    assert run_tare(robot, monitor, lambda: 42, None) == 42


# ---------------------------------------------------------------------------------------- waiting
def test_wait_for_estimate_polls_until_one_is_accepted() -> None:
    clock = Clock()
    src = Scripted(_estimate(), misses=3)
    got = wait_for_estimate(clock, src.read, poll=0.01)  # type: ignore[arg-type]
    assert got.estimate is src.estimate and got.seen and src.reads == 4
    assert clock.sleeps == [0.01] * 3


def test_wait_for_estimate_ends_at_the_deadline_or_when_between_says_so() -> None:
    clock = Clock()
    src = Scripted(_estimate(t=-1.0), misses=0)
    got = wait_for_estimate(clock, src.read, poll=0.25, timeout=1.0, accept=lambda e: e.t >= 0.0)  # type: ignore[arg-type]
    assert got.estimate is None and got.seen and got.last is src.estimate and clock.t == pytest.approx(1.0)
    clock = Clock()
    calls: list[float] = []
    got = wait_for_estimate(clock, Scripted(None, 10).read, poll=0.1,  # type: ignore[arg-type]
                            between=lambda: calls.append(clock.t) or len(calls) >= 3)
    assert got.estimate is None and not got.seen and len(calls) == 3 and len(clock.sleeps) == 2


def test_wait_until_still_returns_at_rest_or_false_at_the_deadline() -> None:
    robot = MockStretch(seed=0)
    assert wait_until_still(robot, 1.0, 0.1)  # nothing moves
    robot.move_by("lift", 0.2, speed=0.01)
    ticks: list[float] = []
    t0 = robot.now()
    assert not wait_until_still(robot, 0.5, 0.1, joints=("lift",), each=lambda: ticks.append(robot.now()))
    assert robot.now() - t0 == pytest.approx(0.5, abs=0.11) and len(ticks) >= 4
    robot.stop()
    assert wait_until_still(robot, 3.0, 1 / 30)


def test_collect_at_rest_skips_the_settle_and_keeps_only_new_estimates() -> None:
    clock = Clock()
    reads: list[float] = []

    def cycle() -> tuple[WrenchEstimate | None, bool]:
        clock.sleep(0.1)
        reads.append(clock.t)
        est = _estimate(t=round(clock.t, 6) - 0.05)  # captured half a period ago
        return est, len(reads) % 2 == 1  # every other read repeats the last estimate

    got = collect_at_rest(clock, 0.3, 0.6, cycle, lambda est: est.t)  # type: ignore[arg-type]
    assert clock.t == pytest.approx(0.9) and len(reads) == 9
    # new at reads 1, 3, 5, 7, 9 (t = 0.05, 0.25, 0.45, 0.65, 0.85); the settle drops the first two
    assert got == pytest.approx([0.45, 0.65, 0.85])


# ---------------------------------------------------------------------------------------- Cartesian
def test_the_pseudo_inverse_maps_base_x_lift_arm_at_base_theta_zero() -> None:
    robot = MockStretch(seed=0)
    status = robot.get_status()
    block = cartesian_block(robot, status)
    # at base_theta 0 and any wrist pose: base_x -> x, lift -> z, arm -> -y
    assert block == pytest.approx(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]), abs=1e-4)  # URDF rounding
    dq = cartesian_to_joints(robot, status, [0.01, 0.02, 0.03])
    assert tuple(dq) == CARTESIAN_JOINTS
    assert dq["base_x"] == pytest.approx(0.01, abs=1e-6) and dq["arm"] == pytest.approx(-0.02, abs=1e-6)
    assert dq["lift"] == pytest.approx(0.03, abs=1e-6)
    u = solve_cartesian(block, np.array([0.0, 0.0, -1.0]))
    assert block @ u == pytest.approx([0.0, 0.0, -1.0])
    with pytest.raises(ValueError, match="displacement"):
        cartesian_to_joints(robot, status, [0.0, np.nan, 0.0])


def test_the_split_modules_keep_the_old_import_paths() -> None:
    import controllers
    from controllers import (guarded, guarded_config, guarded_result, guarded_speed, motion_profile, stop_condition,
                             wiping, wiping_config, wiping_law)

    assert wiping.WipingConfig is wiping_config.WipingConfig is controllers.WipingConfig
    assert wiping.LimbWipingConfig is wiping_config.LimbWipingConfig
    assert wiping.wiping_step is wiping_law.wiping_step and wiping.WipingStep is wiping_law.WipingStep
    assert wiping.cartesian_to_joints is cartesian_to_joints is controllers.cartesian_to_joints
    assert guarded.StopCondition is stop_condition.StopCondition and guarded.SlowDown is stop_condition.SlowDown
    assert guarded.GuardedMoveResult is guarded_result.GuardedMoveResult and guarded.MoveEnd is guarded_result.MoveEnd
    assert guarded.GuardedMoveConfig is guarded_config.GuardedMoveConfig is controllers.GuardedMoveConfig
    assert guarded.bounded_speed is guarded_speed.bounded_speed
    assert guarded.braking_distance is motion_profile.braking_distance is controllers.braking_distance
