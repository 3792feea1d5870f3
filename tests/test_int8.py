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
from estimator.cli.export import main as export_main
from estimator.deployment.backends import OnnxBackend
from estimator.deployment.export import export_onnx
from estimator.model.checkpoint import library_version
from estimator.data.layout import write_sample
from estimator.data.index import scan_dataset, wrench_array
from estimator.deployment.int8_check import read_check_metadata, write_check_metadata
from estimator.deployment.int8_cpu import cpu_features, cpu_mismatch
from estimator.deployment.int8_emulator import MIN_SATURATING_PAIR, Int8Emulator
from estimator.deployment.live import LiveConfig, VisualWrenchSensor
from estimator.evaluation.metrics import rmse_force, rmse_torque
from estimator.model.preprocess import preprocess_array
from estimator.deployment.calibration import MIN_CALIBRATION_FRAMES, load_calibration_frames, select_calibration_samples
from estimator.deployment.quantize import export_onnx_int8, quantize_onnx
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
    """The export checks int8 against fp32 on held-out frames (here the test split, at the
    10 % RMSE_F limit the small model's int8 is held to above; the default 2 % refuses it, see
    test_the_export_refuses_an_int8_graph_over_the_limit), prints the CPU's features and the
    check, and records them in the graph."""
    out = tmp_path / "cli" / "vfts_int8.onnx"
    assert export_main([str(checkpoint), str(out), "--int8", "--calibration", str(dataset),
                        "--calibration-frames", "16", "--frame-size", "480", "640", "--check-split", "test",
                        "--check-frames", "8", "--max-rmse-increase", "10"]) == 0
    printed = capsys.readouterr().out
    assert "int8, calibrated on 16 frames" in printed
    assert printed.startswith(f"CPU: {cpu_features().summary()}\n")
    assert f"checked on {dataset / 'test'}: weights 7bit-first: RMSE_F int8 " in printed
    assert "on 8 held-out frames" in printed and "emulated on an x86 CPU with" in printed
    meta = read_check_metadata(out)
    assert meta["vfts_int8_weights"] == "7bit-first" and meta["int8_check_frames"] == "8"
    assert meta["int8_checked_vnni"] == ("1" if cpu_features().vnni else "0")
    assert abs(float(meta["int8_rmse_f_increase"])) <= 0.1 and abs(float(meta["int8_rmse_f_increase_other_emulated"])) <= 0.1
    backend = OnnxBackend(out, threads=1)
    assert backend.cpu_warning is None  # checked on this very CPU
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
    with pytest.raises(ValueError, match=r"check frames: 1 frames and 2 wrenches \(need the same number, at least 2\)"):
        export_onnx_int8(checkpoint, tmp_path / "x.onnx", calibration, check=(calibration[:1], np.zeros((2, 6))))
    with pytest.raises(ValueError, match="unknown weights '6bit'"):
        export_onnx_int8(checkpoint, tmp_path / "x.onnx", calibration, weights="6bit")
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
    verdict, and the sensor's per-frame time is split into its measured parts. Timed over 3
    frames in one round (--quick's 20 x 2 more than double the test's time, 31 s against 14 s
    here): what is checked is that every row and verdict is there, not the timings."""
    import runpy

    ns = runpy.run_path(str(Path(__file__).resolve().parents[1] / "benchmarks" / "bench_live.py"))
    ns["main"](["--quick", "--frames", "3", "--rounds", "1"])
    out = capsys.readouterr().out
    assert out.startswith(f"CPU: {cpu_features().summary()}\n")  # the int8 flags, and whether pairs saturate
    agreement = next(ln for ln in out.splitlines() if ln.startswith("int8 against fp32 on 4 calibration frames"))
    here, other = (float(v) for v in re.findall(r"difference (\S+) of the fp32 spread on this CPU, (\S+) emulated", agreement)[0])
    assert np.isfinite(here) and np.isfinite(other) and here >= 0 and other >= 0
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
    import estimator.deployment.export as export

    out = tmp_path / "model.onnx"
    assert export_main([str(checkpoint), str(out)]) == 0
    before = out.read_bytes()
    capsys.readouterr()
    assert export_main([str(checkpoint), str(out), "--opset", "5"]) == 2
    ops = export.supported_opsets()
    assert capsys.readouterr().err == (f"vfts-export: opset 5 is not one the ONNX exporter writes: give {ops.start} "
                                       f"to {ops.stop - 1} (default 17)\n")
    # opset 6: the exporter writes it, ONNX Runtime has no BatchNormalization of that version
    monkeypatch.setattr(export, "supported_opsets", lambda: range(6, 24))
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


# ----------------------------------------------------------------------------------------------
# The CPU: ONNX Runtime's U8S8 kernels on x86 without VNNI add byte-product pairs in 16 bits


@pytest.fixture(scope="module")
def weight_variants(plain_pair, calibration, tmp_path_factory) -> dict[str, Path]:
    """The plain network quantized with each weight precision (``7bit-first`` is plain_pair's default)."""
    out = tmp_path_factory.mktemp("int8_weights")
    x = [preprocess_array(f, SMALL) for f in calibration]
    graphs = {"7bit-first": plain_pair[1]}
    for mode in ("8bit", "7bit"):
        graphs[mode] = quantize_onnx(plain_pair[0], out / f"{mode}.onnx", x, weights=mode)
    return graphs


@pytest.fixture(scope="module")
def emulated(weight_variants, held_out) -> dict[tuple[str, bool], object]:
    """Emulated outputs per precision, with (True) and without (False) 16-bit saturation: of the
    first 8 held-out frames, and of all 24 for the default on a CPU without VNNI (where the
    tolerances of test_int8_outputs_stay_close_to_fp32_on_a_trained_model are asserted)."""
    x = np.concatenate([preprocess_array(f, SMALL) for f in held_out[0]])
    out = {(mode, sat): Int8Emulator(weight_variants[mode]).run(x[:8], saturate=sat)
           for mode in ("7bit-first", "8bit") for sat in (False, True)}
    out[("7bit-first", True)] = Int8Emulator(weight_variants["7bit-first"]).run(x, saturate=True)
    return out


def _rms_over_spread(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean((b - a) ** 2, axis=0)) / a.std(axis=0)


def test_the_emulator_computes_what_onnx_runtime_computes_on_this_cpu(weight_variants, emulated, held_out) -> None:
    """The emulation that matches this CPU (saturating where it lacks VNNI) agrees with ONNX
    Runtime here to a small part of int8's own difference from fp32, for 8-bit weights as for
    the default: the numbers the other tests take from the emulator are ONNX Runtime's."""
    saturates = cpu_features().u8s8_saturates
    x = [preprocess_array(f, SMALL) for f in held_out[0][:8]]
    fp32 = OnnxBackend(weight_variants["7bit-first"].with_name("fp32.onnx"), threads=1)
    a = np.concatenate([fp32(v) for v in x])
    for mode in ("7bit-first", "8bit"):
        ort_out = np.concatenate([OnnxBackend(weight_variants[mode], threads=1)(v) for v in x])
        emu = emulated[(mode, saturates)].outputs[:8]
        # measured: 0.001-0.003, against 0.03-0.14 between ONNX Runtime's int8 and fp32
        assert np.all(_rms_over_spread(emu, ort_out) < 0.01), (mode, _rms_over_spread(emu, ort_out))
        assert np.all(_rms_over_spread(emu, ort_out) < 0.5 * _rms_over_spread(ort_out, a))


def test_full_8_bit_weights_saturate_the_first_convolution_on_a_cpu_without_vnni(plain_pair, weight_variants,
                                                                                 emulated, held_out) -> None:
    """Why the small model's int8 went wrong on AVX2: with 8-bit weights the first convolution
    (camera pixels in, up to 255) has weight pairs of one sign that sum past 128, the bright
    square drives them past 32767, and the saturated sums move the outputs by a quarter of their
    spread. The default (first convolution in 7 bits) cannot saturate there and stays within
    the tolerances on such a CPU; all-7-bit weights cannot saturate anywhere."""
    stem = next(iter(Int8Emulator(weight_variants["8bit"]).qconvs))
    bounds = {mode: Int8Emulator(path).bound() for mode, path in weight_variants.items()}
    assert bounds["8bit"].pairs[stem] > 0 and bounds["7bit-first"].pairs[stem] == 0
    assert bounds["7bit"].worst_pair < MIN_SATURATING_PAIR and not bounds["7bit"].can_saturate
    sat8 = emulated[("8bit", True)]
    assert sat8.saturated[stem] > 0.9 * sat8.total_saturated  # measured: 99.9 %
    assert emulated[("8bit", False)].total_saturated == 0
    truth = held_out[1][:8]
    x = [preprocess_array(f, SMALL) for f in held_out[0][:8]]
    fp32 = OnnxBackend(plain_pair[0], threads=1)
    a = np.concatenate([fp32(v) for v in x])
    assert np.max(_rms_over_spread(sat8.outputs, a)) > 2 * RMS_TOLERANCE  # measured: 0.26-0.28 (24 frames)
    default = emulated[("7bit-first", True)]  # all 24 held-out frames, as the test of ONNX Runtime here
    assert default.saturated.get(stem, 0) == 0
    truth = held_out[1]
    a = np.concatenate([fp32(preprocess_array(f, SMALL)) for f in held_out[0]])
    _assert_close(default.outputs, a, truth)
    assert rmse_force(default.outputs, truth) <= 1.1 * rmse_force(a, truth)
    assert rmse_torque(default.outputs, truth) <= 1.1 * rmse_torque(a, truth)


def test_cpu_features_read_the_flags(tmp_path) -> None:
    """The Stretch RE1's i5-8259U (AVX2, no VNNI) saturates; a VNNI or AMX CPU does not; a
    machine without /proc/cpuinfo says it does not know."""
    def info(flags: str) -> Path:
        path = tmp_path / f"cpuinfo_{len(flags)}"
        path.write_text(f"processor\t: 0\nmodel name\t: Test CPU\nflags\t\t: fpu sse4_1 {flags}\n\nprocessor\t: 1\n")
        return path

    re1 = cpu_features(info("avx avx2 fma"), machine="x86_64")
    assert re1.avx2 and not re1.vnni and re1.u8s8_saturates and re1.model == "Test CPU"
    assert "avx2 yes, avx512f no, avx512_vnni no" in re1.summary() and "saturate" in re1.summary()
    skylake = cpu_features(info("avx2 avx512f avx512bw"), machine="x86_64")
    assert skylake.avx512f and skylake.u8s8_saturates
    for flags in ("avx2 avx512f avx512_vnni", "avx2 avx_vnni", "avx2 avx512f amx_int8 amx_tile"):
        assert not cpu_features(info(flags), machine="x86_64").u8s8_saturates
    assert not cpu_features(info("neon asimd"), machine="aarch64").u8s8_saturates
    unknown = cpu_features(tmp_path / "none", machine="x86_64")
    assert not unknown.known and "unknown" in unknown.summary()
    assert re1.as_metadata()["int8_checked_vnni"] == "0" and re1.as_metadata()["int8_checked_avx2"] == "1"


def test_the_backend_warns_on_a_cpu_whose_vnni_differs_from_the_checking_one(weight_variants, tmp_path) -> None:
    import shutil
    import warnings

    from estimator.deployment.int8_check import Int8Check

    here = cpu_features()
    other = type(here)(model="Other CPU", machine=here.machine, known=True, avx2=True, avx512_vnni=not here.vnni)
    for cpu, warns in ((here, False), (other, here.known)):
        path = shutil.copyfile(weight_variants["7bit-first"], tmp_path / f"{cpu.model[:5]}.onnx")
        check = Int8Check(weights="7bit-first", frames=8, cpu=cpu, rmse_f_fp32=1.0, rmse_f_int8=1.01,
                          rmse_f_int8_other=1.015, other_vnni=not cpu.vnni, saturated=0)
        write_check_metadata(path, "7bit-first", check)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            backend = OnnxBackend(path, threads=1)
        ours = [w for w in caught if "was checked on a CPU" in str(w.message)]
        assert len(ours) == int(warns) and (backend.cpu_warning is not None) == warns
        if warns:
            message = str(ours[0].message)
            assert "\n" not in message and "Other CPU" in message and "+1.50 %" in message
    assert cpu_mismatch({"vfts_int8_weights": "8bit"}, "x.onnx", warn=False) is None  # exported without a check
    assert cpu_mismatch({}, "fp32.onnx", warn=False) is None


def test_the_export_refuses_an_int8_graph_over_the_limit(checkpoint, dataset, tmp_path, capsys) -> None:
    """The small model's int8 costs more than 2 % RMSE_F (it is held to 10 % above): at the
    default limit the export says so in one line, status 2, and leaves nothing behind."""
    out = tmp_path / "refused.onnx"
    argv = [str(checkpoint), str(out), "--int8", "--calibration", str(dataset), "--calibration-frames", "16",
            "--check-split", "test", "--check-frames", "8", "--weights", "8bit"]
    assert export_main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("vfts-export: int8 misses the 2 % RMSE_F limit: weights 8bit: RMSE_F int8 ") and err.count("\n") == 1
    assert "emulated on an x86 CPU with" in err and "nothing was written" in err
    assert not out.exists() and not list(tmp_path.glob("*.partial"))
    for extra, message in ((["--weights", "8bit", "--reduce-range"], "--reduce-range is --weights 7bit"),
                           (["--check-frames", "1"], "--check-frames must be at least 2, got 1"),
                           (["--max-rmse-increase", "-1"], "--max-rmse-increase must be a percentage")):
        assert export_main(argv[:-2] + extra) == 2
        assert message in capsys.readouterr().err
    assert export_main([str(checkpoint), str(out), "--weights", "7bit"]) == 2
    assert "--weights only applies with --int8" in capsys.readouterr().err
