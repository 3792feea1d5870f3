"""``vfts-table1``: Table I on synthetic data: generate a dataset with vfts-synth, train VFTS-Net and the Effort
Baseline, and evaluate them beside the zero and mean guessers, on the held-out environment and on
unseen sessions of the training environments.

    vfts-table1 --gripper tendon [--out runs/synth_tendon]
        [--sessions 10] [--test-sessions 10] [--seconds 18] [--add-environments patterned]
        [--iterations N] [--effort-iterations 4000] [--seed 0]

(``python -m estimator.cli.table1`` does the same.)
The training rooms are SynthConfig's defaults plus, by default, the randomized ``patterned``
backgrounds (domain randomization; ``--add-environments none`` trains on the rooms alone).
Defaults fit a 2-core CPU in about 50 minutes per gripper (``estimator/configs/vfts_synthetic.yaml``:
128 px, batch 32, 2,500 iterations, cosine decay). On a GPU, ``--device cuda --schedule paper``
trains with the paper's schedule instead: the 224 px crop, batch 4, Adam at 1e-4 constant,
300,000 iterations (``estimator/configs/vfts_tendon.yaml``'s settings, from scratch). Steps
already done (a dataset, a checkpoint) are reused, so a run can be continued. Writes
``<out>/table1.md`` and ``<out>/table1.json``.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from estimator.training.config import CONFIG_DIR, load_config
from estimator.evaluation.evaluate import evaluate_checkpoint
from estimator.evaluation.metrics import rmse_force, rmse_force_axes, rmse_torque, rmse_torque_axes
from estimator.synthetic.config import SynthConfig
from estimator.synthetic.generate import generate_dataset, record_session, session_jobs
from estimator.synthetic.report import SplitReport
from estimator.training.trainer import train
from robot_io.sim.backgrounds import ALL_ENVIRONMENTS
from robot_io.util.cli import OneLineParser, nonneg_int, positive_float, positive_int, run_script

PROG = "vfts-table1"

#: Overrides of vfts_synthetic.yaml per --schedule: "paper" is the paper's Sec. IV schedule.
SCHEDULES: dict[str, dict[str, object]] = {
    "cpu": {},
    "paper": {"iterations": 300_000, "batch_size": 4, "learning_rate": 1e-4, "lr_schedule": "constant",
              "preprocess": {"resize_short": 275, "crop_size": 224, "crop_top": 51}, "val_every": 5000,
              "log_every": 500},
}


def _log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def make_data(data: Path, gripper: str, sessions: int, seconds: float, seed: int, test_sessions: int,
              add_environments: tuple[str, ...] = (), rooms_per_session: int = 1) -> None:
    """train/ and test/ (the held-out environment) from vfts-synth, and seen/: new sessions of the
    training environments (another seed), to show the generalization gap. ``add_environments``
    (e.g. the randomized ``"patterned"``) train beside the default rooms. Sessions missing from a
    dataset that exists (a run with fewer test sessions) are recorded as generate_dataset would."""
    config = SynthConfig(gripper=gripper, sessions_per_environment=sessions, session_seconds=seconds, seed=seed,
                         test_sessions=test_sessions, rooms_per_session=rooms_per_session)
    if add_environments:
        config = replace(config, train_environments=tuple(config.train_environments) + tuple(add_environments))
    if not (data / "train").exists():
        started = time.perf_counter()
        reports = generate_dataset(data, config)
        _log(f"generated {sum(r.samples for r in reports.values())} samples in {time.perf_counter() - started:.0f} s")
        for r in reports.values():
            print(r.format(), flush=True)
    missing = [job for job in session_jobs(config) if not (data / job[0] / f"{job[1]}_{gripper}_{job[2]}").exists()]
    if missing:
        report = SplitReport("added")
        for split, env, k, index in missing:
            record_session(data / split / f"{env}_{gripper}_{k}", env, config, index, seed, report)
        _log(f"recorded {len(missing)} missing sessions")
        print(report.format(), flush=True)
    if not (data / "seen").exists():
        report = SplitReport("seen")
        for k, env in enumerate(config.train_environments):  # type: ignore[union-attr]
            # a new session in the room of the environment's first training session
            room = k * sessions * config.rooms_per_session + 1 if config.vary_rooms else 0
            record_session(data / "seen" / f"{env}_{gripper}_seen", env, config, 100 + k, seed + 1, report,
                           variant=room)
        print(report.format(), flush=True)


def _train(config_file: Path, overrides: dict[str, object], out: Path) -> Path:
    best = out / "best.pt"
    if best.is_file() and (out / "done").is_file():
        _log(f"reusing {best}")
        return best
    cfg = load_config(config_file, {**overrides, "output_dir": str(out)})
    started = time.perf_counter()
    result = train(cfg, overwrite=True)  # its own folder: a run cut short is redone
    (out / "done").write_text(f"{result.step} iterations in {time.perf_counter() - started:.0f} s\n")
    _log(f"trained {config_file.name}: {result.step} iterations in {time.perf_counter() - started:.0f} s, "
         f"best val loss {result.best_val_loss:.4g} at {result.best_step}")
    return result.best_path


#: How long each session starts at rest in free air (s): vfts-synth's still start.
REST_SECONDS = 0.5


def tared_errors(predictions: Path, rest_seconds: float = REST_SECONDS) -> dict[str, float]:
    """RMSE_F and RMSE_T of VFTS-Net after the live sensor's tare, in both forms (keys as in
    the report rows: ``rmse_f_axes``, ``rmse_t_axes``, ``rmse_f``, ``rmse_t``), from an
    evaluation's ``predictions.npz``: each session's estimates minus their mean error over its
    first ``rest_seconds`` (at rest, in free air, as a user tares before a task)."""
    d = np.load(predictions, allow_pickle=True)
    pred, true, session, t = d["pred"], d["true"], d["session"], d["t_image"]
    tared = np.empty_like(pred)
    for name in np.unique(session):
        rows = np.flatnonzero(session == name)
        rest = rows[t[rows] < t[rows].min() + rest_seconds]
        tared[rows] = pred[rows] - (pred[rest] - true[rest]).mean(axis=0)
    return {"rmse_f_axes": rmse_force_axes(tared, true), "rmse_t_axes": rmse_torque_axes(tared, true),
            "rmse_f": rmse_force(tared, true), "rmse_t": rmse_torque(tared, true)}


def added_environments(text: str) -> tuple[str, ...]:
    """The backgrounds of ``--add-environments``: comma-separated names, or ``none`` (or an empty
    string) for none. Raises ValueError naming an unknown one."""
    names = tuple(e.strip() for e in text.split(",") if e.strip())
    if names == ("none",):
        return ()
    for e in names:
        if e not in ALL_ENVIRONMENTS:
            raise ValueError(f"--add-environments: unknown background {e!r}; expected 'none' or some of "
                             f"{', '.join(ALL_ENVIRONMENTS)}")
    return names


def build_parser() -> OneLineParser:
    """The options of ``vfts-table1``, each with its help (its mistakes are one line, exit 2)."""
    ap = OneLineParser(prog=PROG, description="Table I on synthetic data: generate a dataset, train VFTS-Net and the "
                                              "Effort Baseline, and evaluate them beside the zero and mean guessers.")
    ap.add_argument("--gripper", choices=["tendon", "pneumatic"], default="tendon",
                    help="the gripper the frames show and whose Table I rows are reproduced")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default runs/synth_<gripper>)")
    ap.add_argument("--sessions", type=positive_int, default=10, help="sessions (rooms) per training environment")
    ap.add_argument("--test-sessions", type=positive_int, default=10, help="sessions of the held-out environment")
    ap.add_argument("--seconds", type=positive_float, default=18.0, help="simulated seconds per session")
    ap.add_argument("--rooms-per-session", type=positive_int, default=6,
                    help="instances of its environment a session cycles through, each for an equal span of it (default 6)")
    ap.add_argument("--add-environments", default="patterned",
                    help="comma-separated backgrounds to train on beside the default rooms (default: patterned, "
                         "the randomized backgrounds; 'none' for the rooms alone)")
    ap.add_argument("--iterations", type=positive_int, default=None, help="VFTS-Net iterations (default: the config's)")
    ap.add_argument("--batch", type=positive_int, default=None, help="VFTS-Net batch size (default: the config's)")
    ap.add_argument("--effort-iterations", type=positive_int, default=4000, help="Effort Baseline training iterations")
    ap.add_argument("--device", default="cpu", help="cpu, or cuda with a GPU")
    ap.add_argument("--schedule", choices=sorted(SCHEDULES), default="cpu",
                    help="cpu: the synthetic config's 2,500 steps at 128 px; paper: 300k steps at 224 px, batch 4")
    ap.add_argument("--seed", type=nonneg_int, default=0, help="seed of the datasets and the training runs")
    return ap


def main(argv: list[str] | None = None) -> int:
    """Generate, train and evaluate as the module docstring says, on ``argv`` (default
    ``sys.argv[1:]``); writes ``<out>/table1.md`` and ``<out>/table1.json`` and returns 0. A
    mistake in the options is one line on stderr and exit status 2."""
    ap = build_parser()
    args = ap.parse_args(argv)
    out = args.out or Path("runs") / f"synth_{args.gripper}"
    data = out / "data"
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(max(1, torch.get_num_threads()))
    started = time.perf_counter()
    try:
        extra = added_environments(args.add_environments)
    except ValueError as exc:
        ap.error(str(exc))
    make_data(data, args.gripper, args.sessions, args.seconds, args.seed, args.test_sessions, extra,
              args.rooms_per_session)
    common = {"data_roots": [str(data)], "gripper": args.gripper, "device": args.device, "seed": args.seed}
    vfts = {**common, **SCHEDULES[args.schedule]}
    if args.iterations is not None:
        vfts["iterations"] = args.iterations
    if args.batch is not None:
        vfts["batch_size"] = args.batch
    best = _train(CONFIG_DIR / "vfts_synthetic.yaml", vfts, out / "vfts")
    effort = _train(CONFIG_DIR / "effort_baseline.yaml",
                    {**common, "iterations": args.effort_iterations, "val_every": 1000, "workers": 0,
                     "loss_weight_c": None, "learning_rate": 1e-3}, out / "effort")
    tables: dict[str, object] = {}
    lines = [f"# Table I on synthetic data ({args.gripper} gripper)", ""]
    for split, what in (("test", "held-out environment"), ("seen", "new sessions of the training environments")):
        res = evaluate_checkpoint(best, data, split=split, out_dir=out / f"eval_{split}", effort_checkpoint=effort,
                                  device=args.device)
        tared = tared_errors(out / f"eval_{split}" / "predictions.npz")
        tables[split] = res.rows + [{"method": "VFTS-Net, tared at rest", **tared}]
        lines += [f"## {split}: {what}", "", (out / f"eval_{split}" / "report.md").read_text(encoding="utf-8"),
                  f"VFTS-Net with each session tared over its first {REST_SECONDS} s at rest (as the live sensor "
                  f"is tared): RMSE_F {tared['rmse_f_axes']:.3f} N, RMSE_T {tared['rmse_t_axes']:.3f} N·m "
                  f"(Euclidean {tared['rmse_f']:.3f} N, {tared['rmse_t']:.3f} N·m).", ""]
    lines.append(f"Total wall time {time.perf_counter() - started:.0f} s.")
    (out / "table1.md").write_text("\n".join(lines), encoding="utf-8")
    (out / "table1.json").write_text(json.dumps(tables, indent=1, default=float), encoding="utf-8")
    print("\n".join(lines))
    return 0


def run() -> int:
    """The console script ``vfts-table1``: :func:`main` on the command line, an input error one
    line and exit status 2, Ctrl-C exit status 130 (:func:`robot_io.util.cli.run_script`)."""
    return run_script(PROG, main)


if __name__ == "__main__":
    raise SystemExit(run())
