"""Live inference on this CPU, with its goals as ratios measured in one run: int8 against fp32, the live path against bare inference.

Rows (all timed in this run, on the same frames):

- ``onnxruntime fp32 inference alone`` / ``onnxruntime int8 inference alone``: the plain graph
  (``vfts-export``, and ``vfts-export --int8``), a preprocessed (1, 3, crop, crop) tensor in, a
  wrench out: the network and nothing else.
- ``sensor, onnxruntime fp32`` / ``sensor, onnxruntime int8``: the live sensor's whole per-frame
  path (``VisualWrenchSensor.step``: BGR 640x480 frame -> image check -> preprocessing ->
  VFTS-Net -> Kalman filter (the default switching model) -> tare), on the graph with the
  preprocessing inside (``--frame-size 480 640``, the recommended live path), a new synthetic
  eye-in-hand frame each call.
- ``fp32 graph with preprocessing, frame in`` (and int8), ``image check alone``, ``Kalman filter
  alone``: the sensor's parts, each on its own, so the goal's shortfall can be read part by part
  (printed as "where the sensor's time goes").
- ``..., OpenCV preprocessing``: the same sensor on the plain graph, the frame preprocessed by
  OpenCV (``preprocess_array``); ``OpenCV preprocessing alone``; the fp32 graph with a dynamic
  batch axis. For comparison only.
- ``sensor, pipelined, ...`` (fp32 and int8): the live sensor on its pipelined background
  threads (``VisualWrenchSensor.start`` with ``LiveConfig(pipelined=True)``): the network on
  one frame (plain graph, ``--threads`` - 1 inference threads) while the other thread checks and
  OpenCV-preprocesses the next and filters and tares the last; frames per second of published
  estimates, a new frame always waiting. Beside them the bare inference at the same thread count
  (``..., N thread(s)``), their goal's denominator: the network is given the same cores either
  way, and the sensor's other work the core left over.
- ``peer: authors' path, torch eager``: what the authors ran, torch eager (NCHW) with the
  preprocessing done in torch on a tensor (``estimator.model.preprocess.preprocess``: resize, crop,
  normalize), no filter; and ``sensor, torch eager, channels_last``. Timed after all ONNX
  Runtime rounds (torch's OpenMP threads keep spinning for a while after a run and would slow
  an ONNX Runtime call that starts right after them on a small CPU).

Goals, each printed PASS or MISS:

- int8 / fp32 inference alone, frames per second: >= 1.5 (an AVX-512 CPU without VNNI; CPUs with
  VNNI or AMX, whose flags are printed, should give more);
- sensor / its own bare inference, frames per second, for fp32 and for int8: >= 0.95 (the frame,
  preprocessing, filter and tare cost at most 5 % of the network's time), for the synchronous
  ``step`` (one thread does it all in turn) and for the pipelined background sensor (against the
  bare inference at its thread count; its ratio to the 2-thread bare inference is printed too);
- with ``--checkpoint`` and ``--data``: RMSE_F of int8 at most 2 % above fp32's on the split
  (RMSE_T is printed too). Without them the weights are random (the speed does not depend on
  them) and the int8 graph is calibrated on rendered synthetic frames.

Rows are timed in alternating rounds so that a slow spell of this shared machine falls on all of
them alike; the figures pool all rounds (a ratio's range over the rounds is printed beside it),
and ``best round`` is the fastest round's frames per second (noise only ever adds time).

Run: python benchmarks/bench_live.py [--frames 200] [--rounds 3] [--threads 2] [--quick]
     [--calibration-frames 64] [--checkpoint PATH --data ROOT [--split test] [--eval-frames N]]
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import sys
import threading
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from robot_io.util.cli import OneLineParser, positive_int, run_script  # noqa: E402

from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, load_checkpoint, save_checkpoint  # noqa: E402
from estimator.deployment.backends import OnnxBackend, TorchBackend  # noqa: E402
from estimator.deployment.export import export_onnx  # noqa: E402
from estimator.model.checkpoint import library_version  # noqa: E402
from estimator.deployment.filtering import WrenchKalmanFilter  # noqa: E402
from estimator.deployment.int8_cpu import cpu_features  # noqa: E402
from estimator.deployment.int8_emulator import Int8Emulator  # noqa: E402
from estimator.deployment.live import LiveConfig, VisualWrenchSensor  # noqa: E402
from estimator.model.preprocess import preprocess, preprocess_array  # noqa: E402
from robot_io import CameraFrame, WrenchEstimate  # noqa: E402
from robot_io.sim.camera import render_gripper_image  # noqa: E402
from robot_io.specs import CAMERA_RATE_HZ  # noqa: E402

FP32, INT8 = "onnxruntime fp32 inference alone", "onnxruntime int8 inference alone"
SENSOR_FP32, SENSOR_INT8 = "sensor, onnxruntime fp32", "sensor, onnxruntime int8"
PEER = "peer: authors' path, torch eager"
OPENCV = ", OpenCV preprocessing"
GRAPH_FP32, GRAPH_INT8 = "fp32 graph with preprocessing, frame in", "int8 graph with preprocessing, frame in"
CHECK, FILTER = "image check alone", "Kalman filter alone"
PIPE_FP32, PIPE_INT8 = "sensor, pipelined, onnxruntime fp32", "sensor, pipelined, onnxruntime int8"
INT8_SPEEDUP_GOAL = 1.5  # int8 / fp32 frames per second
SENSOR_GOAL = 0.95  # sensor / bare inference frames per second
RMSE_GOAL = 0.02  # relative increase of RMSE_F, int8 against fp32
INT8_FLAGS = ("avx2", "avx512f", "avx512_vnni", "avx_vnni", "amx_int8")


def cpu_flags(names: tuple[str, ...] = INT8_FLAGS) -> dict[str, bool]:
    """Which of ``names`` this CPU has (:func:`estimator.deployment.int8_cpu.cpu_features`; all False where unknown)."""
    features = cpu_features()
    return {n: bool(getattr(features, n)) for n in names}


def int8_agreement(fp32: OnnxBackend, int8_path: Path, inputs: list[np.ndarray]) -> dict[str, float]:
    """The int8 plain graph against fp32 on preprocessed frames: the largest RMS of int8 - fp32
    over the six components as a fraction of that component's fp32 standard deviation, with
    ONNX Runtime here and emulated on the other kind of x86 CPU (:mod:`estimator.deployment.int8_emulator`)."""
    x = np.concatenate(inputs)
    a = np.concatenate([fp32(v) for v in inputs])
    here = np.concatenate([OnnxBackend(int8_path, threads=1, torch_threads=None)(v) for v in inputs])
    saturate = not cpu_features().u8s8_saturates
    emulated = Int8Emulator(int8_path).run(x, saturate=saturate)
    spread = np.maximum(a.std(axis=0), 1e-12)

    def worst(b: np.ndarray) -> float:
        return float(np.max(np.sqrt(np.mean((b - a) ** 2, axis=0)) / spread))

    return {"n": len(inputs), "here": worst(here), "other": worst(emulated.outputs), "other_vnni": not saturate,
            "saturated": emulated.total_saturated}


class _Frames:
    """A camera that hands out a new synthetic 480x640 BGR frame on every call."""

    def __init__(self, n: int = 60) -> None:
        rng = np.random.default_rng(0)
        self.images = [render_gripper_image(rng.normal(0, 3, 6), 0.04, frame_index=i) for i in range(n)]
        self.i = 0

    def get_frame(self) -> CameraFrame:
        self.i += 1
        return CameraFrame(self.images[self.i % len(self.images)], self.i / CAMERA_RATE_HZ, self.i)


def synthetic_frames(n: int, seed: int = 1) -> list[np.ndarray]:
    """``n`` rendered eye-in-hand frames (BGR uint8, 480x640) under random wrenches (N, N·m):
    calibration data when no dataset is given (a different seed from the timed frames)."""
    rng = np.random.default_rng(seed)
    return [render_gripper_image(rng.normal(0, 3, 6), rng.uniform(0.0, 0.08), frame_index=i, seed=seed) for i in range(n)]


class PipelinedSensor:
    """The live sensor on its background threads, as a timed row: entering starts it, each call
    waits for its next published estimate, leaving stops it (so it runs only in its own turn)."""

    def __init__(self, backend, meta: CheckpointMeta) -> None:
        camera = _Frames()
        self.sensor = VisualWrenchSensor(camera, backend, meta, clock=lambda: camera.i / CAMERA_RATE_HZ,
                                         filter=WrenchKalmanFilter(), config=LiveConfig(pipelined=True))
        self._published = threading.Semaphore(0)
        finish = self.sensor._finish

        def counted(job, raw):  # noqa: ANN001, ANN202 - the sensor's own step, counted
            est = finish(job, raw)
            self._published.release()
            return est

        self.sensor._finish = counted  # type: ignore[method-assign]

    def __enter__(self) -> "PipelinedSensor":
        self.sensor.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.sensor.stop()
        if self.sensor.error is not None:
            raise RuntimeError(f"the pipelined sensor failed: {self.sensor.error!r}")
        self._published = threading.Semaphore(0)

    def __call__(self) -> None:
        if not self._published.acquire(timeout=10.0):
            raise RuntimeError(f"the pipelined sensor published nothing for 10 s (error: {self.sensor.error!r})")


def _time(fns: dict[str, Callable[[], object]], frames: int, rounds: int) -> dict[str, dict[str, object]]:
    """Time each function: ``rounds`` rounds, each timing ``frames`` calls of every function in
    turn (after up to 15 warm-up calls), so that a slow spell of this shared machine falls on all of
    them alike. A function that is a context manager runs each turn inside it. Per row: ``fps``
    (pooled calls / s), ``p50`` and ``p99`` latency (ms), ``best`` (the fastest round's frames
    per second) and ``rounds`` (each round's frames per second)."""
    lat: dict[str, list[float]] = {k: [] for k in fns}
    per_round: dict[str, list[float]] = {k: [] for k in fns}

    def turn(fn: Callable[[], object]) -> contextlib.AbstractContextManager:
        return fn if isinstance(fn, contextlib.AbstractContextManager) else contextlib.nullcontext()

    for fn in fns.values():
        with turn(fn):
            for _ in range(min(15, frames)):
                fn()
    for _ in range(rounds):
        for name, fn in fns.items():
            with turn(fn):
                for _ in range(3):  # the pipeline fills
                    fn()
                t_start = time.perf_counter()
                for _ in range(frames):
                    t0 = time.perf_counter()
                    fn()
                    lat[name].append(time.perf_counter() - t0)
                per_round[name].append(frames / (time.perf_counter() - t_start))
    out: dict[str, dict[str, object]] = {}
    for name in fns:
        ms = 1e3 * np.array(lat[name])
        out[name] = {"fps": len(ms) / (1e-3 * ms.sum()), "p50": float(np.percentile(ms, 50)),
                     "p99": float(np.percentile(ms, 99)), "best": max(per_round[name]), "rounds": per_round[name]}
    return out


def sensor_step(backend, meta: CheckpointMeta) -> Callable[[], object]:
    """The live sensor's whole per-frame path on ``backend`` (image check, preprocessing, network, Kalman filter, tare)."""
    camera = _Frames()
    sensor = VisualWrenchSensor(camera, backend, meta, clock=lambda: camera.i / CAMERA_RATE_HZ, filter=WrenchKalmanFilter())
    return sensor.step


def graph_step(backend) -> Callable[[], object]:
    """The graph with the preprocessing inside, a new 480x640 frame each call: the sensor's
    network call and nothing else of its path."""
    camera = _Frames()
    return lambda: backend.run_frames(camera.get_frame().image[None])


def check_step(backend, meta: CheckpointMeta) -> Callable[[], object]:
    """The live sensor's image check (the one it builds from ``meta``) on a new frame each call."""
    camera = _Frames()
    checker = VisualWrenchSensor(camera, backend, meta).image_checker
    if checker is None:
        return lambda: None
    return lambda: checker.check(camera.get_frame().image)


def filter_step() -> Callable[[], object]:
    """The sensor's default Kalman filter taking in one new estimate (30 frames/s, noisy wrenches)."""
    kf = WrenchKalmanFilter()
    rng = np.random.default_rng(2)
    wrenches = rng.normal(0.0, 1.0, (64, 6))
    cov = np.eye(6)
    i = [0]

    def run() -> WrenchEstimate:
        i[0] += 1
        return kf.update(WrenchEstimate(t=i[0] / CAMERA_RATE_HZ, wrench=wrenches[i[0] % 64], covariance=cov, frame="sensor",
                                        seq=i[0]))

    return run


def authors_path(model: VFTSNet, cfg: PreprocessConfig) -> Callable[[], object]:
    """The authors' per-frame path: the frame as a float tensor, preprocessed in torch, torch eager (NCHW)."""
    camera = _Frames()
    model = model.eval()

    def run() -> np.ndarray:
        x = preprocess(camera.get_frame().image, cfg)[None]  # resize + crop (+ normalize) on a tensor
        with torch.no_grad():
            return model(x).numpy()

    return run


def _model(args: argparse.Namespace, tmp: Path) -> tuple[VFTSNet, CheckpointMeta, Path]:
    """The checkpoint to benchmark: ``--checkpoint``, or random weights (seed 0) with the released preprocessing."""
    if args.checkpoint is not None:
        model, meta = load_checkpoint(args.checkpoint)
        return model.eval(), meta, args.checkpoint
    torch.manual_seed(0)
    net = VFTSNet().eval()
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=None, library_version=library_version())
    save_checkpoint(tmp / "net.pt", net, meta)
    return net, meta, tmp / "net.pt"


