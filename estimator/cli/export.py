"""``vfts-export``: a checkpoint to an ONNX graph for ONNX Runtime, fp32 or int8.

Run::

    vfts-export CHECKPOINT OUT.onnx [--frame-size H W] [--int8 --calibration DATA_ROOT]

(``python -m estimator.cli.export`` does the same.) The fp32 graph is
:func:`estimator.deployment.export.export_onnx`'s, the int8 one
:func:`estimator.deployment.quantize.export_onnx_int8`'s; ``docs/export.md`` says what each
option does.
"""

from __future__ import annotations

from pathlib import Path

from robot_io.util.cli import OneLineParser, usage_error
from robot_io.util.validation import check_not_an_input, check_output_file, check_seed

from estimator.deployment.calibration import (DEFAULT_CALIBRATION_FRAMES, load_samples, select_calibration_samples,
                                              select_check_samples)
from estimator.deployment.export import DEFAULT_OPSET, check_opset, export_onnx, looks_like_onnx
from estimator.deployment.int8_check import DEFAULT_CHECK_FRAMES, DEFAULT_MAX_RMSE_F_INCREASE, read_check_metadata
from estimator.deployment.int8_cpu import cpu_features
from estimator.deployment.quantize import CALIBRATION_METHODS, WEIGHT_MODES, export_onnx_int8
from estimator.model.checkpoint import load_checkpoint


PROG = "vfts-export"


def build_parser() -> OneLineParser:
    """The options of ``vfts-export``, each with its help (its mistakes are one line, exit 2)."""
    parser = OneLineParser(prog=PROG, description="Export a VFTS-Net checkpoint to ONNX (fp32, or int8 with --int8).")
    parser.add_argument("checkpoint", type=Path, help="the checkpoint to export (a training run's best.pt)")
    parser.add_argument("out", type=Path, help="the ONNX file to write (.onnx)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing OUT that is not an ONNX model (an ONNX model is replaced without it)")
    parser.add_argument("--opset", type=int, default=DEFAULT_OPSET,
                        help=f"ONNX opset (default {DEFAULT_OPSET}; the file is loaded with ONNX Runtime before it is kept)")
    parser.add_argument("--dynamic-batch", action="store_true", help="free batch size (slower for one frame)")
    parser.add_argument("--frame-size", type=int, nargs=2, metavar=("H", "W"), default=None,
                        help="put the preprocessing in the graph for camera frames of this size (e.g. 480 640)")
    q = parser.add_argument_group("int8 (ONNX Runtime static quantization, QDQ, per-channel int8 weights, uint8 activations)")
    q.add_argument("--int8", action="store_true", help="quantize the network to int8 (needs --calibration)")
    q.add_argument("--calibration", type=Path, metavar="DATA_ROOT",
                   help="dataset folder in the authors' layout whose frames calibrate the int8 ranges")
    q.add_argument("--calibration-split", default="train", metavar="NAME", help="split folder of DATA_ROOT to draw frames from (default train)")
    q.add_argument("--calibration-frames", type=int, default=DEFAULT_CALIBRATION_FRAMES, metavar="N",
                   help=f"frames to calibrate on, drawn across all sessions (default {DEFAULT_CALIBRATION_FRAMES})")
    q.add_argument("--calibration-seed", type=int, default=0, metavar="SEED", help="seed of the frame draw (default 0)")
    q.add_argument("--calibration-method", choices=CALIBRATION_METHODS, default="minmax", help="default minmax")
    q.add_argument("--weights", choices=WEIGHT_MODES, default=None,
                   help="weight precision: auto (default: 7bit-first, or 7bit if the check needs it), 7bit-first "
                        "(the first convolution 7-bit, against 16-bit saturation on x86 CPUs without VNNI), 7bit, 8bit")
    q.add_argument("--reduce-range", action="store_true", help="the same as --weights 7bit")
    q.add_argument("--check-split", default=None, metavar="NAME",
                   help="split of DATA_ROOT whose frames check int8 against fp32 (default: the calibration split's "
                        "frames that were not calibrated on)")
    q.add_argument("--check-frames", type=int, default=DEFAULT_CHECK_FRAMES, metavar="N",
                   help=f"held-out frames to check on (default {DEFAULT_CHECK_FRAMES}, or as many as there are)")
    q.add_argument("--max-rmse-increase", type=float, default=100 * DEFAULT_MAX_RMSE_F_INCREASE, metavar="PCT",
                   help=f"refuse an int8 graph whose RMSE_F exceeds fp32's by more than PCT %% here or emulated on "
                        f"the other kind of x86 CPU (default {100 * DEFAULT_MAX_RMSE_F_INCREASE:g})")
    return parser


