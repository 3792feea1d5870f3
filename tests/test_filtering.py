"""Tests of estimator.deployment.filtering: the wrench Kalman filter, the baselines and FilteredSource."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import scipy.signal
import scipy.stats

from estimator.deployment.filtering import (
    DEFAULT_MEASUREMENT_STD,
    ButterworthFilter,
    ExponentialSmoother,
    FilteredSource,
    KalmanConfig,
    WrenchKalmanFilter,
)
from robot_io.sim import MockStretch
from robot_io.wrench import WrenchEstimate

DT = 1.0 / 30.0
R_DEFAULT = np.diag(np.square(DEFAULT_MEASUREMENT_STD))


def est(t: float, w, seq: int = 0, frame: str = "sensor") -> WrenchEstimate:
    return WrenchEstimate(t=t, wrench=np.asarray(w, dtype=float), covariance=R_DEFAULT, frame=frame, seq=seq)


def feed(filt, values, times=None):
    """Feed rows of ``values`` at ``times`` (default 30 Hz); return the outputs."""
    values = np.asarray(values, dtype=float)
    times = np.arange(len(values)) * DT if times is None else times
    return [filt.update(est(float(t), v, seq=k + 1)) for k, (t, v) in enumerate(zip(times, values))]


def unit(axis: int, value: float) -> np.ndarray:
    w = np.zeros(6)
    w[axis] = value
    return w


@pytest.mark.parametrize("model", ["constant_velocity", "random_walk"])
def test_step_converges_and_covariance_shrinks(model):
    kf = WrenchKalmanFilter(KalmanConfig(model=model, bandwidth_hz=3.0))
    rng = np.random.default_rng(0)
    std = np.array(DEFAULT_MEASUREMENT_STD)
    zeros = [kf.update(est(k * DT, np.zeros(6), k + 1)) for k in range(30)]
    traces = [np.trace(o.covariance) for o in zeros]
    # constant input: the reported covariance never grows and ends well below R
    assert all(b <= a + 1e-12 for a, b in zip(traces, traces[1:]))
    assert traces[-1] < 0.5 * np.trace(R_DEFAULT)
    # a 2 N step on Fz (inside the gate) plus a little measurement noise (0.15 N on Fz)
    step = unit(2, 2.0)
    outs = [kf.update(est((30 + k) * DT, step + 0.06 * std * rng.standard_normal(6), 31 + k)) for k in range(60)]
    # time constant: 1 / omega_c for the random walk, 1 / omega_0 (natural frequency) for CV
    tau = (math.sqrt(2 + math.sqrt(5)) if model == "constant_velocity" else 1.0) / (2 * math.pi * 3.0)  # s
    k_settled = int(math.ceil(5 * tau / DT)) + 2
    assert kf.gated_count == 0
    assert abs(outs[0].wrench[2]) < 1.5  # not yet there after one frame
    settled = np.array([o.wrench for o in outs[k_settled:]])
    assert np.mean(settled[:, 2]) == pytest.approx(2.0, abs=0.05)
    assert np.all(np.abs(settled[:, 2] - 2.0) < 0.3)
    assert np.all(np.abs(settled[:, [0, 1, 3, 4, 5]]) < 0.2)


def test_output_carries_input_identity_and_wrench_block():
    kf = WrenchKalmanFilter()
    out = None
    for k in range(5):
        inp = WrenchEstimate(t=1.0 + k * DT, wrench=np.full(6, 0.01 * k), covariance=R_DEFAULT, frame="base", seq=40 + k)
        out = kf.update(inp)
        assert (out.t, out.seq, out.frame) == (inp.t, inp.seq, "base")
        np.testing.assert_array_equal(out.raw, inp.wrench)
    np.testing.assert_allclose(out.covariance, kf.P[:6, :6])
    assert kf.state.shape == (12,)
    with pytest.raises(ValueError, match="frame"):
        kf.update(est(2.0, np.zeros(6), 99, frame="sensor"))


def test_single_spike_is_gated():
    kf = WrenchKalmanFilter()
    base = unit(0, 1.0)
    feed(kf, [base] * 30)
    before = kf.state[:6].copy()
    spike = base + unit(2, 25.0)  # 25 N on Fz, ~17 sigma
    out = kf.update(est(30 * DT, spike, 31))
    assert kf.gated_count == 1 and kf.consecutive_gated == 1
    threshold = scipy.stats.chi2.ppf(0.999, 6)
    assert kf.last_mahalanobis2 > threshold
    assert np.max(np.abs(out.wrench - before)) < 0.05  # the output barely moves
    np.testing.assert_array_equal(out.raw, spike)
    out2 = kf.update(est(31 * DT, base, 32))
    assert kf.consecutive_gated == 0 and kf.gated_count == 1
    np.testing.assert_allclose(out2.wrench, base, atol=0.05)


@pytest.mark.parametrize("model", ["switching", "constant_velocity", "random_walk"])
@pytest.mark.parametrize("max_gated", [5, 2, 1])
def test_sustained_step_is_accepted_after_max_gated(max_gated, model):
    kf = WrenchKalmanFilter(KalmanConfig(model=model, max_gated=max_gated))
    feed(kf, [np.zeros(6)] * 30)
    # 100 N on Fz: out of the gate for max_gated frames although the predicted covariance
    # grows while gated (fastest in the switching model's 10 Hz move mode)
    step = unit(2, 100.0)
    outs = [kf.update(est((30 + k) * DT, step, 31 + k)) for k in range(max_gated + 20)]
    # held (predict only) for at most max_gated frames: the predicted covariance grows while
    # gated, so with the default (paper-level) measurement error the gate may admit the step
    # a frame before max_gated is reached
    held = next(k for k, o in enumerate(outs) if abs(o.wrench[2]) >= 0.1)
    assert 1 <= held <= max_gated
    assert kf.gated_count == held
    assert kf.consecutive_gated == 0
    # the next measurement is taken: either it re-initializes the filter (still out of the
    # gate) or the prediction's grown covariance already admits it as a normal update
    if kf.reinit_count == 1:
        assert held == max_gated and outs[held].wrench[2] == pytest.approx(100.0)
    else:
        assert kf.reinit_count == 0 and outs[held].wrench[2] > 0.9 * 100.0
    for o in outs[max_gated + 15:]:
        assert o.wrench[2] == pytest.approx(100.0, abs=0.5)


def test_default_gate_follows_a_step_from_its_second_frame():
    """A touch that steps the force far past the noise: one frame is held, the second is taken."""
    kf = WrenchKalmanFilter(KalmanConfig(measurement_cov=np.diag([0.3**2] * 3 + [0.05**2] * 3)))
    feed(kf, [np.zeros(6)] * 30)
    step = unit(1, -2.0)  # 2 N on Fy against a 0.3 N residual: out of the gate
    first = kf.update(est(30 * DT, step, 31))
    assert kf.gated_count == 1 and abs(first.wrench[1]) < 0.1
    second = kf.update(est(31 * DT, step, 32))
    # taken: it re-initializes the filter, or the covariance grown while gated admits it
    assert kf.consecutive_gated == 0 and kf.gated_count == 1
    assert second.wrench[1] < -1.0  # more than half the step at once
    third = kf.update(est(32 * DT, step, 33))
    assert third.wrench[1] == pytest.approx(-2.0, abs=0.3)


def test_gate_disabled_accepts_everything():
    kf = WrenchKalmanFilter(KalmanConfig(gate_probability=None))
    feed(kf, [np.zeros(6)] * 30)
    out = kf.update(est(30 * DT, unit(2, 25.0), 31))
    assert kf.gated_count == 0 and out.wrench[2] > 1.0


@pytest.mark.parametrize("model", ["switching", "constant_velocity", "random_walk"])
def test_gap_grows_covariance(model):
    cfg = KalmanConfig(model=model)
    a, b = WrenchKalmanFilter(cfg), WrenchKalmanFilter(cfg)
    feed(a, [np.zeros(6)] * 60)
    feed(b, [np.zeros(6)] * 60)
    steady = a.P[:6, :6].copy()
    # predict() across missing frames: the covariance grows with the time predicted over
    p1 = a.predict(60 * DT)
    p3 = a.predict(62 * DT)
    assert np.all(np.diag(p1.covariance) > np.diag(steady))
    assert np.all(np.diag(p3.covariance) > np.diag(p1.covariance))
    assert p3.seq == 60 and p3.raw is None and p3.t == pytest.approx(62 * DT)
    # update() after a gap of 3 dropped frames vs after a regular step
    after_gap = b.update(est(63 * DT, np.zeros(6), 61))
    c = WrenchKalmanFilter(cfg)
    feed(c, [np.zeros(6)] * 61)
    regular = c.P[:6, :6]
    assert np.all(np.diag(after_gap.covariance) > np.diag(regular))
    with pytest.raises(ValueError, match="backwards"):
        a.predict(10 * DT)
    with pytest.raises(RuntimeError):
        WrenchKalmanFilter().predict(0.0)


def test_long_gap_reinitializes():
    kf = WrenchKalmanFilter(KalmanConfig(max_gap=0.5))
    feed(kf, [np.zeros(6)] * 10)
    out = kf.update(est(5.0, unit(2, 40.0), 11))
    assert kf.reinit_count == 1 and out.wrench[2] == pytest.approx(40.0)


def test_dt_from_irregular_timestamps_matches_reference_random_walk():
    """The random-walk filter with jittered timestamps equals a hand-written Kalman filter
    whose Q is q_c * dt for each actual dt."""
    rng = np.random.default_rng(3)
    cfg = KalmanConfig(model="random_walk", bandwidth_hz=2.0, gate_probability=None)
    kf = WrenchKalmanFilter(cfg)
    times = np.cumsum(rng.uniform(0.01, 0.09, size=80))
    z = rng.normal(size=(80, 6)) * np.array(DEFAULT_MEASUREMENT_STD) + np.linspace(0, 3, 80)[:, None]
    outs = feed(kf, z, times)
    qc = (2 * math.pi * 2.0) ** 2 * np.diag(R_DEFAULT) / 30.0
    x, P = z[0].copy(), R_DEFAULT.copy()
    for k in range(1, 80):
        P = P + np.diag(qc * (times[k] - times[k - 1]))
        K = P @ np.linalg.inv(P + R_DEFAULT)
        x = x + K @ (z[k] - x)
        P = (np.eye(6) - K) @ P
        np.testing.assert_allclose(outs[k].wrench, x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(outs[k].covariance, P, rtol=1e-9, atol=1e-12)
        assert outs[k].t == times[k]


def test_cv_tracks_ramp_with_irregular_timestamps_and_random_walk_lags():
    rng = np.random.default_rng(4)
    times = np.cumsum(rng.uniform(0.02, 0.05, size=200))
    slope = 10.0  # N/s on Fz
    z = np.zeros((200, 6))
    z[:, 2] = slope * times
    bw = 3.0
    cv = WrenchKalmanFilter(KalmanConfig(model="constant_velocity", bandwidth_hz=bw))
    rw = WrenchKalmanFilter(KalmanConfig(model="random_walk", bandwidth_hz=bw))
    cv_out, rw_out = feed(cv, z, times), feed(rw, z, times)
    cv_err = abs(cv_out[-1].wrench[2] - z[-1, 2])
    rw_err = z[-1, 2] - rw_out[-1].wrench[2]
    assert cv.state[8] == pytest.approx(slope, rel=0.02)  # the rate state of Fz
    assert cv_err < 0.02
    # the random walk's steady ramp error is about slope / omega_c (a first-order low-pass)
    assert rw_err == pytest.approx(slope / (2 * math.pi * bw), rel=0.3)
    assert cv.gated_count == 0 and rw.gated_count == 0


def _measured_cutoff(model: str, bw: float) -> float:
    """-3 dB frequency (Hz) of the steady-state filter, from its amplitude response to sines at 30 Hz."""
    cfg = KalmanConfig(model=model, bandwidth_hz=bw, gate_probability=None)
    freqs = np.arange(0.25, 14.6, 0.5)
    gains = []
    n_settle, n_fit = 60, 90
    t = np.arange(n_settle + n_fit) * DT
    converged = WrenchKalmanFilter(cfg)
    feed(converged, [np.zeros(6)] * 150)  # reach the steady-state gain first
    for f in freqs:
        kf = copy.deepcopy(converged)
        u = np.sin(2 * np.pi * f * t)
        outs = feed_from(kf, u, 150)
        y = np.array([o.wrench[2] for o in outs])[n_settle:]
        basis = np.column_stack([np.sin(2 * np.pi * f * t[n_settle:]), np.cos(2 * np.pi * f * t[n_settle:])])
        coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
        gains.append(np.hypot(*coef))
    gains = np.array(gains)
    below = np.flatnonzero(gains < 1 / math.sqrt(2))
    i = below[0]
    assert i > 0 and np.all(gains[i:] < 1 / math.sqrt(2))
    g0, g1 = gains[i - 1], gains[i]
    return float(freqs[i - 1] + (g0 - 1 / math.sqrt(2)) / (g0 - g1) * (freqs[i] - freqs[i - 1]))


def feed_from(kf, u, k0):
    outs = []
    for k, v in enumerate(u):
        outs.append(kf.update(est((k0 + k) * DT, unit(2, v), k0 + k + 1)))
    return outs


@pytest.mark.parametrize("model", ["constant_velocity", "random_walk"])
@pytest.mark.parametrize("bw", [1.5, 6.0])
def test_bandwidth_mapping_gives_requested_cutoff(model, bw):
    measured = _measured_cutoff(model, bw)
    assert measured == pytest.approx(bw, rel=0.3)


def test_bandwidth_independent_of_measurement_cov():
    cov = np.diag([4.0, 0.1, 1.0, 0.01, 0.02, 0.003])
    cov[0, 2] = cov[2, 0] = 0.5  # correlated, as a validation residual covariance may be
    a = KalmanConfig(measurement_cov=cov)
    np.testing.assert_allclose(a.process_noise_density / np.diag(cov),
                               KalmanConfig().process_noise_density / np.diag(R_DEFAULT))
    kf = WrenchKalmanFilter(a)
    out = kf.update(est(0.0, np.zeros(6), 1))
    np.testing.assert_allclose(out.covariance, cov)  # initialized with R
    with pytest.raises(ValueError):
        KalmanConfig(measurement_cov=np.eye(5))
    with pytest.raises(ValueError):
        KalmanConfig(measurement_cov=-np.eye(6))
    with pytest.raises(ValueError):
        KalmanConfig(model="constant_acceleration")
    with pytest.raises(ValueError):
        KalmanConfig(bandwidth_hz=0.0)


def test_gate_threshold_is_chi2():
    assert KalmanConfig().gate_threshold == pytest.approx(scipy.stats.chi2.ppf(0.999, 6))
    assert KalmanConfig(gate_probability=0.99).gate_threshold == pytest.approx(16.812, abs=1e-3)


def test_nan_input_raises_and_reset_forgets():
    kf = WrenchKalmanFilter()
    feed(kf, [unit(1, 2.0)] * 10)
    with pytest.raises(ValueError):
        kf.update(est(math.nan, np.zeros(6), 11))
    bad = est(1.0, np.zeros(6), 11)
    object.__setattr__(bad, "wrench", np.array([np.nan, 0, 0, 0, 0, 0]))
    with pytest.raises(ValueError):
        kf.update(bad)
    with pytest.raises(ValueError):
        ExponentialSmoother(alpha=0.5).update(bad)
    with pytest.raises(ValueError):
        ButterworthFilter(cutoff_hz=5.0).update(bad)
    kf.update(est(1.0, unit(2, 30.0), 12))
    kf.reset()
    assert not kf.initialized and kf.gated_count == 0 and kf.reinit_count == 0
    out = kf.update(est(0.0, unit(3, 0.5), 1))  # an earlier time is fine after reset
    np.testing.assert_allclose(out.wrench, unit(3, 0.5))


def test_exponential_smoother():
    ema = ExponentialSmoother(alpha=0.25)
    outs = feed(ema, [np.zeros(6)] + [np.ones(6)] * 3)
    assert outs[0].wrench[0] == 0.0
    assert [round(o.wrench[0], 6) for o in outs[1:]] == [0.25, 0.4375, 0.578125]
    np.testing.assert_allclose(outs[1].covariance, R_DEFAULT * 0.25 / 1.75)
    assert outs[2].seq == 3 and np.all(outs[2].raw == 1.0)
    # with a time constant, a = 1 - exp(-dt / tau) from the actual dt
    tc = ExponentialSmoother(time_constant=0.1)
    tc.update(est(0.0, np.zeros(6)))
    o = tc.update(est(0.05, np.ones(6)))
    assert o.wrench[0] == pytest.approx(1 - math.exp(-0.5))
    with pytest.raises(ValueError):
        ExponentialSmoother()
    with pytest.raises(ValueError):
        ExponentialSmoother(alpha=0.5, time_constant=0.1)


def test_butterworth_streams_like_batch_sosfilt():
    bw = ButterworthFilter(order=2, cutoff_hz=3.0, fs=30.0)
    rng = np.random.default_rng(5)
    x = rng.normal(size=(120, 6)) + 5.0
    outs = np.array([o.wrench for o in feed(bw, x)])
    sos = scipy.signal.butter(2, 3.0, fs=30.0, output="sos")
    zi = scipy.signal.sosfilt_zi(sos)[:, None, :] * x[0][None, :, None]
    ref, _ = scipy.signal.sosfilt(sos, x.T, axis=-1, zi=zi)
    np.testing.assert_allclose(outs, ref.T, atol=1e-12)
    # constant input: no start-up transient; a 12 Hz sine is strongly attenuated
    bw.reset()
    const = np.array([o.wrench for o in feed(bw, [np.full(6, 2.0)] * 10)])
    np.testing.assert_allclose(const, 2.0, atol=1e-12)
    bw.reset()
    t = np.arange(300) * DT
    sine = np.outer(np.sin(2 * np.pi * 12.0 * t), np.ones(6))
    y = np.array([o.wrench for o in feed(bw, sine)])[60:]
    assert np.max(np.abs(y)) < 0.1
    assert 0.0 < bw.noise_gain < 1.0
    with pytest.raises(ValueError):
        ButterworthFilter(cutoff_hz=15.0, fs=30.0)


def test_filtered_source_on_mock_stretch():
    robot = MockStretch(seed=2)
    sensor = robot.wrench_sensor
    kf = WrenchKalmanFilter()
    src = FilteredSource(sensor, kf)
    assert src.read() is None  # nothing has arrived before the latency has passed
    seen = {}
    updates = 0
    lift0 = robot.get_status().position("lift")
    robot.move_to("lift", lift0 - 0.14, speed=0.05)  # into the mattress
    for _ in range(400):
        robot.sleep(0.01)
        raw = sensor.read()
        out = src.read()
        if raw is None:
            assert out is None
            continue
        assert (out.seq, out.t, out.frame) == (raw.seq, raw.t, raw.frame)
        assert out.age == pytest.approx(raw.age) and out.stale == raw.stale
        np.testing.assert_array_equal(out.raw, raw.wrench)
        if raw.seq in seen:  # the same estimate read again: the same filtered value
            np.testing.assert_array_equal(out.wrench, seen[raw.seq])
        else:
            updates += 1
            seen[raw.seq] = out.wrench.copy()
    assert updates == len(seen) > 100
    assert sensor.stats["delivered"] - updates <= 3  # the last few are still in flight
    assert kf.t == src.read().t  # the filter's state is at the newest estimate's capture time
    # filtered differs from raw (it is smoothing), and it sees the contact force
    last = src.read()
    assert not np.allclose(last.wrench, last.raw)
    assert np.linalg.norm(last.wrench[:3]) > 10.0


def test_filtered_source_with_baseline_and_stale_passthrough():
    robot = MockStretch(seed=1)
    src = FilteredSource(robot.wrench_sensor, ButterworthFilter(cutoff_hz=4.0))
    robot.sleep(0.5)
    first = src.read()
    robot.wrench_sensor.fail()
    robot.sleep(0.5)
    later = src.read()
    assert later.seq == first.seq or later.seq > first.seq
    assert later.stale and later.age > 0.2  # an old value is reported as old
    again = src.read()
    np.testing.assert_array_equal(again.wrench, later.wrench)
    assert again.seq == later.seq


def test_switching_model_smooths_holds_and_follows_ramps():
    """The default IMM: far less noise than the constant-velocity model alone (same 10 Hz)
    while the force holds, and it still follows a fast ramp with a bounded error."""
    rng = np.random.default_rng(0)
    std = np.array(DEFAULT_MEASUREMENT_STD)
    truth = np.zeros((210, 6))
    truth[90:120, 2] = np.arange(1, 31) * 2.0  # 60 N/s for 1 s, then hold at 60 N
    truth[120:, 2] = 60.0
    z = truth + std * rng.standard_normal((210, 6))
    sw = WrenchKalmanFilter()
    assert sw.config.model == "switching"
    cv = WrenchKalmanFilter(KalmanConfig(model="constant_velocity", bandwidth_hz=sw.config.bandwidth_hz))
    out_sw, mu = [], []
    for k in range(len(z)):
        out_sw.append(sw.update(est(k * DT, z[k], k + 1)).wrench)
        mu.append(sw.mode_probabilities)
    e_sw = np.array(out_sw) - truth
    e_cv = np.array([o.wrench for o in feed(cv, z)]) - truth
    mu = np.array(mu)
    assert np.allclose(mu.sum(axis=1), 1.0)
    # holds: the hold mode takes over and the error std drops well below the CV filter's
    assert mu[89, 0] > 0.9
    for hold in (slice(45, 90), slice(165, 210)):
        assert np.std(e_sw[hold, 2]) < 0.5 * np.std(e_cv[hold, 2])
    # the ramp: the move mode gains weight (measured 0.33 against 0.03 while holding) and the
    # error stays bounded, in units of the measurement noise on Fz (2.48 N): a 60 N/s ramp
    # moves 0.8 of it per frame
    sigma = std[2]
    assert mu[95:120, 1].mean() > 0.25 and mu[95:120, 1].mean() > 5 * mu[45:90, 1].mean()
    assert np.mean(np.abs(e_sw[100:120, 2])) < 1.6 * sigma  # measured 1.32
    assert np.max(np.abs(e_sw[135:, 2])) < 1.1 * sigma  # settled on the new level within 0.5 s; measured 0.98
    assert sw.gated_count == 0


def test_switching_config_is_validated():
    with pytest.raises(ValueError, match="hold_bandwidth_hz"):
        KalmanConfig(hold_bandwidth_hz=12.0, bandwidth_hz=10.0)
    with pytest.raises(ValueError, match="switch_rate_hz"):
        KalmanConfig(switch_rate_hz=0.0)
    with pytest.raises(ValueError, match="hold_bandwidth_hz"):
        KalmanConfig(hold_bandwidth_hz=float("nan"))
    # only the switching model has a hold mode: a CV filter may have any bandwidth
    assert KalmanConfig(model="constant_velocity", bandwidth_hz=0.2).bandwidth_hz == 0.2
    assert WrenchKalmanFilter(KalmanConfig(model="random_walk")).mode_probabilities.tolist() == [1.0]


def test_switching_model_with_repeated_timestamps_stays_finite():
    """Two frames stamped with the same time (dt = 0: no mode switching in between) must not
    drive the mode probabilities to 0/0, whatever the measurements."""
    kf = WrenchKalmanFilter()
    feed(kf, [np.zeros(6)] * 40)
    for k, value in enumerate([3.0, -3.0, 15.0, 0.0, 40.0]):
        out = kf.update(est(40 * DT, unit(2, value), 41 + k))
        assert np.all(np.isfinite(out.wrench)) and np.all(np.isfinite(out.covariance))
        assert kf.mode_probabilities.sum() == pytest.approx(1.0)
