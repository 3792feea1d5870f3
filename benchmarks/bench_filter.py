"""How much the wrench filters cut the simulated VFTS error, and how much lag they add.

Each run drives a ``MockStretch`` (default sensor: the paper's test-set error, half of it
AR(1)-correlated with a 0.2 s time constant, 2 frames latency, 2 % dropped frames, bias drift)
through repeated presses of the gripper into the mattress and releases, at different speeds
(1.5 to 6 cm/s) and depths (0.5 to 3 cm past the touch), with holds in between. Every physics
step the TRUE sensor-frame wrench is recorded with its time; each new estimate (new ``seq``) of
the sensor is paired with the truth at its capture time ``t`` (the sensor samples the truth at
exactly such a step). The filters then run, causally and in order, over the new estimates.

Reported per filter, over all runs:

- ``RMSE F`` (N): sqrt(mean ||F_est - F_true||²), Euclidean over the three force axes;
  ``RMSE T`` (N·m) likewise for the torques; ``vs raw`` the relative change.
- ``lag xc-true`` (ms): the time shift that maximizes the cross-correlation of filtered and the
  TRUE wrench (mean removed per run, summed over the three force axes, both resampled onto a
  1 ms grid by linear interpolation so the shift is not limited to whole frames). The
  baselines' settings are chosen (by bisection) so that this lag equals the Kalman filter's.
- ``lag xc-raw`` (ms): the same against raw. It is printed but not used to match: the white
  part of the raw error correlates with the filtered value at zero shift (the impulse response
  of a smoother peaks there), which pulls this estimate toward 0.
- ``ramp`` (ms): the delay while the true force changes faster than 20 N/s on an axis (touch,
  press, release): the error along the direction of change over the rate, rate-weighted. It
  checks the cross-correlation figure where lag matters most; raw reads slightly below 0 (noise).
- ``touch`` (ms) and ``false``: how a guarded move with a 3 N threshold and a debounce of 3
  estimates would see each press: the mean delay from the true |F| (relative to the air)
  crossing 3 N to the estimate completing the first 3 filtered estimates above it (negative if
  noise fires early; the debounce alone costs 2 frames, 67 ms, on raw), and the number of such
  detections while the true |F| is below 1 N. Not part of the goal; it shows what the smoothing
  costs and buys at a touch.
- ``lag gd`` (ms): the low-frequency group delay, the first moment ``sum k h_k / sum h_k`` of
  the filter's impulse response at 30 Hz (gate off, after convergence), for comparison. The
  switching model is not linear: a tiny impulse leaves it in its hold mode, so its ``gd`` is the
  hold mode's; a real change of force moves it to the move mode, which the xc-true lag measures.

The latency of the sensor (2 frames) is not part of either figure: errors are taken against the
truth at each estimate's capture time. Also printed: a sweep of the Kalman bandwidths for the
three models (the constant-velocity model alone, at 6 Hz, is also in the main table), and whether
the issue's goal is met (Kalman: RMSE F and RMSE T at least 20 % below raw,
xc-true and ramp lag <= 33.3 ms, and lower RMSE F and T than both baselines at equal lag).

Run: python benchmarks/bench_filter.py [--seeds 5] [--first-seed 0]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import scipy.signal

from estimator.deployment.filtering import ButterworthFilter, ExponentialSmoother, KalmanConfig, WrenchKalmanFilter
from robot_io.sim import MockStretch
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.wrench import WrenchEstimate
from robot_io.util.cli import OneLineParser, nonneg_int, positive_int, run_script

FRAME_S = 1.0 / CAMERA_RATE_HZ
#: (speed m/s, depth past the touch m, hold s): the presses of one run, in order.
#: Speeds stay within 1.5 to 6 cm/s (the guarded moves of this library descend at 3 cm/s); the
#: mattress is stiff (about 12 N per cm), so a 6 cm/s press ramps the force at about 70 N/s.
PRESSES = [(0.015, 0.010, 1.5), (0.05, 0.02, 1.0), (0.03, 0.015, 0.5), (0.03, 0.03, 2.0),
           (0.04, 0.005, 1.0), (0.02, 0.025, 0.5), (0.06, 0.012, 1.5)]
TOUCH_BELOW_START = 0.125  # lift travel (m) from the default start to the mattress, about


def record_run(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One run: (t (n,), raw (n, 6), truth at t (n, 6)) for each new estimate, in order."""
    robot = MockStretch(seed=seed)
    sensor = robot.wrench_sensor
    dt = robot.config.physics_dt
    truth: dict[int, np.ndarray] = {}
    ts, raws, last_seq = [], [], 0

    def step_for(seconds: float) -> None:
        nonlocal last_seq
        for _ in range(int(round(seconds / dt))):
            robot.sleep(dt)
            truth[round(robot.now() / dt)] = robot.true_wrench()
            est = sensor.read()
            if est is not None and est.seq != last_seq:
                last_seq = est.seq
                ts.append(est.t)
                raws.append(est.wrench)

    truth[round(robot.now() / dt)] = robot.true_wrench()
    lift0 = robot.get_status().position("lift")
    rng = np.random.default_rng([seed, 7])
    step_for(1.0)
    above = lift0 - TOUCH_BELOW_START + 0.02
    robot.move_to("lift", above, speed=0.1)
    step_for(abs(lift0 - above) / 0.1 + 1.0)
    for speed, depth, hold in PRESSES:
        depth *= rng.uniform(0.8, 1.2)
        target = lift0 - TOUCH_BELOW_START - depth
        robot.move_to("lift", target, speed=speed)
        step_for((above - target) / speed + hold + 0.3)
        robot.move_to("lift", above, speed=speed)
        step_for((above - target) / speed + 0.7)
    t = np.array(ts)
    true = np.array([truth[round(x / dt)] for x in t])
    return t, np.array(raws), true


