"""Tests of robot_io.sim.sensor: the simulated wrench sensor with VFTS-like error."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from robot_io.sim.sensor import SimSensorConfig, SimulatedWrenchSensor
from robot_io.wrench import InvalidWrenchError, WrenchEstimate, WrenchSource

TRUTH = np.array([1.5, -2.0, 3.0, 0.1, -0.2, 0.05])


class FakeClock:
    """A settable clock (s)."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def truth_at(t: float) -> np.ndarray:
    """A time-varying true wrench (N, N·m)."""
    return np.array([np.sin(t), np.cos(2 * t), 3 + t, 0.1 * t, -0.2, 0.05 * np.sin(3 * t)])


def make(config: SimSensorConfig, seed: int = 0) -> tuple[SimulatedWrenchSensor, FakeClock]:
    clock = FakeClock()
    return SimulatedWrenchSensor(clock, config, seed=seed), clock


def run_captures(config: SimSensorConfig, n: int, seed: int = 0, truth: np.ndarray = TRUTH) -> tuple[np.ndarray, np.ndarray]:
    """Update exactly at the capture times k / rate_hz (latency 0 expected) and read each frame.

    Returns the capture times (n,) and the readings (n, 6).
    """
    assert config.latency_frames == 0 and config.drop_probability == 0.0
    sensor, clock = make(config, seed)
    times = np.empty(n)
    out = np.empty((n, 6))
    for k in range(n):
        clock.t = k / config.rate_hz
        sensor.update(clock.t, truth)
        est = sensor.read()
        assert est is not None and est.seq == k + 1
        times[k] = est.t
        out[k] = est.wrench
    return times, out


STATS_CFG = replace(SimSensorConfig(), latency_frames=0, drop_probability=0.0, bias_drift=(0.0, 0.0))
N_STATS = 20_000


@pytest.fixture(scope="module")
def errors_default() -> np.ndarray:
    _, readings = run_captures(STATS_CFG, N_STATS, seed=1)
    return readings - TRUTH


# --------------------------------------------------------------------------- config
def test_default_stds_give_paper_headline_rmse() -> None:
    cfg = SimSensorConfig()
    assert math.sqrt(sum(s**2 for s in cfg.force_std) / 3) == pytest.approx(1.688, rel=2e-3)  # RMS over axes
    assert math.sqrt(sum(s**2 for s in cfg.torque_std) / 3) == pytest.approx(0.185, rel=2e-3)
    # Proportions of the paper's per-axis RMSE (Fx 1.221, Fy 0.940, Fz 2.484; Tx 0.134, Ty 0.289, Tz 0.040).
    np.testing.assert_allclose(np.array(cfg.force_std) / cfg.force_std[0], np.array([1.221, 0.940, 2.484]) / 1.221, rtol=2e-3)
    np.testing.assert_allclose(np.array(cfg.torque_std) / cfg.torque_std[0], np.array([0.134, 0.289, 0.040]) / 0.134, rtol=5e-3)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"rate_hz": -30.0}, "rate_hz"),
        ({"rate_hz": float("nan")}, "rate_hz"),
        ({"noise_scale": -1.0}, "noise_scale"),
        ({"force_std": (0.7, -0.5, 1.4)}, r"force_std\[1\]"),
        ({"force_std": (0.7, 0.5)}, "force_std"),
        ({"torque_std": (0.1, 0.1, float("inf"))}, r"torque_std\[2\]"),
        ({"correlated_fraction": 1.5}, "correlated_fraction"),
        ({"correlated_fraction": -0.1}, "correlated_fraction"),
        ({"correlation_time": 0.0}, "correlation_time"),
        ({"latency_frames": -1}, "latency_frames"),
        ({"latency_frames": 1.5}, "latency_frames"),
        ({"bias_drift": (0.02, -0.002)}, r"bias_drift\[1\]"),
        ({"drop_probability": 1.2}, "drop_probability"),
        ({"stale_after": 0.0}, "stale_after"),
        ({"stale_after": "0.2"}, "stale_after"),
    ],
)
def test_bad_config_raises_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        SimSensorConfig(**kwargs)


