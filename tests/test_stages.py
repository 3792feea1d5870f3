"""robot_io.wrench's stage interface and chain, and the stages that follow it: the tare, the
low-pass, the filters, gravity compensation and the frame change."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import CompensatedWrench, GravityCompensation
from controllers.frames import AtCapture, express
from controllers.low_pass import LowPass
from estimator.deployment.filtering import ButterworthFilter, ExponentialSmoother, FilteredSource, WrenchKalmanFilter
from robot_io import Tare, WrenchEstimate
from robot_io.sim import MockStretch, SimSensorConfig
from robot_io.wrench import StageChain, WrenchStage, run_stages


def _est(seq: int, w: object, t: float | None = None, frame: str = "sensor") -> WrenchEstimate:
    return WrenchEstimate(t=seq / 30 if t is None else t, wrench=np.asarray(w, dtype=float), covariance=np.eye(6),
                          frame=frame, seq=seq)


class _Listed:
    """A source that returns the estimates of a list, one per read (None past its end)."""

    def __init__(self, estimates: list[WrenchEstimate]) -> None:
        self.estimates, self.i = estimates, 0

    def read(self) -> WrenchEstimate | None:
        est = self.estimates[min(self.i, len(self.estimates) - 1)]
        self.i += 1
        return est


class _Counting:
    """A stage that adds ``step`` to Fx and counts its updates and resets."""

    def __init__(self, step: float) -> None:
        self.step, self.updates, self.resets = step, 0, 0

    def update(self, estimate: WrenchEstimate) -> WrenchEstimate:
        self.updates += 1
        return WrenchEstimate(estimate.t, estimate.wrench + [self.step, 0, 0, 0, 0, 0], estimate.covariance,
                              estimate.frame, estimate.seq)

    def reset(self) -> None:
        self.resets += 1


def test_every_stage_follows_the_interface() -> None:
    robot = MockStretch(seed=0)
    stages = [Tare(), LowPass(0.1), WrenchKalmanFilter(), ExponentialSmoother(alpha=0.5), ButterworthFilter(),
              GravityCompensation(robot.kinematics).stage(lambda t: robot.get_status())]
    assert all(isinstance(s, WrenchStage) for s in stages)


def test_the_chain_runs_each_new_estimate_once_in_order() -> None:
    a, b = _Counting(1.0), _Counting(10.0)
    times_two = AtCapture(lambda est, joints: WrenchEstimate(est.t, est.wrench * joints, est.covariance, est.frame,
                                                             est.seq), lambda t: 2.0)
    ests = [_est(1, [1, 0, 0, 0, 0, 0]), _est(1, [1, 0, 0, 0, 0, 0]), _est(2, [2, 0, 0, 0, 0, 0])]
    chain = StageChain(_Listed(ests), [a, times_two, b])
    first = chain.read()
    assert first.wrench[0] == (1 + 1) * 2 + 10  # in order: a, then times two, then b
    again = chain.read()
    assert again.wrench[0] == first.wrench[0] and (a.updates, b.updates) == (1, 1)  # a re-read: kept result
    assert chain.read().wrench[0] == (2 + 1) * 2 + 10 and a.updates == 2
    assert run_stages([a, b], ests[0]).wrench[0] == 12.0


def test_a_restarted_source_resets_the_stages_and_stale_reads_show() -> None:
    stage = _Counting(0.0)
    ests = [_est(5, np.zeros(6)), _est(1, np.zeros(6))]
    chain = StageChain(_Listed(ests), [stage])
    chain.read()
    assert stage.resets == 0
    chain.read()  # seq 5 -> 1: the source restarted its numbering
    assert stage.resets == 1 and stage.updates == 2
    chain.reset()
    assert stage.resets == 2


def test_the_chain_refuses_what_is_not_a_stage() -> None:
    with pytest.raises(TypeError, match="stage 1 must have update"):
        StageChain(_Listed([_est(1, np.zeros(6))]), [Tare(), object()])  # type: ignore[list-item]
    with pytest.raises(TypeError, match="filter must have update"):
        FilteredSource(_Listed([_est(1, np.zeros(6))]), lambda est: est)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="read"):
        StageChain(object(), [Tare()])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="at least one stage"):
        StageChain(_Listed([_est(1, np.zeros(6))]), [])


def test_the_force_low_pass_and_the_smoother_are_one_law() -> None:
    """controllers.LowPass (the force) and ExponentialSmoother (the wrench) give the same
    numbers, bit for bit, on the same estimates at irregular times."""
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.02, 0.08, size=40))
    lp, smoother = LowPass(0.1), ExponentialSmoother(time_constant=0.1)
    for k, t in enumerate(times):
        est = _est(k, rng.normal(size=6), t=float(t))
        force = lp(est)
        assert np.array_equal(force, smoother.update(est).wrench[:3])
    staged = LowPass(0.1)
    out = staged.update(_est(0, [3, 0, 0, 1, 2, 3]))
    out = staged.update(_est(1, [0, 0, 0, 4, 5, 6], t=0.1))
    assert out.wrench[0] == pytest.approx(3 * math.exp(-1.0))  # one time constant and out.wrench[3:].tolist() == [4, 5, 6]
    assert staged.update(_est(1, [0, 0, 0, 4, 5, 6], t=0.1)).wrench[0] == out.wrench[0]  # re-read: no step
    staged.reset()
    assert staged.update(_est(1, [7, 0, 0, 0, 0, 0], t=0.1)).wrench[0] == 7.0  # after reset: passes through


def test_compensated_wrench_runs_its_stages_on_every_read() -> None:
    robot = MockStretch(seed=0, sensor=SimSensorConfig.noiseless(), lift=1.0, wrist_pitch=-0.6)
    gravity = GravityCompensation(robot.kinematics)
    comp = CompensatedWrench(robot.wrench_sensor, robot, gravity=gravity)
    robot.sleep(0.2)
    assert [type(s).__name__ for s in comp.stages] == ["Tare", "AtCapture", "AtCapture"]
    assert [type(s).__name__ for s in CompensatedWrench(robot.wrench_sensor, robot, "sensor").stages] == ["Tare"]
    before = comp.read()
    comp.tare_state = Tare(np.ones(6))  # a new tare applies to the estimate already read
    after = comp.read()
    assert after.seq == before.seq and not np.allclose(after.wrench, before.wrench)
    # by hand: the tare, the weight change at the capture pose, the frame change
    raw = robot.wrench_sensor.read()
    status = comp.history.at(raw.t)
    by_hand = express(gravity.apply(Tare(np.ones(6)).apply(raw), status), robot.kinematics, status, "base")
    assert np.array_equal(comp.read().wrench, by_hand.wrench)


def test_a_gravity_stage_shares_its_compensations_tare_pose() -> None:
    robot = MockStretch(seed=0)
    gravity = GravityCompensation(robot.kinematics)
    down = {"wrist_pitch": -1.0}
    stage = gravity.stage(lambda t: down)
    est = _est(1, np.zeros(6))
    assert not np.allclose(stage.update(est).wrench, 0.0)
    gravity.set_tare_pose(down)
    np.testing.assert_allclose(stage.update(est).wrench, 0.0, atol=1e-12)