def run_filter(filt, t: np.ndarray, raw: np.ndarray) -> np.ndarray:
    cov = np.eye(6)
    out = np.empty_like(raw)
    for k in range(len(t)):
        out[k] = filt.update(WrenchEstimate(t=float(t[k]), wrench=raw[k], covariance=cov, seq=k + 1)).wrench
    return out


def xcorr_lag(runs: list[tuple[np.ndarray, np.ndarray, np.ndarray]], filtered: list[np.ndarray], max_lag_s: float = 0.3,
              ref: int = 2) -> float:
    """Shift (s) maximizing the force-axes cross-correlation of filtered vs the truth (``ref=2``)
    or vs raw (``ref=1``), on a 1 ms grid."""
    res = 0.001
    n_lag = int(max_lag_s / res)
    total = np.zeros(2 * n_lag + 1)
    for run, filt in zip(runs, filtered):
        t, raw = run[0], run[ref]
        grid = np.arange(t[0], t[-1], res)
        for ax in range(3):
            a = np.interp(grid, t, filt[:, ax])
            b = np.interp(grid, t, raw[:, ax])
            a, b = a - a.mean(), b - b.mean()
            c = scipy.signal.correlate(a, b, mode="full", method="fft")
            mid = len(b) - 1  # index of zero shift
            total += c[mid - n_lag: mid + n_lag + 1]
    lags = np.arange(-n_lag, n_lag + 1) * res
    return float(lags[int(np.argmax(total))])


def group_delay(make) -> float:
    """First moment of the Fz impulse response (s) at 30 Hz, after 300 zero frames."""
    filt = make()
    n0, n1 = 300, 300
    t = np.arange(n0 + n1) * FRAME_S
    z = np.zeros((n0 + n1, 6))
    z[n0] = 1e-6  # tiny, so no gate could reject it
    out = run_filter(filt, t, z)[n0:, 2]
    return float(np.sum(np.arange(n1) * out) / np.sum(out) * FRAME_S)


def ramp_lag(runs, filtered, min_rate: float = 20.0) -> float:
    """Mean delay (s) while the true force changes faster than ``min_rate`` N/s on an axis: the
    error along the direction of change divided by the rate, averaged weighted by the rate."""
    num = den = 0.0
    for (t, _, true), filt in zip(runs, filtered):
        rate = np.gradient(true[:, :3], t, axis=0)
        fast = np.abs(rate) > min_rate
        num += float(np.sum(((true[:, :3] - filt[:, :3]) * np.sign(rate))[fast]))
        den += float(np.sum(np.abs(rate)[fast]))
    return num / den


