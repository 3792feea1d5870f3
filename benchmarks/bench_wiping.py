"""How well the wiping controller holds 5 N on the simulated forearm, by sensor noise level.

For each noise scale (0, 0.58, 1 and 2 times the simulated sensor's default error, through
``SimSensorConfig().scaled(noise_scale)``; 1 is the paper's own per-axis error; every scale
keeps the 2-frame latency and the 2 % dropped frames, so 0 is "noiseless but late") it runs
:func:`controllers.wiping.wipe` (4 passes along the forearm) on ``MockStretch`` seeds 0-4,
the cloth starting 7 cm above the forearm, with three laws: ``paper``, the default
:class:`~controllers.wiping.WipingConfig` (the paper's law: the force's own direction as the
normal, the approach ended on ``||F||``, a 0.05 s force filter), and ``limb``,
:class:`~controllers.wiping.LimbWipingConfig` as :func:`skills.clean_limb` uses it (a 0.5 s
normal filter across the path, the force regulated along it, the approach ended on the upward
force and confirmed at rest for 1 s, a 0.1 s force filter), and ``prior``, the limb settings
with the normal expected under the line (straight up on the forearm's top) added to the
smoothed one, as :func:`skills.clean_limb` gives each line from its plan; both here back and
forth over the forearm's ends rather than one pass per line. One row per law and scale, means
over the seeds:

- ``|F|-kF true``: mean | ||F|| - 5 N | (N) from the simulator's true contact wrench, over the
  law's cycles in true contact (true ||F|| >= 2.5 N): a :class:`robot_io.sim.TruthLog` read at
  the wipe's trace (:func:`robot_io.sim.judge_wipe`);
- ``|F|-kF est``: the same from the controller's (filtered) estimate, over the cycles it
  believed in contact;
- ``contact est`` / ``contact true``: fraction of control cycles in contact (>= 0.5 k_F), by
  the estimate and by the truth, averaged over passes; ``worst pass``: the lowest true
  per-pass fraction over all seeds;
- ``cleaned``: fraction of the forearm's marker cleaned (mean ± its standard error over the
  seeds, and the lowest seed);
- ``ok``: runs that ended normally (``success``), of the seeds run.

Run: python benchmarks/bench_wiping.py [--seeds 5]
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from controllers.wiping import LimbWipingConfig, WipingConfig, wipe
from robot_io.sim import MockConfig, MockStretch, SimSensorConfig, TruthLog, judge_wipe
from robot_io.util.cli import OneLineParser, positive_int, run_script

#: The wiping start over the simulated forearm (limb axis along world x, y = -0.50).
START = {"base_x": 0.45, "lift": 0.9, "arm": 0.33, "wrist_pitch": -1.4}
DIRECTION = (-1.0, 0.0, 0.0)


def run_once(noise_scale: float, seed: int, config: WipingConfig | None = None) -> dict[str, float | bool]:
    """One wipe on the forearm; its figures (see the module docstring)."""
    robot = MockStretch(seed=seed, sensor=SimSensorConfig().scaled(noise_scale),
                        config=MockConfig(holding_cloth=True), **START)
    log = TruthLog().attach(robot)
    res = wipe(robot, robot.wrench_sensor, DIRECTION, config)
    truth = judge_wipe(res.trace, log, (config or WipingConfig()).contact_force)
    nan = float("nan")
    return {
        "success": res.success,
        "true_force_error": nan if truth.force_error is None else truth.force_error,
        "force_error": nan if res.force_error is None else res.force_error,
        "contact_fraction": float(np.mean(res.contact_fraction)) if res.contact_fraction else 0.0,
        "true_contact_fraction": float(np.mean(truth.contact_fraction)) if truth.contact_fraction else 0.0,
        "worst_pass_true_contact": min(truth.contact_fraction) if truth.contact_fraction else 0.0,
        "cleaned_fraction": robot.cleaned_fraction("forearm"),
        "duration": res.duration,
    }


def wiping_figures(noise_scale: float, seeds: Iterable[int] = range(5), config: WipingConfig | None = None) -> dict:
    """Figures of the wiping controller on the simulated forearm at ``noise_scale``, over ``seeds``.

    Returns a dict: ``noise_scale``, ``seeds``, ``runs`` (one dict per seed from
    :func:`run_once`), the means ``true_force_error`` and ``force_error`` (N, | ||F|| - k_F |
    while in contact; NaN-skipping, NaN if never in contact), ``contact_fraction`` and
    ``true_contact_fraction``, ``worst_pass_true_contact`` (minimum), ``cleaned_fraction``
    (mean), ``cleaned_se`` (its standard error) and ``cleaned_min``, ``successes`` (count) and ``duration`` (mean s, driver time).
    """
    seeds = list(seeds)
    runs = [run_once(noise_scale, s, config) for s in seeds]

    def mean(key: str) -> float:
        vals = np.array([r[key] for r in runs], dtype=float)
        return float(np.nanmean(vals)) if np.any(np.isfinite(vals)) else float("nan")

    return {
        "noise_scale": float(noise_scale),
        "seeds": seeds,
        "runs": runs,
        "true_force_error": mean("true_force_error"),
        "force_error": mean("force_error"),
        "contact_fraction": mean("contact_fraction"),
        "true_contact_fraction": mean("true_contact_fraction"),
        "worst_pass_true_contact": float(min(r["worst_pass_true_contact"] for r in runs)),
        "cleaned_fraction": mean("cleaned_fraction"),
        "cleaned_se": float(np.std([r["cleaned_fraction"] for r in runs], ddof=1) / np.sqrt(len(runs)))
        if len(runs) > 1 else float("nan"),
        "cleaned_min": float(min(r["cleaned_fraction"] for r in runs)),
        "successes": int(sum(bool(r["success"]) for r in runs)),
        "duration": mean("duration"),
    }


#: The laws compared: the paper's (the default config), the limb settings, and the limb settings
#: with the forearm top's normal (straight up) known beforehand, as ``clean_limb`` gives each line.
LAWS: dict[str, WipingConfig] = {"paper": WipingConfig(), "limb": LimbWipingConfig(passes=4),
                                 "prior": LimbWipingConfig(passes=4, normal_prior=(0.0, 0.0, 1.0))}
SCALES = (0.0, 0.577, 1.0, 2.0)  # times the simulated sensor's default error, the paper's


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="bench_wiping", description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=positive_int, default=5, help="number of seeds (0..n-1) per noise scale")
    args = parser.parse_args(argv)
    seeds = range(args.seeds)
    print(f"wiping the simulated forearm, seeds 0-{args.seeds - 1}, means over seeds")
    header = (f"{'law':>8} | {'noise':>5} | {'|F|-kF true':>11} | {'|F|-kF est':>10} | {'contact est':>11} | "
              f"{'contact true':>12} | {'worst pass':>10} | {'cleaned':>22} | {'ok':>5} | {'sim s':>5}")
    print(header)
    print("-" * len(header))
    for (law, config), scale in ((item, scale) for item in LAWS.items() for scale in SCALES):
        f = wiping_figures(scale, seeds, config)
        print(f"{law:>8} | {scale:5.2f} | {f['true_force_error']:9.2f} N | {f['force_error']:8.2f} N | "
              f"{f['contact_fraction']:11.2f} | {f['true_contact_fraction']:12.2f} | "
              f"{f['worst_pass_true_contact']:10.2f} | {f['cleaned_fraction']:5.2f} ± {f['cleaned_se']:.2f} (min {f['cleaned_min']:.2f}) | "
              f"{f['successes']:>2}/{len(f['seeds']):<2} | {f['duration']:5.0f}")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_wiping", main))
