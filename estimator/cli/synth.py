"""``vfts-synth``: write a synthetic VFTS dataset from the simulated Stretch (see :mod:`estimator.synthetic.generate`).

    vfts-synth --out data/synth_tendon [--gripper tendon] [--sessions 2] [--seconds 60]
               [--test-environments living_room] [--train-environments ...] [--seed 0]
               [--config synth.yaml]

Shows a progress bar on stderr when it is a terminal (:func:`robot_io.util.cli.progress_bar`),
then prints the wrench distribution of each split, and writes it to ``<out>/report.json``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.cli import OneLineParser, progress_bar, usage_error
from robot_io.util.config import read_yaml

from estimator.synthetic.config import SynthConfig
from estimator.synthetic.generate import generate_dataset

if TYPE_CHECKING:
    from tqdm import tqdm

PROG = "vfts-synth"


class _Progress:
    """:func:`~estimator.synthetic.generate.generate_dataset`'s progress callback as a bar of
    samples, the session being recorded as its label (the bar is made at the first call, which
    gives the total)."""

    def __init__(self) -> None:
        self.bar: tqdm | None = None

    def __call__(self, done: int, total: int, label: str) -> None:
        if self.bar is None:
            self.bar = progress_bar(total, "sample")
        self.bar.set_description(label, refresh=False)
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _fail(message: str) -> SystemExit:
    """One line ``vfts-synth: message`` on stderr, then status 2 (raise the result)."""
    return SystemExit(usage_error(PROG, message))


def build_parser() -> OneLineParser:
    """The options of ``vfts-synth``, each with its help (its mistakes are one line, exit 2)."""
    ap = OneLineParser(prog=PROG, description="Write a synthetic VFTS dataset in the authors' layout.")
    ap.add_argument("--out", type=Path, required=True, help="dataset root (must not hold train/ or test/ yet)")
    ap.add_argument("--config", type=Path, default=None, help="YAML of SynthConfig fields (flags below override it)")
    ap.add_argument("--gripper", default=None, help="tendon or pneumatic")
    ap.add_argument("--sessions", type=int, default=None, help="sessions per environment")
    ap.add_argument("--seconds", type=float, default=None, help=f"simulated seconds per session ({CAMERA_RATE_HZ:g} samples/s)")
    ap.add_argument("--test-environments", default=None, help="comma-separated environments held out for test/")
    ap.add_argument("--train-environments", default=None, help="comma-separated environments of train/ (default: the rest)")
    ap.add_argument("--rooms-per-session", type=int, default=None,
                    help="instances of its environment a session shows, each for an equal span of it")
    ap.add_argument("--seed", type=int, default=None, help="seed of every session: its scene, episodes and camera nuisance (default 0)")
    return ap


def parse_args(argv: list[str] | None = None) -> tuple[Path, SynthConfig]:
    """The dataset root and the :class:`SynthConfig` of the command line; a bad value or config
    file is one line on stderr and ``SystemExit(2)``."""
    args = build_parser().parse_args(argv)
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
    progress = _Progress()
    try:
        reports = generate_dataset(out, config, progress)
    except (OSError, ValueError) as exc:  # FileExistsError: a dataset is there already
        return usage_error(PROG, exc)
    finally:
        progress.close()
    wall = time.perf_counter() - started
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