def _calibration(args: argparse.Namespace) -> tuple[list[np.ndarray], str]:
    """Calibration frames and where they came from: the data root's train split, else rendered frames."""
    if args.data is not None:
        from estimator.deployment.calibration import load_calibration_frames

        frames = load_calibration_frames(args.data, "train", args.calibration_frames, seed=0)
        return frames, f"{len(frames)} frames of {args.data / 'train'}"
    return synthetic_frames(args.calibration_frames), f"{args.calibration_frames} rendered synthetic frames"


def accuracy(fp32: OnnxBackend, int8: OnnxBackend, meta: CheckpointMeta, data: Path, split: str,
             eval_frames: int | None, seed: int = 0) -> dict[str, float]:
    """RMSE_F (N) and RMSE_T (N·m) of the fp32 and the int8 plain graphs against the truth of
    ``data/split`` (all samples, or ``eval_frames`` drawn with ``seed``), the frames preprocessed
    as the live sensor does (``preprocess_array``)."""
    from estimator.data.index import scan_dataset
    from estimator.data.torch_dataset import FTDataset
    from estimator.evaluation.metrics import rmse_force, rmse_torque

    samples = scan_dataset(data, split).samples
    if eval_frames is not None and eval_frames < len(samples):
        pick = np.sort(np.random.default_rng(seed).choice(len(samples), size=eval_frames, replace=False))
        samples = [samples[int(i)] for i in pick]
    ds = FTDataset(samples, transform=lambda im: torch.from_numpy(preprocess_array(im, meta.preprocess)[0]))
    truth, out32, out8 = [], [], []
    for i in range(len(ds)):
        item = ds[i]
        x = item["image"][None].numpy()
        truth.append(item["wrench"].numpy())
        out32.append(fp32(x)[0])
        out8.append(int8(x)[0])
    truth_a, a, b = np.array(truth), np.array(out32), np.array(out8)
    return {"n": len(ds), "skipped": len(ds.skipped), "rmse_f_fp32": rmse_force(a, truth_a), "rmse_f_int8": rmse_force(b, truth_a),
            "rmse_t_fp32": rmse_torque(a, truth_a), "rmse_t_int8": rmse_torque(b, truth_a)}