def test_config_coerces_lists_to_tuples_and_helpers() -> None:
    cfg = SimSensorConfig(force_std=[1, 2, 3], latency_frames=np.int64(1))  # type: ignore[arg-type]
    assert cfg.force_std == (1.0, 2.0, 3.0) and type(cfg.latency_frames) is int
    assert hash(cfg) == hash(SimSensorConfig(force_std=(1.0, 2.0, 3.0), latency_frames=1))
    assert SimSensorConfig().scaled(2.0).noise_scale == 2.0
    assert SimSensorConfig().scaled(2.0).scaled(0.5).noise_scale == 0.5  # sets, not multiplies
    with pytest.raises(ValueError, match="noise_scale"):
        SimSensorConfig().scaled(-1.0)
    n = SimSensorConfig.noiseless(rate_hz=50.0)
    assert n.rate_hz == 50.0 and n.latency_frames == 0 and n.drop_probability == 0.0
    assert n.bias_drift == (0.0, 0.0) and not np.any(n.std)
    assert SimSensorConfig().latency == pytest.approx(2 / 30)


def test_constructor_rejects_bad_arguments() -> None:
    with pytest.raises(TypeError, match="clock"):
        SimulatedWrenchSensor(0.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="SimSensorConfig"):
        SimulatedWrenchSensor(FakeClock(), {"rate_hz": 30})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="seed"):
        SimulatedWrenchSensor(FakeClock(), seed=-1)


# --------------------------------------------------------------------------- noiseless timing
def test_is_a_wrench_source_and_none_before_first_capture() -> None:
    sensor, clock = make(SimSensorConfig())
    assert isinstance(sensor, WrenchSource)
    assert sensor.read() is None
    clock.t = 1.0
    assert sensor.read() is None  # nothing captured yet, whatever the time
    sensor.update(1.0, TRUTH)
    assert sensor.read() is None  # captured but still in flight (latency 2 frames)


def test_noiseless_gives_exact_truth_at_capture_times() -> None:
    cfg = SimSensorConfig.noiseless(rate_hz=50.0)
    sensor, clock = make(cfg)
    dt = 0.005  # 4 physics steps per frame
    seen: list[WrenchEstimate] = []
    for i in range(400):
        t = i * dt
        clock.t = t
        sensor.update(t, truth_at(t))
        est = sensor.read()
        assert est is not None
        if not seen or est.seq != seen[-1].seq:
            seen.append(est)
        else:
            assert est.t == seen[-1].t  # the same measurement keeps its capture time
        np.testing.assert_array_equal(est.wrench, truth_at(est.t))  # exact, at the capture time
        assert est.frame == "sensor" and est.covariance.shape == (6, 6)
        assert est.age == pytest.approx(t - est.t)
    seqs = [e.seq for e in seen]
    assert seqs == list(range(1, len(seen) + 1))
    times = np.array([e.t for e in seen])
    assert times[0] == 0.0
    np.testing.assert_allclose(np.diff(times), 1 / 50.0, atol=1e-12)
    assert len(seen) == 100
    np.testing.assert_array_equal(seen[-1].raw, seen[-1].wrench)


def test_t_is_capture_time_not_read_time() -> None:
    sensor, clock = make(SimSensorConfig.noiseless(rate_hz=10.0))
    sensor.update(0.0, TRUTH)
    clock.t = 0.07
    est = sensor.read()
    assert est is not None and est.t == 0.0 and est.age == pytest.approx(0.07)
    sensor.update(0.07, TRUTH + 1)  # no capture due until 0.1
    assert sensor.read().t == 0.0  # type: ignore[union-attr]


def test_unaligned_physics_step_captures_on_the_rate_grid() -> None:
    """30 Hz with 5 ms steps: captures at the first step after each grid time, period 1/30 on average."""
    sensor, clock = make(SimSensorConfig.noiseless(rate_hz=30.0))
    times = []
    for i in range(2001):  # 10 s
        clock.t = i * 0.005
        sensor.update(clock.t, truth_at(clock.t))
        est = sensor.read()
        if not times or est.t != times[-1]:  # type: ignore[union-attr]
            times.append(est.t)  # type: ignore[union-attr]
    d = np.diff(times)
    assert np.all(d > 1 / 30 - 0.005 - 1e-9) and np.all(d < 1 / 30 + 0.005 + 1e-9)
    assert len(times) == 301  # 0 .. 10 s inclusive at 30 Hz
    assert sensor.stats == {"captured": 301, "delivered": 301, "dropped": 0}