def _fail(message: str) -> int:
    """One line ``vfts-export: message`` on stderr; status 2."""
    return usage_error(PROG, message)


def main(argv: list[str] | None = None) -> int:
    """``vfts-export CHECKPOINT OUT.onnx [--frame-size H W] [--int8 --calibration DATA_ROOT]``:
    export a checkpoint for ONNX Runtime, in fp32 or int8 (:func:`estimator.deployment.quantize.export_onnx_int8`).

    A mistake (a missing or corrupt checkpoint, an output that is a folder or cannot be made, an
    opset whose graph ONNX Runtime refuses, unusable calibration data) is one line on stderr and
    status 2."""
    args = build_parser().parse_args(argv)
    int8_only = [flag for flag, given in (("--calibration", args.calibration is not None),
                                          ("--weights", args.weights is not None),
                                          ("--reduce-range", args.reduce_range),
                                          ("--check-split", args.check_split is not None)) if given]
    if not args.int8 and int8_only:
        return _fail(f"{', '.join(int8_only)} only applies with --int8")
    if args.int8 and args.calibration is None:
        return _fail("--int8 needs --calibration DATA_ROOT (a dataset folder in the authors' layout whose "
                     f"{args.calibration_split!r} frames calibrate the int8 ranges)")
    try:
        check_opset(args.opset)
        check_not_an_input(args.out, "ONNX output", {"checkpoint": args.checkpoint, "calibration folder": args.calibration})
        if args.out.is_file() and not args.overwrite and not looks_like_onnx(args.out):
            return _fail(f"ONNX output {args.out} exists and is not an ONNX model; give another path, or --overwrite "
                         "to replace it")
        if not args.int8:
            path = export_onnx(args.checkpoint, args.out, args.opset, args.dynamic_batch, args.frame_size)
            print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
            return 0
        if args.reduce_range and args.weights not in (None, "7bit"):
            return _fail(f"--reduce-range is --weights 7bit; it contradicts --weights {args.weights}")
        weights = "7bit" if args.reduce_range else (args.weights or "auto")
        if args.check_frames < 2:
            return _fail(f"--check-frames must be at least 2, got {args.check_frames}")
        if not 0 <= args.max_rmse_increase < 1000:
            return _fail(f"--max-rmse-increase must be a percentage in [0, 1000), got {args.max_rmse_increase:g}")
        check_seed("--calibration-seed", args.calibration_seed)
        load_checkpoint(args.checkpoint)  # a bad checkpoint or output is named before the frames are read
        check_output_file(args.out, "ONNX output")
        calibration = select_calibration_samples(args.calibration, args.calibration_split, args.calibration_frames,
                                                 args.calibration_seed)
        frames, _ = load_samples(calibration)
        check_split = args.check_split or args.calibration_split
        held_out = select_check_samples(args.calibration, check_split, args.check_frames, args.calibration_seed + 1,
                                        exclude=calibration if check_split == args.calibration_split else ())
        cpu = cpu_features()
        print(f"CPU: {cpu.summary()}")
        path = export_onnx_int8(args.checkpoint, args.out, frames, args.opset, args.dynamic_batch, args.frame_size,
                                method=args.calibration_method, weights=weights, check=load_samples(held_out),
                                max_rmse_f_increase=args.max_rmse_increase / 100)
    except (ImportError, OSError, ValueError) as exc:  # FileNotFoundError, PermissionError; onnx missing
        return _fail(str(exc))
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, int8, calibrated on {len(frames)} frames of "
          f"{args.calibration / args.calibration_split})")
    print(f"checked on {args.calibration / check_split}: {read_check_metadata(path)['int8_check_summary']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