def _ratio(results: dict[str, dict[str, object]], num: str, den: str) -> tuple[float, float, float]:
    """``num`` / ``den`` frames per second, pooled, and its min and max over the rounds."""
    per = [a / b for a, b in zip(results[num]["rounds"], results[den]["rounds"])]  # type: ignore[arg-type]
    return float(results[num]["fps"]) / float(results[den]["fps"]), min(per), max(per)  # type: ignore[arg-type]


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def _print_rows(results: dict[str, dict[str, object]]) -> None:
    print(f"{'':<52} | frames/s | latency p50 (ms) | p99 (ms) | best round (frames/s)")
    for label, r in results.items():
        print(f"{label:<52} | {r['fps']:8.1f} | {r['p50']:16.2f} | {r['p99']:8.1f} | {r['best']:8.1f}")


def _at(row: str, threads: int) -> str:
    """The label of ``row`` timed at ``threads`` inference threads."""
    return f"{row}, {threads} thread{'s' if threads > 1 else ''}"


def _print_goals(results: dict[str, dict[str, object]], flags: dict[str, bool], acc: dict[str, float] | None,
                 threads: int, pipe_threads: int) -> None:
    vnni = flags["avx512_vnni"] or flags["avx_vnni"] or flags["amx_int8"]
    print("\nratios (pooled over the rounds; [min-max of the rounds])")
    r, lo, hi = _ratio(results, INT8, FP32)
    note = " (this CPU has VNNI/AMX: expect more than on one without)" if vnni else ""
    print(f"  int8 / fp32 inference alone:         {r:5.2f}x [{lo:.2f}-{hi:.2f}]  goal >= {INT8_SPEEDUP_GOAL}x{note}: "
          f"{_verdict(r >= INT8_SPEEDUP_GOAL)}")
    for sensor, bare, name in ((SENSOR_FP32, FP32, "fp32"), (SENSOR_INT8, INT8, "int8")):
        r, lo, hi = _ratio(results, sensor, bare)
        print(f"  sensor / inference alone, {name}:      {r:5.2f}  [{lo:.2f}-{hi:.2f}]  goal >= {SENSOR_GOAL}: "
              f"{_verdict(r >= SENSOR_GOAL)}  (synchronous step, one thread in turn)")
    for sensor, bare, full, name in ((PIPE_FP32, FP32, FP32, "fp32"), (PIPE_INT8, INT8, INT8, "int8")):
        k = pipe_threads
        r, lo, hi = _ratio(results, sensor, _at(bare, k))
        print(f"  pipelined sensor / inference alone at {k} thread{'s' if k > 1 else ''}, {name}: {r:5.2f}  [{lo:.2f}-{hi:.2f}]  "
              f"goal >= {SENSOR_GOAL}: {_verdict(r >= SENSOR_GOAL)}")
        r2, lo2, hi2 = _ratio(results, sensor, full)
        r3, _, _ = _ratio(results, sensor, SENSOR_FP32 if name == "fp32" else SENSOR_INT8)
        print(f"      (against inference alone at {threads} threads: {r2:.2f} [{lo2:.2f}-{hi2:.2f}]; "
              f"against the synchronous sensor: {r3:.2f}x)")
    for sensor, bare, name in ((SENSOR_FP32, FP32, "fp32"), (SENSOR_INT8, INT8, "int8")):
        r, lo, hi = _ratio(results, sensor + OPENCV, bare)
        print(f"  same, OpenCV preprocessing, {name}:    {r:5.2f}  [{lo:.2f}-{hi:.2f}]  (no goal: the plain graph behind OpenCV)")
    print("\nwhere the sensor's time goes (ms per frame, p50; the rest: tare, checks, bookkeeping)")
    for sensor, graph, bare, name in ((SENSOR_FP32, GRAPH_FP32, FP32, "fp32"), (SENSOR_INT8, GRAPH_INT8, INT8, "int8")):
        total, net, full = (float(results[k]["p50"]) for k in (sensor, bare, graph))
        check, kf = float(results[CHECK]["p50"]), float(results[FILTER]["p50"])
        print(f"  {name}: sensor {total:.2f} = network {net:.2f} + preprocessing in the graph {full - net:.2f}"
              f" + image check {check:.2f} + filter {kf:.2f} + rest {total - full - check - kf:.2f};"
              f" a 0.95 ratio allows {net / SENSOR_GOAL - net:.2f} beside the network")
    if PEER in results:
        for sensor in (SENSOR_FP32, SENSOR_INT8):
            r = float(results[sensor]["fps"]) / float(results[PEER]["fps"])
            print(f"  {sensor} / authors' path:    {r:5.2f}x  (no goal; torch timed after the ONNX Runtime rounds)")
    if acc is not None:
        inc = acc["rmse_f_int8"] / acc["rmse_f_fp32"] - 1.0
        print(f"\naccuracy on {acc['n']} frames ({acc['skipped']} unreadable skipped):  RMSE_F fp32 {acc['rmse_f_fp32']:.3f} N, "
              f"int8 {acc['rmse_f_int8']:.3f} N;  RMSE_T fp32 {acc['rmse_t_fp32']:.4f} N·m, int8 {acc['rmse_t_int8']:.4f} N·m")
        print(f"  RMSE_F increase int8 over fp32:      {100 * inc:+5.2f} %  goal <= {100 * RMSE_GOAL:.0f} %: "
              f"{_verdict(inc <= RMSE_GOAL)}")