@pytest.mark.parametrize("k", [1, 2, 3])
def test_latency(k: int) -> None:
    cfg = replace(SimSensorConfig.noiseless(rate_hz=30.0), latency_frames=k)
    sensor, clock = make(cfg)
    sensor.update(0.0, TRUTH)
    lat = k / 30.0
    clock.t = lat - 1e-4
    assert sensor.read() is None
    clock.t = lat
    est = sensor.read()
    assert est is not None and est.t == 0.0 and est.seq == 1 and est.age == pytest.approx(lat)
    # Second capture at 1/30 s becomes readable at 1/30 + lat, not before.
    sensor.update(1 / 30, TRUTH + 1)
    clock.t = 1 / 30 + lat - 1e-4
    assert sensor.read().seq == 1  # type: ignore[union-attr]
    clock.t = 1 / 30 + lat + 1e-4
    est = sensor.read()
    assert est.seq == 2 and est.t == pytest.approx(1 / 30)  # type: ignore[union-attr]
    np.testing.assert_array_equal(est.wrench, TRUTH + 1)  # type: ignore[union-attr]


def test_the_errors_derive_from_the_papers_axis_wise_table() -> None:
    """One copy of the paper's axis-wise figures (VFTS-Net, tendon: Fx 1.221, Fy 0.940, Fz
    2.484 N, Tx 0.134, Ty 0.289, Tz 0.040 N·m; pneumatic 0.440, 0.530, 1.219, 0.055, 0.067,
    0.019); the defaults are those figures, the Kalman filter's and the live sensor's too."""
    from estimator.deployment.filtering import DEFAULT_MEASUREMENT_STD
    from estimator.deployment.live import PAPER_LEVEL_COV
    from robot_io import DEFAULT_ERROR_FRACTION, PAPER_AXIS_RMSE, default_error_std, paper_error_std

    assert PAPER_AXIS_RMSE["tendon"] == (1.221, 0.940, 2.484, 0.134, 0.289, 0.040)
    assert PAPER_AXIS_RMSE["pneumatic"] == (0.440, 0.530, 1.219, 0.055, 0.067, 0.019)
    assert DEFAULT_ERROR_FRACTION == 1.0
    np.testing.assert_allclose(SimSensorConfig().std, paper_error_std("tendon"))
    pneumatic = SimSensorConfig.for_gripper("pneumatic", latency_frames=3)
    np.testing.assert_allclose(pneumatic.std, paper_error_std("pneumatic"))
    assert pneumatic.latency_frames == 3 and SimSensorConfig.for_gripper("tendon") == SimSensorConfig()
    # the paper's own error, in its Table I form (RMS over axes), at the default noise scale
    full = SimSensorConfig().std
    assert math.sqrt(np.mean(full[:3] ** 2)) == pytest.approx(1.688, abs=5e-4)
    assert math.sqrt(np.mean(full[3:] ** 2)) == pytest.approx(0.185, abs=5e-4)
    assert DEFAULT_MEASUREMENT_STD == default_error_std("tendon")
    np.testing.assert_allclose(np.sqrt(np.diag(PAPER_LEVEL_COV)), default_error_std("tendon"))
    with pytest.raises(ValueError, match="unknown gripper 'hydraulic'"):
        SimSensorConfig.for_gripper("hydraulic")


def test_default_latency_in_a_stepped_simulation() -> None:
    sensor, clock = make(replace(SimSensorConfig.noiseless(), latency_frames=2))
    for i in range(400):
        clock.t = i * 0.005
        sensor.update(clock.t, truth_at(clock.t))
        est = sensor.read()
        if est is not None:
            assert 2 / 30 - 1e-9 <= est.age < 2 / 30 + 1 / 30 + 0.005 + 1e-9
        else:
            assert clock.t < 2 / 30


# --------------------------------------------------------------------------- statistics
def test_error_rms_matches_config(errors_default: np.ndarray) -> None:
    rms = np.sqrt(np.mean(errors_default**2, axis=0))
    np.testing.assert_allclose(rms, STATS_CFG.std, rtol=0.05)
    assert math.sqrt(np.mean(rms[:3] ** 2)) == pytest.approx(1.688, rel=0.03)  # RMS over axes, as the paper
    assert math.sqrt(np.mean(rms[3:] ** 2)) == pytest.approx(0.185, rel=0.03)
    assert np.all(np.abs(errors_default.mean(axis=0)) < 0.1 * STATS_CFG.std)  # unbiased without drift