def touch_delay(runs, filtered, threshold: float = 3.0, debounce: int = 3) -> tuple[float, int]:
    """How a guarded move would see each touch: (mean delay s, false detections).

    The force is taken relative to the run's first true value (in the air). For each upward
    crossing of ``threshold`` N by the true |F|, the delay is from that crossing to the
    estimate that completes the first run of ``debounce`` consecutive filtered |F| above the
    threshold (searched from 0.5 s before the crossing, so early detections count as negative).
    A false detection is such a run while the true |F| stays below a third of the threshold."""
    delays: list[float] = []
    false = 0
    for (t, _, true), filt in zip(runs, filtered):
        air = true[0, :3]
        f_true = np.linalg.norm(true[:, :3] - air, axis=1)
        f_filt = np.linalg.norm(filt[:, :3] - air, axis=1)
        window = np.ones(debounce, int)
        above = np.convolve(f_filt > threshold, window, "valid") == debounce  # above[i]: i .. i+debounce-1
        for k in np.flatnonzero((f_true[1:] >= threshold) & (f_true[:-1] < threshold)) + 1:
            k0 = max(int(np.searchsorted(t, t[k] - 0.5)), 0)
            hits = np.flatnonzero(above[k0:])
            if len(hits):
                delays.append(t[k0 + hits[0] + debounce - 1] - t[k])
        quiet = np.convolve(f_true < threshold / 3.0, window, "valid") == debounce
        alarm = above & quiet
        false += int(np.sum(alarm[1:] & ~alarm[:-1]) + alarm[0])
    return float(np.mean(delays)), false


def rmse(runs, filtered) -> tuple[float, float]:
    ef = np.concatenate([np.sum((f[:, :3] - r[2][:, :3]) ** 2, axis=1) for r, f in zip(runs, filtered)])
    et = np.concatenate([np.sum((f[:, 3:] - r[2][:, 3:]) ** 2, axis=1) for r, f in zip(runs, filtered)])
    return math.sqrt(ef.mean()), math.sqrt(et.mean())


def evaluate(make, runs):
    filtered = [run_filter(make(), t, raw) for t, raw, _ in runs]
    f, tq = rmse(runs, filtered)
    return f, tq, xcorr_lag(runs, filtered), xcorr_lag(runs, filtered, ref=1)


def match_lag(make_with, lo: float, hi: float, target: float, runs, increasing: bool, iters: int = 14):
    """Bisection on a scalar setting so that the xc-true lag equals ``target``; returns (setting, result)."""
    best = None
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        res = evaluate(lambda: make_with(mid), runs)
        if best is None or abs(res[2] - target) < abs(best[1][2] - target):
            best = (mid, res)
        if (res[2] < target) == increasing:
            lo = mid
        else:
            hi = mid
    # also try the ends, in case the target is out of reach
    for end in (lo, hi):
        res = evaluate(lambda: make_with(end), runs)
        if abs(res[2] - target) < abs(best[1][2] - target):
            best = (end, res)
    return best


