"""``vfts-synth``: write a synthetic VFTS dataset from the simulated Stretch (see :mod:`estimator.synthetic.generate`).

    vfts-synth --out data/synth_tendon [--gripper tendon] [--sessions 2] [--seconds 60]
               [--test-environments living_room] [--train-environments ...] [--seed 0]
               [--config synth.yaml]

Prints a progress bar on stderr, then the wrench distribution of each split, and writes it to
``<out>/report.json``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.cli import OneLineParser, usage_error
from robot_io.util.config import read_yaml

from estimator.synthetic.config import SynthConfig
from estimator.synthetic.generate import generate_dataset


def _progress(done: int, total: int, label: str, started: float) -> None:
    if done % round(CAMERA_RATE_HZ) and done != total:  # once per simulated second
        return
    width = 30
    frac = min(done / max(total, 1), 1.0)
    rate = done / max(time.perf_counter() - started, 1e-9)
    eta = max(total - done, 0) / rate if rate > 0 else 0.0
    sys.stderr.write(f"\r[{'#' * int(width * frac)}{'.' * (width - int(width * frac))}] {done}/{total} "
                     f"{label:<28} {rate * 60:6.0f} samples/min eta {eta:4.0f} s")
    sys.stderr.flush()


def _fail(message: str) -> SystemExit:
    """One line ``vfts-synth: message`` on stderr, then status 2 (raise the result)."""
    return SystemExit(usage_error("vfts-synth", message))


def parse_args(argv: list[str] | None = None) -> tuple[Path, SynthConfig]:
    """The dataset root and the :class:`SynthConfig` of the command line; a bad value or config
    file is one line on stderr and ``SystemExit(2)``."""
    ap = OneLineParser(prog="vfts-synth", description="Write a synthetic VFTS dataset in the authors' layout.")
    ap.add_argument("--out", type=Path, required=True, help="dataset root (must not hold train/ or test/ yet)")
    ap.add_argument("--config", type=Path, default=None, help="YAML of SynthConfig fields (flags below override it)")
    ap.add_argument("--gripper", default=None, help="tendon or pneumatic")
    ap.add_argument("--sessions", type=int, default=None, help="sessions per environment")
    ap.add_argument("--seconds", type=float, default=None, help=f"simulated seconds per session ({CAMERA_RATE_HZ:g} samples/s)")
    ap.add_argument("--test-environments", default=None, help="comma-separated environments held out for test/")
    ap.add_argument("--train-environments", default=None, help="comma-separated environments of train/ (default: the rest)")
    ap.add_argument("--rooms-per-session", type=int, default=None,
                    help="instances of its environment a session shows, each for an equal span of it")
    ap.add_argument("--seed", type=int, default=None)
    args = ap.parse_args(argv)
    data: dict[str, object] = {}
    try:
        if args.config is not None:
            data.update(read_yaml(args.config, "SynthConfig"))
        for key, value in (("gripper", args.gripper), ("sessions_per_environment", args.sessions),
                           ("session_seconds", args.seconds), ("rooms_per_session", args.rooms_per_session),
                           ("seed", args.seed)):
            if value is not None:
                data[key] = value
        if args.test_environments is not None:
            data["test_environments"] = [e for e in args.test_environments.split(",") if e]
        if args.train_environments is not None:
            data["train_environments"] = [e for e in args.train_environments.split(",") if e]
        config = SynthConfig.from_dict(data)
    except (OSError, TypeError, ValueError) as exc:
        raise _fail(str(exc)) from None
    return args.out, config


def main(argv: list[str] | None = None) -> int:
    """Console entry point ``vfts-synth``: status 0, or 2 with one line on stderr for a mistake
    (a bad value, a root that already holds a dataset, is a file or cannot be written)."""
    out, config = parse_args(argv)
    started = time.perf_counter()
    try:
        reports = generate_dataset(out, config, lambda d, t, label: _progress(d, t, label, started))
    except (OSError, ValueError) as exc:  # FileExistsError: a dataset is there already
        return usage_error("vfts-synth", exc)
    wall = time.perf_counter() - started
    sys.stderr.write("\n")
    total = sum(r.samples for r in reports.values())
    for r in reports.values():
        print(r.format(), end="\n\n")
    print(f"{total} samples in {wall:.1f} s wall ({60 * total / max(wall, 1e-9):.0f} samples/min); dataset: {out}")
    (out / "report.json").write_text(json.dumps({"config": {k: (list(v) if isinstance(v, tuple) else v)
                                                           for k, v in config.__dict__.items()},
                                                "splits": {k: r.stats() for k, r in reports.items()},
                                                "wall_s": wall}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
