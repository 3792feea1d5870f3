"""vfts-export --int8: static int8 quantization (QDQ) of a trained VFTS-Net, calibrated on training frames.

The model is trained here, briefly, on a tiny generated dataset in the authors' layout (a bright
square whose position follows Fx and Fy, as in tests/test_train.py, but with every component a
linear function of the square's position, so that the model learns all six) at a reduced input size
(crop 112 of a 128-px resize): a few Adam steps set the batch-norm statistics and move the
backbone off its initialization, then the linear head is fit by ridge regression on the pooled
features. The head fit matters for what the tolerances mean: after a few steps alone the
outputs hardly change from frame to frame, and an error "small against their spread" would
then be small against nothing.
"""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, preprocess, save_checkpoint
from estimator.backends import OnnxBackend, export_onnx, main as export_main
from estimator.checkpoint import library_version
from estimator.dataset_layout import write_sample
from estimator.index import scan_dataset, wrench_array
from estimator.live import LiveConfig, VisualWrenchSensor
from estimator.metrics import rmse_force, rmse_torque
from estimator.preprocess import preprocess_array
from estimator.quantize import (MIN_CALIBRATION_FRAMES, export_onnx_int8, load_calibration_frames, quantize_onnx,
                                select_calibration_samples)
from robot_io import CameraFrame

ort = pytest.importorskip("onnxruntime", reason="onnxruntime is the optional extra 'onnx'")
onnx = pytest.importorskip("onnx", reason="the ONNX graph needs the onnx package (extra 'onnx')")

SMALL = PreprocessConfig(resize_short=128, crop_size=112, crop_top=16)
#: RMS of int8 - fp32 per output component, as a fraction of the fp32 outputs' standard
#: deviation over the held-out frames (the signal the network reads from the images). Below 0.1
#: the int8 outputs keep more than 99 % of the fp32 outputs' variance across frames (R^2 of
#: int8 against fp32 > 1 - 0.1^2): int8 tells the frames apart as fp32 does. Measured here:
#: 0.04-0.06.
RMS_TOLERANCE = 0.1
#: The largest |int8 - fp32| of any frame and component, as a fraction of that component's
#: fp32 standard deviation. Measured here: 0.07-0.11 (a uint8 step of a late activation is
#: 1/255 of its calibrated range, and on some frames several steps add up).
MAX_TOLERANCE = 0.2


def _image(w: np.ndarray) -> np.ndarray:
    img = np.full((480, 640, 3), 40, np.uint8)
    cx, cy = int(300 - 50 * w[1]), int(285 + 50 * w[0])  # image-right = -Fy, image-down = +Fx
    cv2.rectangle(img, (cx - 30, cy - 30), (cx + 30, cy + 30), (255, 255, 255), -1)
    return img