def test_noise_scale_two_doubles_the_error() -> None:
    _, readings = run_captures(STATS_CFG.scaled(2.0), N_STATS, seed=1)
    rms = np.sqrt(np.mean((readings - TRUTH) ** 2, axis=0))
    np.testing.assert_allclose(rms, 2.0 * STATS_CFG.std, rtol=0.05)


def test_noise_scale_zero_is_exact() -> None:
    _, readings = run_captures(STATS_CFG.scaled(0.0), 50, seed=1)
    np.testing.assert_array_equal(readings, np.tile(TRUTH, (50, 1)))


def test_lag1_autocorrelation_matches_ar1_theory(errors_default: np.ndarray) -> None:
    e = errors_default / errors_default.std(axis=0)
    lag1 = np.mean(e[1:] * e[:-1], axis=0)
    theory = STATS_CFG.correlated_fraction * math.exp(-(1 / STATS_CFG.rate_hz) / STATS_CFG.correlation_time)
    assert theory == pytest.approx(0.423, abs=1e-3)
    np.testing.assert_allclose(lag1, theory, atol=0.05)
    # Far apart (2 s = 10 time constants) the errors are uncorrelated.
    lag60 = np.mean(e[60:] * e[:-60], axis=0)
    assert np.all(np.abs(lag60) < 0.06)


def test_fully_white_and_fully_correlated_extremes() -> None:
    white = replace(STATS_CFG, correlated_fraction=0.0)
    _, r = run_captures(white, 5000, seed=3)
    e = (r - TRUTH) / white.std
    assert np.all(np.abs(np.mean(e[1:] * e[:-1], axis=0)) < 0.08)
    corr = replace(STATS_CFG, correlated_fraction=1.0)
    _, r = run_captures(corr, 5000, seed=3)
    e = (r - TRUTH) / corr.std
    np.testing.assert_allclose(np.mean(e[1:] * e[:-1], axis=0) / np.mean(e**2, axis=0), math.exp(-1 / 6), atol=0.05)


def test_bias_drift_is_a_random_walk() -> None:
    cfg = replace(STATS_CFG, force_std=(0.0, 0.0, 0.0), torque_std=(0.0, 0.0, 0.0), bias_drift=(0.02, 0.002))
    times, r = run_captures(cfg, 10_000, seed=4)
    err = r - TRUTH
    assert np.all(err[0] == 0.0)  # the bias starts at zero
    inc = np.diff(err, axis=0) / np.sqrt(np.diff(times))[:, None]
    np.testing.assert_allclose(inc.std(axis=0), [0.02] * 3 + [0.002] * 3, rtol=0.05)
    # Scaled with noise_scale like the other terms.
    _, r2 = run_captures(cfg.scaled(3.0), 10_000, seed=4)
    np.testing.assert_allclose(r2 - TRUTH, 3.0 * err, rtol=1e-9, atol=1e-12)


def test_covariance_is_scaled_diagonal_variance() -> None:
    for scale in (1.0, 2.0, 0.0):
        sensor, clock = make(replace(STATS_CFG, noise_scale=scale))
        sensor.update(0.0, TRUTH)
        cov = sensor.read().covariance  # type: ignore[union-attr]
        np.testing.assert_allclose(cov, np.diag((scale * STATS_CFG.std) ** 2 + 1e-9), rtol=1e-12, atol=0)
        assert np.all(np.linalg.eigvalsh(cov) > 0)


# --------------------------------------------------------------------------- determinism
def readings_of(seed: int, n: int = 300) -> np.ndarray:
    sensor, clock = make(SimSensorConfig(), seed)
    rows = []
    for i in range(n):
        clock.t = i * 0.005
        sensor.update(clock.t, truth_at(clock.t))
        est = sensor.read()
        if est is not None:
            rows.append([est.t, est.seq, *est.wrench])
    return np.array(rows)