def _parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="bench_live", description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=positive_int, default=200, help="frames per row and round")
    parser.add_argument("--rounds", type=positive_int, default=3, help="rounds of alternating rows")
    parser.add_argument("--threads", type=positive_int, default=2, help="inference threads of each backend")
    parser.add_argument("--calibration-frames", type=positive_int, default=64,
                        help="frames the int8 graph is calibrated on")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: at most 20 frames x 2 rounds (fewer if --frames or --rounds say so), "
                             "16 calibration frames, at most 64 evaluation frames")
    parser.add_argument("--checkpoint", type=Path, default=None, help="a trained checkpoint (default: random weights)")
    parser.add_argument("--data", type=Path, default=None,
                        help="dataset root (authors' layout): calibrate on its train split, report RMSE on --split")
    parser.add_argument("--split", default="test", help="split of --data to evaluate on (default test)")
    parser.add_argument("--eval-frames", type=positive_int, default=None,
                        help="evaluate on this many frames of --split (seeded)")
    parser.add_argument("--agreement-frames", type=positive_int, default=32,
                        help="calibration frames int8 is compared with fp32 on, here and emulated (default 32)")
    return parser


def main(argv: list[str] | None = None) -> None:
    parser = _parser()
    args = parser.parse_args(argv)
    if (args.checkpoint is None) != (args.data is None):
        parser.error("--checkpoint and --data go together (the accuracy needs both)")
    if args.quick:
        args.frames, args.rounds, args.calibration_frames = min(args.frames, 20), min(args.rounds, 2), 16
        args.agreement_frames = min(args.agreement_frames, 4)
        args.eval_frames = min(args.eval_frames or 64, 64)
    try:
        import onnxruntime  # noqa: F401
    except ImportError:
        raise SystemExit("onnxruntime is not installed (pip install 'vfts-skills[onnx]'): nothing to compare")
    from estimator.deployment.quantize import export_onnx_int8

    flags = cpu_flags()
    pipe_threads = max(1, args.threads - 1)
    print(f"CPU: {cpu_features().summary()}")
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        net, meta, ckpt = _model(args, tmp)
        calibration, source = _calibration(args)
        t0 = time.perf_counter()
        int8_plain = export_onnx_int8(ckpt, tmp / "int8.onnx", calibration)
        int8_frames = export_onnx_int8(ckpt, tmp / "int8_frames.onnx", calibration, frame_size=(480, 640))
        print(f"int8 graphs calibrated on {source} in {time.perf_counter() - t0:.1f} s; "
              f"weights {'of ' + str(args.checkpoint) if args.checkpoint else 'random'}")
        backend = {
            "fp32": OnnxBackend(export_onnx(ckpt, tmp / "fp32.onnx"), threads=args.threads),
            "int8": OnnxBackend(int8_plain, threads=args.threads),
            "fp32_frames": OnnxBackend(export_onnx(ckpt, tmp / "fp32_frames.onnx", frame_size=(480, 640)), threads=args.threads),
            "int8_frames": OnnxBackend(int8_frames, threads=args.threads),
            "fp32_dynamic": OnnxBackend(export_onnx(ckpt, tmp / "dyn.onnx", dynamic_batch=True), threads=args.threads),
            # the pipelined sensor's network: the cores but one (the other checks, prepares, filters)
            "fp32_pipe": OnnxBackend(tmp / "fp32.onnx", threads=pipe_threads),
            "int8_pipe": OnnxBackend(int8_plain, threads=pipe_threads),
        }
        acc = None
        if args.data is not None:
            acc = accuracy(backend["fp32"], backend["int8"], meta, args.data, args.split, args.eval_frames)
        agreement = int8_agreement(backend["fp32"], int8_plain,
                                   [preprocess_array(f, meta.preprocess) for f in calibration[:args.agreement_frames]])
        x = preprocess_array(_Frames(1).images[0], meta.preprocess)
        image = _Frames(1).images[0]
        rows: dict[str, Callable[[], object]] = {
            FP32: lambda: backend["fp32"](x),
            INT8: lambda: backend["int8"](x),
            SENSOR_FP32: sensor_step(backend["fp32_frames"], meta),
            SENSOR_INT8: sensor_step(backend["int8_frames"], meta),
            SENSOR_FP32 + OPENCV: sensor_step(backend["fp32"], meta),
            SENSOR_INT8 + OPENCV: sensor_step(backend["int8"], meta),
            "onnxruntime fp32 inference alone, dynamic batch": lambda: backend["fp32_dynamic"](x),
            "OpenCV preprocessing alone": lambda: preprocess_array(image, meta.preprocess),
            GRAPH_FP32: graph_step(backend["fp32_frames"]),
            GRAPH_INT8: graph_step(backend["int8_frames"]),
            CHECK: check_step(backend["fp32_frames"], meta),
            FILTER: filter_step(),
            _at(FP32, pipe_threads): lambda: backend["fp32_pipe"](x),
            _at(INT8, pipe_threads): lambda: backend["int8_pipe"](x),
            PIPE_FP32: PipelinedSensor(backend["fp32_pipe"], meta),
            PIPE_INT8: PipelinedSensor(backend["int8_pipe"], meta),
        }
        results = _time(rows, args.frames, args.rounds)
        torch.set_num_threads(args.threads)  # the ONNX backends set torch to one thread
        channels_last = TorchBackend(copy.deepcopy(net), threads=args.threads)  # converts its model in place
        torch_rows = {PEER: authors_path(net, meta.preprocess),
                      "sensor, torch eager, channels_last": sensor_step(channels_last, meta)}
        results.update(_time(torch_rows, args.frames, args.rounds))
    print(f"{args.rounds} rounds x {args.frames} frames per row, {args.threads} inference threads")
    _print_rows(results)
    _print_goals(results, flags, acc, args.threads, pipe_threads)
    other = "with" if agreement["other_vnni"] else "without"
    print(f"\nint8 against fp32 on {agreement['n']} calibration frames (weights 7bit-first): largest RMS difference "
          f"{agreement['here']:.3f} of the fp32 spread on this CPU, {agreement['other']:.3f} emulated on an x86 CPU "
          f"{other} VNNI" + ("" if agreement["other_vnni"] else f" ({agreement['saturated']} saturated pair sums)"))


if __name__ == "__main__":
    raise SystemExit(run_script("bench_live", main))