def _make_dataset(root: Path, sessions: dict[str, int], n: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    for split, count in sessions.items():
        for s in range(count):
            for k in range(n):
                fx, fy = rng.uniform(-2.5, 2.5, 2)
                w = np.array([fx, fy, -4 + fx, 0.1 * fy, -0.1 * fx, 0.03 * (fx - fy)])
                t = 1663012345.0 + 1000 * s + k / 10
                write_sample(root / split / f"{split}_{s}", t, _image(w), t + 0.008, w, write_state=False)


def _fit_head(net: VFTSNet, x: torch.Tensor, y: torch.Tensor, ridge: float = 0.1) -> None:
    """Set the linear head to the ridge regression of ``y`` (N, 6) on the pooled features of ``x``."""
    with torch.no_grad():
        f = net.features(x).double().numpy()
    t = y.double().numpy()
    mu, t_mean = f.mean(0), t.mean(0)
    fc = f - mu
    lam = ridge * np.trace(fc.T @ fc) / fc.shape[1]
    w = np.linalg.solve(fc.T @ fc + lam * np.eye(fc.shape[1]), fc.T @ (t - t_mean))
    head = net.fc_layers[1]
    with torch.no_grad():
        head.weight.copy_(torch.from_numpy(w.T).float())
        head.bias.copy_(torch.from_numpy(t_mean - mu @ w).float())


def _train(root: Path, path: Path, steps: int = 20) -> Path:
    samples = scan_dataset(root, "train").samples
    x = torch.stack([preprocess(cv2.imread(str(s.image_path)), SMALL) for s in samples])
    y = torch.from_numpy(wrench_array(samples)).float()
    torch.manual_seed(0)
    net = VFTSNet()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(0)
    for _ in range(steps):
        idx = torch.randint(0, len(x), (8,), generator=gen)
        loss = torch.nn.functional.mse_loss(net(x[idx]), y[idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
    net.eval()
    _fit_head(net, x, y)
    meta = CheckpointMeta(gripper="tendon", preprocess=SMALL, dropout=0.0, loss_weight_c=None, target_mean=None,
                          residual_cov=None, library_version=library_version())
    save_checkpoint(path, net, meta)
    return path


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("int8_data")
    _make_dataset(root, {"train": 3, "test": 2}, n=12)
    return root


@pytest.fixture(scope="module")
def checkpoint(dataset, tmp_path_factory) -> Path:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # one thread trains faster than two on a busy 2-core machine
    try:
        return _train(dataset, tmp_path_factory.mktemp("int8_run") / "net.pt")
    finally:
        torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def calibration(dataset) -> list[np.ndarray]:
    return load_calibration_frames(dataset, "train", n=32, seed=0)


@pytest.fixture(scope="module")
def held_out(dataset) -> tuple[list[np.ndarray], np.ndarray]:
    """The test split's frames (never calibrated on) and their true wrenches."""
    samples = scan_dataset(dataset, "test").samples
    return [cv2.imread(str(s.image_path)) for s in samples], wrench_array(samples)


@pytest.fixture(scope="module")
def plain_pair(checkpoint, calibration, tmp_path_factory) -> tuple[Path, Path]:
    out = tmp_path_factory.mktemp("int8_plain")
    fp32 = export_onnx(checkpoint, out / "fp32.onnx")
    int8 = export_onnx_int8(checkpoint, out / "int8.onnx", calibration)
    return fp32, int8


def _op_counts(path: Path) -> Counter:
    return Counter(node.op_type for node in onnx.load(str(path)).graph.node)


def _assert_close(int8: np.ndarray, fp32: np.ndarray, truth: np.ndarray) -> None:
    """int8 within the tolerances above of fp32, whose outputs vary with the frames as the true wrenches do."""
    spread = fp32.std(axis=0)
    assert np.all(spread > 0.5 * truth.std(axis=0)), (spread, truth.std(axis=0))  # a trained model's outputs
    diff = np.abs(int8 - fp32)
    rms = np.sqrt(np.mean(diff**2, axis=0)) / spread
    worst = diff.max(axis=0) / spread
    assert np.all(rms < RMS_TOLERANCE), f"RMS |int8 - fp32| / fp32 std per component: {rms.round(3)}"
    assert np.all(worst < MAX_TOLERANCE), f"max |int8 - fp32| / fp32 std per component: {worst.round(3)}"


def test_int8_outputs_stay_close_to_fp32_on_a_trained_model(plain_pair, held_out) -> None:
    frames, truth = held_out
    fp32, int8 = (OnnxBackend(p, threads=1) for p in plain_pair)
    x = [preprocess_array(f, SMALL) for f in frames]
    a = np.concatenate([fp32(v) for v in x])
    b = np.concatenate([int8(v) for v in x])
    _assert_close(b, a, truth)
    # against the truth int8 costs a small part of the model's own error (measured: about 2 %)
    assert rmse_force(b, truth) <= 1.1 * rmse_force(a, truth)
    assert rmse_torque(b, truth) <= 1.1 * rmse_torque(a, truth)


def test_the_int8_file_is_quantized_and_smaller(plain_pair) -> None:
    fp32, int8 = plain_pair
    assert int8.stat().st_size < 0.4 * fp32.stat().st_size  # int8 weights: about a quarter
    ops = _op_counts(int8)
    assert ops["QuantizeLinear"] >= 20 and ops["DequantizeLinear"] >= 40, ops
    assert ops["Conv"] == 20 and _op_counts(fp32)["QuantizeLinear"] == 0
    model = onnx.load(str(int8))
    inits = {t.name: t for t in model.graph.initializer}
    gemm = next(n for n in model.graph.node if n.op_type == "Gemm")
    assert inits[gemm.input[1]].data_type == onnx.TensorProto.FLOAT  # the head stays in float
    first_q = next(n for n in model.graph.node if n.op_type == "QuantizeLinear")
    assert first_q.input[0] == "image" and inits[first_q.input[2]].data_type == onnx.TensorProto.UINT8
    for path in (fp32, int8):  # the checkpoint's 112-px crop, not the released model's 224
        assert OnnxBackend(path).session.get_inputs()[0].shape == [1, 3, 112, 112]


def test_the_frames_graph_in_int8_keeps_its_preprocessing_in_float(checkpoint, calibration, held_out, tmp_path) -> None:
    frames, truth = held_out
    fp32 = OnnxBackend(export_onnx(checkpoint, tmp_path / "f32.onnx", frame_size=(480, 640)), threads=1)
    path = export_onnx_int8(checkpoint, tmp_path / "f8.onnx", calibration, frame_size=(480, 640))
    int8 = OnnxBackend(path, threads=1)
    assert int8.takes_frames and int8.frame_shape == (480, 640, 3)
    nodes = list(onnx.load(str(path)).graph.node)
    first_q = next(i for i, n in enumerate(nodes) if n.op_type == "QuantizeLinear")
    assert {n.op_type for n in nodes[:first_q]} >= {"Slice", "Cast", "Resize", "Mul"}  # float, before any quantization
    assert nodes[first_q].input[0] == "image"
    a = np.concatenate([fp32.run_frames(f[None]) for f in frames])
    b = np.concatenate([int8.run_frames(f[None]) for f in frames])
    _assert_close(b, a, truth)
    camera_frames = iter(frames)

    class _Camera:
        seq = 0

        def get_frame(self) -> CameraFrame:
            self.seq += 1
            return CameraFrame(next(camera_frames), self.seq / 30, self.seq)

    sensor = VisualWrenchSensor(_Camera(), int8, clock=lambda: 0.0, config=LiveConfig(image_check=False))
    est = sensor.step()  # the live sensor hands the int8 graph whole frames, as the fp32 one
    np.testing.assert_allclose(est.raw, b[0], rtol=1e-6)


def test_a_geometry_the_crop_first_nodes_do_not_cover(checkpoint, calibration, held_out, tmp_path) -> None:
    """240x320 frames: the traced torch preprocessing goes in front of the int8 network instead."""
    small = [cv2.resize(f, (320, 240), interpolation=cv2.INTER_AREA) for f in held_out[0]]
    fp32 = OnnxBackend(export_onnx(checkpoint, tmp_path / "s32.onnx", frame_size=(240, 320)), threads=1)
    int8 = OnnxBackend(export_onnx_int8(checkpoint, tmp_path / "s8.onnx", calibration, frame_size=(240, 320)), threads=1)
    assert int8.takes_frames and int8.frame_shape == (240, 320, 3)
    _assert_close(np.concatenate([int8.run_frames(f[None]) for f in small]),
                  np.concatenate([fp32.run_frames(f[None]) for f in small]), held_out[1])


def test_the_cli_writes_an_int8_file_the_backend_runs(checkpoint, dataset, held_out, tmp_path, capsys) -> None:
    out = tmp_path / "cli" / "vfts_int8.onnx"
    assert export_main([str(checkpoint), str(out), "--int8", "--calibration", str(dataset),
                        "--calibration-frames", "16", "--frame-size", "480", "640"]) == 0
    assert "int8, calibrated on 16 frames" in capsys.readouterr().out
    backend = OnnxBackend(out, threads=1)
    assert backend.takes_frames and _op_counts(out)["QuantizeLinear"] >= 20
    got = backend.run_frames(held_out[0][0][None])
    assert got.shape == (1, 6) and np.all(np.isfinite(got))


def test_the_calibration_draw_is_seeded_and_spans_the_sessions(dataset) -> None:
    a = select_calibration_samples(dataset, "train", n=12, seed=0)
    assert a == select_calibration_samples(dataset, "train", n=12, seed=0)
    assert a != select_calibration_samples(dataset, "train", n=12, seed=1)
    assert len({s.session for s in a}) == 3 and all(s.split == "train" for s in a)
    order = [(s.session, s.t_image) for s in a]
    assert order == sorted(order) and len(set(order)) == 12  # dataset order, no repeats


@pytest.mark.parametrize("extra, message", [
    (["--int8"], "--int8 needs --calibration DATA_ROOT"),
    (["--calibration", "{data}"], "--calibration only applies with --int8"),
    (["--int8", "--calibration", "{missing}"], "calibration folder {missing} does not exist"),
    (["--int8", "--calibration", "{empty}"], "calibration folder {empty} has no frames in its 'train' split"),
    (["--int8", "--calibration", "{data}", "--calibration-split", "val"], "has no 'val' split folder"),
    (["--int8", "--calibration", "{data}", "--calibration-frames", "1000"],
     "too few calibration frames: {data}/train has 36 frames, fewer than the 1000 asked for"),
    (["--int8", "--calibration", "{data}", "--calibration-frames", "2"],
     f"too few calibration frames asked for: 2 (at least {MIN_CALIBRATION_FRAMES})"),
    (["--int8", "--calibration", "{data}", "--calibration-seed", "-1"], "--calibration-seed must be a non-negative int, got -1"),
    (["--int8", "--calibration", "{data}", "--opset", "5"], "opset 5 is not one the ONNX exporter writes: give 7 to"),
])
def test_cli_errors_name_the_problem(extra, message, checkpoint, dataset, tmp_path, capsys) -> None:
    (tmp_path / "empty" / "train" / "session" / "cam").mkdir(parents=True)
    paths = {"data": str(dataset), "missing": str(tmp_path / "missing"), "empty": str(tmp_path / "empty")}
    argv = [str(checkpoint), str(tmp_path / "out.onnx")] + [a.format(**paths) for a in extra]
    assert export_main(argv) == 2
    err = capsys.readouterr().err
    assert message.format(**paths) in err and err.startswith("vfts-export: ") and err.count("\n") == 1
    assert not (tmp_path / "out.onnx").exists()


def test_library_errors_name_the_problem(checkpoint, calibration, tmp_path) -> None:
    with pytest.raises(ValueError, match=f"too few calibration frames: 3 \\(at least {MIN_CALIBRATION_FRAMES}\\)"):
        export_onnx_int8(checkpoint, tmp_path / "x.onnx", calibration[:3])
    fp32 = export_onnx(checkpoint, tmp_path / "fp32.onnx")
    x = [preprocess_array(f, SMALL) for f in calibration]
    with pytest.raises(ValueError, match="unknown calibration method 'kl'"):
        quantize_onnx(fp32, tmp_path / "x.onnx", x, method="kl")
    with pytest.raises(ValueError, match=r"does not fit the graph's input 'image' \[1, 3, 112, 112\]"):
        quantize_onnx(fp32, tmp_path / "x.onnx", [np.zeros((1, 3, 224, 224), np.float32)] * 10)
    with pytest.raises(FileNotFoundError, match="calibration folder .*nowhere does not exist"):
        load_calibration_frames(tmp_path / "nowhere")


def test_bench_live_quick_prints_the_goals_and_where_the_sensor_time_goes(capsys) -> None:
    """benchmarks/bench_live.py --quick (random weights): every row is timed, each goal gets a
    verdict, and the sensor's per-frame time is split into its measured parts."""
    import runpy

    ns = runpy.run_path(str(Path(__file__).resolve().parents[1] / "benchmarks" / "bench_live.py"))
    ns["main"](["--quick"])
    out = capsys.readouterr().out
    assert out.startswith("CPU: ")
    for row in ("onnxruntime int8 inference alone", "sensor, onnxruntime int8", "image check alone",
                "Kalman filter alone", "int8 graph with preprocessing, frame in", "peer: authors' path",
                "sensor, pipelined, onnxruntime int8", "onnxruntime int8 inference alone, 1 thread"):
        line = next(ln for ln in out.splitlines() if ln.startswith(row))
        assert float(line.split("|")[1]) > 0  # frames/s
    # the synchronous and the pipelined sensor, fp32 and int8
    assert out.count("goal >= 0.95: ") == 4 and "int8 / fp32 inference alone" in out
    assert out.count("pipelined sensor / inference alone at 1 thread") == 2
    for name in ("fp32", "int8"):
        line = next(ln for ln in out.splitlines() if ln.strip().startswith(f"{name}: sensor "))
        parts = [float(v) for v in line.replace(";", " ").split() if v.replace(".", "", 1).replace("-", "", 1).isdigit()]
        sensor, network, graph_pre, check, kf = parts[:5]
        # timings only: their order is not asserted (a loaded CPU can swap two medians)
        assert sensor > 0 and network > 0 and check > 0 and kf > 0


def test_export_refuses_a_graph_onnx_runtime_cannot_load_and_keeps_the_old_file(checkpoint, dataset, tmp_path, capsys,
                                                                                  monkeypatch) -> None:
    """vfts-export --opset 5 used to say it wrote a model that ONNX Runtime then refused. Now an
    opset the exporter does not write is refused first, and every written graph is loaded with
    ONNX Runtime before it replaces anything: one line, status 2, the old file left as it was."""
    import estimator.backends as backends

    out = tmp_path / "model.onnx"
    assert export_main([str(checkpoint), str(out)]) == 0
    before = out.read_bytes()
    capsys.readouterr()
    assert export_main([str(checkpoint), str(out), "--opset", "5"]) == 2
    ops = backends.supported_opsets()
    assert capsys.readouterr().err == (f"vfts-export: opset 5 is not one the ONNX exporter writes: give {ops.start} "
                                       f"to {ops.stop - 1} (default 17)\n")
    # opset 6: the exporter writes it, ONNX Runtime has no BatchNormalization of that version
    monkeypatch.setattr(backends, "supported_opsets", lambda: range(6, 24))
    for argv in ([], ["--int8", "--calibration", str(dataset), "--calibration-frames", "8"]):
        assert export_main([str(checkpoint), str(out), "--opset", "6"] + argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("vfts-export: opset 6: ONNX Runtime cannot load the exported graph (")
        assert "BatchNormalization" in err and err.endswith("; nothing was written (the default opset, 17, loads)\n")
        assert err.count("\n") == 1 and ".partial" not in err
        assert out.read_bytes() == before and not list(tmp_path.glob("*.partial"))
    with pytest.raises(ValueError, match=r"^opset 6: ONNX Runtime cannot load the exported graph \(.*BatchNormalization"):
        export_onnx(checkpoint, tmp_path / "lib.onnx", opset=6)
    assert not (tmp_path / "lib.onnx").exists()
    assert export_main([str(tmp_path / "no_such.pt"), str(tmp_path / "x.onnx")]) == 2
    assert capsys.readouterr().err == f"vfts-export: checkpoint not found: {str(tmp_path / 'no_such.pt')!r}\n"


def test_export_names_an_output_it_cannot_write(checkpoint, dataset, tmp_path, capsys) -> None:
    """OUT.onnx that is a folder, or whose folder is a file: one line naming it, status 2, for
    the fp32 and the int8 path; the library raises ValueError with the same text."""
    (tmp_path / "a_folder").mkdir()
    (tmp_path / "a_file").write_text("x")
    cases = [(tmp_path / "a_folder", f"ONNX output {tmp_path / 'a_folder'} is a folder, not a file"),
             (tmp_path / "a_file" / "m.onnx", f"the folder of ONNX output {tmp_path / 'a_file'} is a file, not a folder")]
    int8 = ["--int8", "--calibration", str(dataset), "--calibration-frames", "8"]
    for out, message in cases:
        for extra in ([], int8):
            assert export_main([str(checkpoint), str(out)] + extra) == 2
            assert capsys.readouterr().err == f"vfts-export: {message}\n"
        with pytest.raises(ValueError, match=re.escape(message)):
            export_onnx(checkpoint, out)
    assert list((tmp_path / "a_folder").iterdir()) == []
