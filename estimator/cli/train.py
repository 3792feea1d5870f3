"""``vfts-train``: the trainer's command line (``python -m estimator.cli.train`` does the same).

Run::

    python -m estimator.cli.train --config estimator/configs/vfts_tendon.yaml \\
        --set data_roots='[data/final_dataset_held_out_tasks]' --set pretrained=resnet18-f37072fd.pth

From Python, use :func:`estimator.training.trainer.train` (also :func:`estimator.train`);
``docs/training.md`` says what a run does and writes.
"""

from __future__ import annotations

from typing import Sequence

from robot_io.util.cli import OneLineParser, usage_error

from estimator.training.config import load_config, parse_override, resolve_config
from estimator.training.trainer import check_inputs, dist_env, train


PROG = "vfts-train"


def build_parser() -> OneLineParser:
    """The options of ``vfts-train``, each with its help (its mistakes are one line, exit 2)."""
    from estimator.training.config import shipped_config_names

    ap = OneLineParser(
        prog=PROG,
        description="Train VFTS-Net or the Effort Baseline (model selection on a validation split).",
        epilog=f"Shipped configs, usable by name from any folder: {', '.join(shipped_config_names())}. "
               "A short run to try the pipeline (a few minutes on a CPU): vfts-synth --out data/synth_try "
               "--sessions 2 --seconds 5; then vfts-train --config vfts_synthetic "
               "--set data_roots='[data/synth_try]' --set iterations=50 --set val_every=50 "
               "--set output_dir=runs/try. The shipped configs say pretrained: null, so the backbone "
               "starts from random weights (the log says so); the paper fine-tuned from ImageNet: "
               "--set pretrained=resnet18-f37072fd.pth, a torchvision weights file on this machine "
               "(nothing is downloaded). The run's messages go to stderr and to train.log in output_dir; "
               "a mistake is one line and status 2.",
    )
    ap.add_argument("--config", required=True,
                    help="a shipped config's name (e.g. vfts_tendon) or a YAML file path")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key; VALUE is parsed as YAML (repeatable; dotted keys for jitter.*)")
    ap.add_argument("--overwrite", action="store_true",
                    help="replace an earlier run's files in output_dir (refused without it, unless resume is set)")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point ``vfts-train``."""
    args = build_parser().parse_args(argv)
    try:
        overrides = dict(parse_override(s) for s in args.overrides)
        cfg = load_config(resolve_config(args.config), overrides)
        check_inputs(cfg, overwrite=args.overwrite)
        result = train(cfg, overwrite=args.overwrite)
    # a mistake in the config, the data or a file (PermissionError, a corrupt pretrained file,
    # no readable sample, device: cuda without CUDA, a diverging loss): one line, no traceback
    except (OSError, ValueError, RuntimeError, FloatingPointError) as exc:
        return usage_error(PROG, exc)
    if dist_env()[1] == 0:
        print(f"best validation loss {result.best_val_loss:.6g} at iteration {result.best_step}; "
              f"checkpoints in {result.output_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