def test_same_seed_same_readings_different_seed_different() -> None:
    a, b, c = readings_of(7), readings_of(7), readings_of(8)
    assert a.shape[0] > 10
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_reset_repeats_or_reseeds() -> None:
    sensor, clock = make(STATS_CFG, seed=5)
    first = []
    for k in range(20):
        clock.t = k / 30
        sensor.update(clock.t, TRUTH)
        first.append(sensor.read().wrench)  # type: ignore[union-attr]
    sensor.reset()
    assert sensor.read() is None and sensor.stats["captured"] == 0
    again = []
    for k in range(20):
        clock.t = k / 30
        sensor.update(clock.t, TRUTH)
        again.append(sensor.read().wrench)  # type: ignore[union-attr]
    np.testing.assert_array_equal(first, again)
    sensor.reset(seed=6)
    sensor.update(0.0, TRUTH)
    assert sensor.seed == 6 and not np.array_equal(sensor.read().wrench, first[0])  # type: ignore[union-attr]


def test_readings_are_copies() -> None:
    sensor, clock = make(SimSensorConfig.noiseless())
    sensor.update(0.0, TRUTH)
    est = sensor.read()
    est.wrench[:] = 0.0  # type: ignore[union-attr]
    np.testing.assert_array_equal(sensor.read().wrench, TRUTH)  # type: ignore[union-attr]


# --------------------------------------------------------------------------- drops and failures
def test_drops_are_about_half_and_seq_counts_delivered() -> None:
    cfg = replace(SimSensorConfig.noiseless(), drop_probability=0.5)
    sensor, clock = make(cfg, seed=2)
    n = 2000
    seqs = []
    for k in range(n):
        clock.t = k / 30
        sensor.update(clock.t, truth_at(clock.t))
        est = sensor.read()
        if est is not None and (not seqs or est.seq != seqs[-1]):
            seqs.append(est.seq)
    st = sensor.stats
    assert st["captured"] == n and st["delivered"] + st["dropped"] == n
    # Binomial(2000, 0.5): std 22.4; 5 sigma bounds.
    assert 888 <= st["dropped"] <= 1112
    assert seqs == list(range(1, st["delivered"] + 1))


def test_default_drop_rate_is_small() -> None:
    sensor, clock = make(SimSensorConfig(), seed=0)
    for k in range(3000):
        clock.t = k / 30
        sensor.update(clock.t, TRUTH)
    # Binomial(3000, 0.02): mean 60, std 7.7.
    assert 25 <= sensor.stats["dropped"] <= 95


def test_fail_keeps_last_estimate_which_turns_stale() -> None:
    cfg = SimSensorConfig.noiseless(stale_after=0.2)
    sensor, clock = make(cfg)
    for k in range(10):
        clock.t = k / 30
        sensor.update(clock.t, truth_at(clock.t))
    last = sensor.read()
    assert last is not None and last.seq == 10 and not last.stale
    sensor.fail()
    assert sensor.failed
    ages = []
    for i in range(1, 40):
        clock.t = 9 / 30 + i * 0.01
        sensor.update(clock.t, truth_at(clock.t))
        est = sensor.read()
        assert est is not None and est.seq == last.seq and est.t == last.t
        np.testing.assert_array_equal(est.wrench, last.wrench)
        assert est.stale == (est.age > 0.2)
        ages.append(est.age)
    assert np.all(np.diff(ages) > 0) and ages[-1] > 0.2 and ages[0] < 0.2
    assert sensor.stats["captured"] == 10
    sensor.recover()
    clock.t += 0.005
    sensor.update(clock.t, truth_at(clock.t))
    est = sensor.read()
    assert est.seq == 11 and est.t == clock.t and not est.stale  # type: ignore[union-attr]


# --------------------------------------------------------------------------- bad input
def test_nan_or_misshapen_truth_raises() -> None:
    sensor, _ = make(SimSensorConfig())
    bad = TRUTH.copy()
    bad[2] = np.nan
    with pytest.raises(InvalidWrenchError, match="true_wrench.*Fz"):
        sensor.update(0.0, bad)
    with pytest.raises(InvalidWrenchError, match=r"true_wrench must have shape \(6,\)"):
        sensor.update(0.0, np.zeros(3))
    assert sensor.stats["captured"] == 0  # nothing was captured from a bad wrench


def test_bad_time_raises() -> None:
    sensor, _ = make(SimSensorConfig())
    with pytest.raises(ValueError, match="finite"):
        sensor.update(float("nan"), TRUTH)
    sensor.update(1.0, TRUTH)
    sensor.update(0.5, TRUTH)  # earlier than the next due capture: ignored cheaply
    assert sensor.stats["captured"] == 1
