"""``vfts-eval``: a checkpoint's error on a split, with the paper's baselines, table and figures.

Run::

    vfts-eval --checkpoint runs/vfts_tendon/best.pt \\
        --data data/final_dataset_held_out_tasks [--split test] [--out eval/] \\
        [--effort-checkpoint runs/effort_baseline/best.pt]

(``python -m estimator.cli.evaluate`` does the same.) From Python, use
:func:`estimator.evaluation.evaluate.evaluate_checkpoint`, which says what is computed and written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from robot_io.util.cli import OneLineParser, usage_error
from robot_io.util.validation import check_output_dir

from estimator.evaluation.evaluate import evaluate_checkpoint


PROG = "vfts-eval"


def build_parser() -> OneLineParser:
    """The options of ``vfts-eval``, each with its help (its mistakes are one line, exit 2)."""
    ap = OneLineParser(prog=PROG, description="Evaluate a VFTS-Net checkpoint (Table I, figures).")
    ap.add_argument("--checkpoint", required=True, help="best.pt of a training run, or an authors' .pth")
    ap.add_argument("--data", required=True, action="append", help="dataset root (repeatable)")
    ap.add_argument("--split", default="test", help="split folder to evaluate on (default: test)")
    ap.add_argument("--train-split", default="train", help="training split, for the Mean-Guesser of authors' files")
    ap.add_argument("--out", default=None, help="output folder (default: <checkpoint folder>/eval_<split>)")
    ap.add_argument("--effort-checkpoint", default=None, help="an Effort Baseline checkpoint to compare with")
    ap.add_argument("--batch-size", type=int, default=16, help="frames per forward pass (default 16)")
    ap.add_argument("--workers", type=int, default=0, help="data-loading worker processes (default 0: in this one)")
    ap.add_argument("--device", default="cpu", choices=["cpu", "cuda", "auto"],
                    help="where the network runs (auto: cuda when there is one; default cpu)")
    ap.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point ``vfts-eval``: prints the report (with the samples left out as
    unreadable); a mistake is one line on stderr and status 2."""
    args = build_parser().parse_args(argv)
    out = args.out if args.out is not None else str(Path(args.checkpoint).parent / f"eval_{args.split}")
    try:
        if Path(args.checkpoint).is_dir():
            raise ValueError(f"checkpoint {args.checkpoint} is a folder, not a file (give its best.pt)")
        if not Path(args.checkpoint).is_file():
            raise FileNotFoundError(f"checkpoint not found: {args.checkpoint}")
        check_output_dir(out, "--out")
        evaluate_checkpoint(args.checkpoint, args.data, args.split, out, effort_checkpoint=args.effort_checkpoint,
                            train_split=args.train_split, batch_size=args.batch_size, workers=args.workers,
                            device=args.device, figures=not args.no_figures)
    # a missing or bad file or folder (PermissionError included), NaN weights, no readable
    # sample in the split, --device cuda without CUDA: one line, no traceback
    except (OSError, ValueError, RuntimeError) as exc:
        return usage_error(PROG, exc)
    print(Path(out, "report.md").read_text(encoding="utf-8"))
    print(f"written to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