def main() -> None:
    ap = OneLineParser(prog="bench_filter", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=positive_int, default=5, help="seeded runs, from --first-seed on")
    ap.add_argument("--first-seed", type=nonneg_int, default=0,
                    help="seed of the first run; the defaults were chosen on seeds 0-4, so e.g. 100 gives held-out runs")
    args = ap.parse_args()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    runs = [record_run(s) for s in seeds]
    n = sum(len(r[0]) for r in runs)
    dur = sum(r[0][-1] - r[0][0] for r in runs)
    peak = max(float(np.max(np.linalg.norm(r[2][:, :3], axis=1))) for r in runs)
    print(f"{args.seeds} runs (seeds {seeds.start}-{seeds.stop - 1}), {n} new estimates over {dur:.0f} s of simulated "
          f"presses; peak true |F| {peak:.1f} N")

    print("\nKalman sweep (RMSE F N, RMSE T N·m, lag xc-true ms, xc-raw ms, gd ms, gated share); "
          "switching: move-mode bandwidth / hold-mode bandwidth")
    sweep = [("constant_velocity", dict(bandwidth_hz=bw)) for bw in (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)]
    sweep += [("random_walk", dict(bandwidth_hz=bw)) for bw in (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)]
    sweep += [("switching", dict(bandwidth_hz=bw)) for bw in (6.0, 8.0, 10.0, 12.0, 14.0)]
    sweep += [("switching", dict(hold_bandwidth_hz=h)) for h in (0.1, 0.2, 0.5, 1.0)]
    sweep += [("switching", dict(switch_rate_hz=r)) for r in (0.3, 3.0)]
    for model, kw in sweep:
        cfg = KalmanConfig(model=model, **kw)
        bw = cfg.bandwidth_hz
        label = f"{bw:4.1f} Hz" if model != "switching" else (
            f"{bw:4.1f}/{cfg.hold_bandwidth_hz:3.1f} Hz, {cfg.switch_rate_hz:g} switches/s")
        filters = [WrenchKalmanFilter(cfg) for _ in runs]
        filtered = [run_filter(k, t, raw) for k, (t, raw, _) in zip(filters, runs)]
        f, tq = rmse(runs, filtered)
        lag = xcorr_lag(runs, filtered)
        lag_raw = xcorr_lag(runs, filtered, ref=1)
        gd = group_delay(lambda: WrenchKalmanFilter(replace_gate(cfg)))
        gated = sum(k.gated_count for k in filters) / n
        print(f"  {model:17s} {label:32s} {f:6.3f}  {tq:6.4f}  {lag * 1e3:6.1f}  {lag_raw * 1e3:6.1f}  {gd * 1e3:6.1f}  {gated:6.2%}")

    raw_f, raw_t = rmse(runs, [r[1] for r in runs])
    default = KalmanConfig()
    raw_lags = xcorr_lag(runs, [r[1] for r in runs]), 0.0
    kal_f, kal_t, kal_lag, kal_lr = evaluate(lambda: WrenchKalmanFilter(default), runs)
    kal_gd = group_delay(lambda: WrenchKalmanFilter(replace_gate(default)))
    tau, (ema_f, ema_t, ema_lag, ema_lr) = match_lag(lambda x: ExponentialSmoother(time_constant=x), 1e-4, 0.3, kal_lag, runs, increasing=True)
    ema_gd = group_delay(lambda: ExponentialSmoother(time_constant=tau))
    fc, (bw_f, bw_t, bw_lag, bw_lr) = match_lag(lambda x: ButterworthFilter(order=2, cutoff_hz=x, fs=CAMERA_RATE_HZ), 0.5, 14.9,
                                                kal_lag, runs, increasing=False)
    bw_gd = group_delay(lambda: ButterworthFilter(order=2, cutoff_hz=fc, fs=CAMERA_RATE_HZ))

    print(f"\nAt the default KalmanConfig (model={default.model}, bandwidth {default.bandwidth_hz} Hz, hold "
          f"{default.hold_bandwidth_hz} Hz, {default.switch_rate_hz:g} switches/s); "
          "baselines set to the Kalman filter's xc-true lag")
    print(f"  {'filter':44s} {'RMSE F':>7s} {'vs raw':>7s} {'RMSE T':>7s} {'vs raw':>7s} {'xc-true':>8s} {'xc-raw':>7s} {'gd':>6s} {'ramp':>6s} {'touch':>6s} {'false':>5s}  (lags ms)")
    cv_cfg = KalmanConfig(model="constant_velocity", bandwidth_hz=6.0)
    cv_f, cv_t, cv_lag, cv_lr = evaluate(lambda: WrenchKalmanFilter(cv_cfg), runs)
    cv_gd = group_delay(lambda: WrenchKalmanFilter(replace_gate(cv_cfg)))
    def timing(make) -> tuple[float, float, int]:
        out = [r[1] for r in runs] if make is None else [run_filter(make(), t, raw) for t, raw, _ in runs]
        return (ramp_lag(runs, out), *touch_delay(runs, out))

    rows = [
        ("raw", raw_f, raw_t, raw_lags[0], raw_lags[1], 0.0, timing(None)),
        (f"Kalman ({default.model}, {default.bandwidth_hz:g}/{default.hold_bandwidth_hz:g} Hz)",
         kal_f, kal_t, kal_lag, kal_lr, kal_gd, timing(lambda: WrenchKalmanFilter(default))),
        ("Kalman (constant_velocity alone, 6 Hz)", cv_f, cv_t, cv_lag, cv_lr, cv_gd,
         timing(lambda: WrenchKalmanFilter(cv_cfg))),
        (f"exponential (tau {tau * 1e3:.1f} ms)", ema_f, ema_t, ema_lag, ema_lr, ema_gd,
         timing(lambda: ExponentialSmoother(time_constant=tau))),
        (f"Butterworth order 2 ({fc:.2f} Hz)", bw_f, bw_t, bw_lag, bw_lr, bw_gd,
         timing(lambda: ButterworthFilter(order=2, cutoff_hz=fc, fs=CAMERA_RATE_HZ))),
    ]
    for name, f, tq, lag, lr, gd, (rl, touch, false) in rows:
        print(f"  {name:44s} {f:7.3f} {f / raw_f - 1:+7.1%} {tq:7.4f} {tq / raw_t - 1:+7.1%} {lag * 1e3:8.1f} {lr * 1e3:7.1f} "
              f"{gd * 1e3:6.1f} {rl * 1e3:6.1f} {touch * 1e3:6.1f} {false:5d}")

    print("\nBaseline sweeps, for reference (RMSE F, RMSE T, lags xc-true / xc-raw / gd ms): the xc-true lag is a")
    print("broad peak at these small shifts, so 'equal lag' above is loosely determined; these show each baseline's best")
    for tau_s in (0.01, 0.02, 0.03, 0.04, 0.06):
        f, tq, lag, lr = evaluate(lambda: ExponentialSmoother(time_constant=tau_s), runs)
        gd = group_delay(lambda: ExponentialSmoother(time_constant=tau_s))
        print(f"  exponential tau {tau_s * 1e3:4.0f} ms   {f:6.3f} {tq:7.4f}  {lag * 1e3:5.1f} {lr * 1e3:5.1f} {gd * 1e3:5.1f}")
    for fc_s in (4.0, 6.0, 8.0, 10.0, 12.0):
        f, tq, lag, lr = evaluate(lambda: ButterworthFilter(order=2, cutoff_hz=fc_s, fs=CAMERA_RATE_HZ), runs)
        gd = group_delay(lambda: ButterworthFilter(order=2, cutoff_hz=fc_s, fs=CAMERA_RATE_HZ))
        print(f"  Butterworth {fc_s:4.1f} Hz      {f:6.3f} {tq:7.4f}  {lag * 1e3:5.1f} {lr * 1e3:5.1f} {gd * 1e3:5.1f}")

    cut = kal_f <= 0.8 * raw_f and kal_t <= 0.8 * raw_t
    kal_ramp = rows[1][6][0]
    lag_ok = kal_lag <= FRAME_S + 1e-9 and kal_ramp <= FRAME_S + 1e-9
    beats = kal_f < min(ema_f, bw_f) and kal_t < min(ema_t, bw_t)
    print(f"\nGoal: RMSE F and T cut >= 20 % vs raw: {'yes' if cut else 'NO'} "
          f"(F {1 - kal_f / raw_f:.1%}, T {1 - kal_t / raw_t:.1%}); "
          f"lag <= 33.3 ms: {'yes' if lag_ok else 'NO'} (xc-true {kal_lag * 1e3:.1f} ms, ramp {kal_ramp * 1e3:.1f} ms); "
          f"beats both baselines at equal lag: {'yes' if beats else 'NO'}")
    print(f"GOAL {'MET' if cut and lag_ok and beats else 'NOT MET'}")


def replace_gate(cfg: KalmanConfig) -> KalmanConfig:
    from dataclasses import replace
    return replace(cfg, gate_probability=None)


if __name__ == "__main__":
    raise SystemExit(run_script("bench_filter", main))
