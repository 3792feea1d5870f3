"""The live visual sensor: read() contract, staleness, tare, torch/ONNX parity, a skill on it."""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch

import skills
from estimator import CheckpointMeta, PreprocessConfig, VFTSNet, preprocess, save_checkpoint
from estimator.deployment.backends import OnnxBackend, TorchBackend, make_backend
from estimator.deployment.export import export_onnx
from estimator.model.checkpoint import library_version
from estimator.deployment.live import LiveConfig, VisualWrenchSensor
from robot_io import CameraFrame
from robot_io.sim import MockStretch


def _net(seed: int = 0) -> VFTSNet:
    torch.manual_seed(seed)
    return VFTSNet().eval()


#: The skills on the sensor read random weights at a 64 px crop (the paper's region, scaled):
#: what they check is the loop, which is the same at any input size, and a grasp's few hundred
#: frames cost a tenth of the 224 px network's time (the simulated clock stands still meanwhile).
SMALL_META = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(resize_short=79, crop_size=64, crop_top=15),
                            dropout=0.0, loss_weight_c=None, target_mean=None, residual_cov=None,
                            library_version=library_version())


class _Camera:
    """Frames from a list of images at 30 Hz on a given clock; fails after ``fail_after`` frames."""

    def __init__(self, clock, fail_after: int | None = None) -> None:
        self.clock, self.fail_after = clock, fail_after
        rng = np.random.default_rng(0)
        self.image = rng.integers(0, 255, (480, 640, 3), dtype=np.uint8)
        self.calls = 0

    def get_frame(self) -> CameraFrame:
        idx = int(self.clock() * 30)
        if self.fail_after is not None and idx >= self.fail_after:
            raise OSError("camera unplugged")
        return CameraFrame(self.image, idx / 30, idx)


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_estimates_carry_the_frame_time_and_age() -> None:
    clock = _Clock()
    sensor = VisualWrenchSensor(_Camera(clock), TorchBackend(_net()), clock=clock)
    clock.t = 0.05
    est = sensor.read()  # synchronous: read() processes the new frame
    assert est is not None and est.frame == "sensor" and est.seq == 1
    assert est.t == pytest.approx(1 / 30) and est.age == pytest.approx(0.05 - 1 / 30)
    assert est.raw is not None and est.covariance.shape == (6, 6)
    again = sensor.read()
    assert again.seq == 1 and sensor.frames_processed == 1  # same frame: not processed twice
    clock.t = 0.1
    assert sensor.read().seq == 2


def test_a_stopped_camera_reads_stale_never_fresh() -> None:
    clock = _Clock()
    sensor = VisualWrenchSensor(_Camera(clock, fail_after=3), TorchBackend(_net()), clock=clock)
    clock.t = 0.07
    fresh = sensor.read()
    assert not fresh.stale
    clock.t = 0.5  # the camera now raises
    late = sensor.read()
    assert late.stale and late.seq == fresh.seq and late.age > 0.4
    assert isinstance(sensor.error, OSError)


def test_the_sensor_goes_on_when_its_camera_comes_back() -> None:
    """A camera that fails for a while (unplugged, reconnecting) makes the estimates stale with
    the failure in ``error``; once it gives frames again they are fresh and ``error`` clears."""
    clock = _Clock()
    camera = _Camera(clock)
    sensor = VisualWrenchSensor(camera, TorchBackend(_net()), clock=clock)
    clock.t = 0.05
    assert not sensor.read().stale
    real = camera.get_frame
    camera.get_frame = lambda: (_ for _ in ()).throw(OSError("camera unplugged"))  # type: ignore[method-assign]
    clock.t = 0.1
    down = sensor.read()
    assert down.stale and isinstance(sensor.error, OSError)
    camera.get_frame = real  # type: ignore[method-assign]
    clock.t = 0.15
    back = sensor.read()
    assert not back.stale and back.seq == down.seq + 1 and sensor.error is None


def test_tare_zeroes_a_static_scene() -> None:
    clock = _Clock()
    camera = _Camera(clock)
    sensor = VisualWrenchSensor(camera, TorchBackend(_net()), clock=clock)

    def sleep(dt: float) -> None:
        clock.t += dt

    before = sensor.read().wrench
    assert np.linalg.norm(before) > 1e-3  # random weights give some non-zero wrench
    sensor.tare(n=3, sleep=sleep)
    clock.t += 0.05
    np.testing.assert_allclose(sensor.read().wrench, 0.0, atol=1e-5)


def test_a_tare_on_flagged_frames_times_out_saying_so_and_keeps_the_old_tare() -> None:
    """A black image is flagged by the image check: such frames never enter a tare, the time-out
    says how many were flagged and why, and the previous tare stays."""
    clock = _Clock()
    camera = _Camera(clock)
    camera.image = np.zeros_like(camera.image)
    sensor = VisualWrenchSensor(camera, TorchBackend(_net()), clock=clock)
    before = sensor.tare_state

    def sleep(dt: float) -> None:
        clock.t += dt

    with pytest.raises(TimeoutError, match=r"only 0 of 3 usable new frames arrived within 0.1 s \(\d+ frames flagged"):
        sensor.tare(n=3, timeout=0.1, sleep=sleep)
    assert sensor.tare_state is before


def test_background_thread_at_camera_rate() -> None:
    t0 = time.monotonic()
    clock = lambda: time.monotonic() - t0  # noqa: E731
    sensor = VisualWrenchSensor(_Camera(clock), TorchBackend(_net(), threads=1), clock=clock)
    with sensor:
        deadline = time.monotonic() + 5.0
        while sensor.frames_processed < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert sensor.frames_processed >= 2
    est = sensor.read()
    assert est is not None and est.seq == sensor.frames_processed


class _EveryCall:
    """A camera with a new frame on every call (as fast as the sensor can take them), each frame
    a different image, so the estimates tell which frame they came from."""

    def __init__(self, n: int = 12, fail_at: int | None = None) -> None:
        rng = np.random.default_rng(3)
        self.images = [rng.integers(0, 255, (480, 640, 3), dtype=np.uint8) for _ in range(n)]
        self.i, self.fail_at = 0, fail_at

    def get_frame(self) -> CameraFrame:
        if self.fail_at is not None and self.i >= self.fail_at:
            raise OSError("camera unplugged")
        self.i = min(self.i + 1, len(self.images))  # the last frame repeats: nothing new after it
        return CameraFrame(self.images[self.i - 1], self.i / 30, self.i)


@pytest.mark.parametrize("pipelined", [True, False])
def test_the_background_threads_give_what_step_gives_frame_by_frame(pipelined) -> None:
    """Pipelined or not, the background sensor processes every new frame once, in order, with the
    same filter and tare as synchronous steps (the network on one thread, the rest on another)."""
    net = _net()
    sync = VisualWrenchSensor(_EveryCall(), TorchBackend(net, threads=1), clock=lambda: 0.0,
                              config=LiveConfig(stale_after=1e9))
    expected = [sync.step() for _ in range(12)]
    threaded = VisualWrenchSensor(_EveryCall(), TorchBackend(net, threads=1), clock=lambda: 0.0,
                                  config=LiveConfig(stale_after=1e9, pipelined=pipelined))
    seen: list[int] = []
    with threaded:
        deadline = time.monotonic() + 10.0
        while threaded.frames_processed < 12 and time.monotonic() < deadline:
            est = threaded.read()
            if est is not None and (not seen or est.seq != seen[-1]):
                seen.append(est.seq)
            time.sleep(0.001)
    assert threaded.error is None and threaded.frames_processed == 12
    last = threaded.read()
    assert last.seq == 12 and last.t == pytest.approx(expected[-1].t)
    np.testing.assert_allclose(last.wrench, expected[-1].wrench, rtol=1e-5, atol=1e-6)  # same filter path
    assert seen == sorted(seen)  # published in frame order


def test_a_camera_failure_on_the_pipelined_threads_reads_stale() -> None:
    sensor = VisualWrenchSensor(_EveryCall(fail_at=3), TorchBackend(_net(), threads=1), clock=lambda: 0.1,
                                config=LiveConfig(stale_after=1e9, pipelined=True))
    with sensor:
        deadline = time.monotonic() + 10.0
        # the threads go on after the camera failed (it may come back): the frame on the network
        # then is finished too
        while (sensor.error is None or sensor.frames_processed < 3) and time.monotonic() < deadline:
            time.sleep(0.005)
        assert isinstance(sensor.error, OSError)
        est = sensor.read()
    assert est is not None and est.stale and est.seq == 3  # the frames before the failure were finished
    with pytest.raises(ValueError, match="pipelined"):
        LiveConfig(pipelined="yes")


def test_torch_and_onnx_agree(tmp_path) -> None:
    pytest.importorskip("onnxruntime", reason="onnxruntime is the optional extra 'onnx'")
    pytest.importorskip("onnx", reason="export needs the onnx package (extra 'onnx')")
    net = _net(3)
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=None, library_version=library_version())
    ckpt = tmp_path / "net.pt"
    save_checkpoint(ckpt, net, meta)
    path = export_onnx(ckpt, tmp_path / "net.onnx")
    x = torch.rand(1, 3, 224, 224)
    a = TorchBackend(net)(x)
    b = OnnxBackend(path)(x)
    assert np.max(np.abs(a - b)) <= 1e-4 * np.max(np.abs(a))  # within 1e-4 relative
    batch = export_onnx(ckpt, tmp_path / "batch.onnx", dynamic_batch=True)
    x2 = torch.rand(3, 3, 224, 224)
    assert np.max(np.abs(TorchBackend(net)(x2) - OnnxBackend(batch)(x2))) <= 1e-4 * np.max(np.abs(TorchBackend(net)(x2)))
    assert make_backend("onnx", onnx_path=path).name == "onnx"
    with pytest.raises(FileNotFoundError, match="missing.onnx"):
        OnnxBackend(tmp_path / "missing.onnx")
    with pytest.raises(ValueError, match="unknown backend"):
        make_backend("tflite")


def test_a_skill_runs_on_the_visual_sensor_with_the_simulated_frames() -> None:
    """grasp_blanket reads VFTS-Net on MockStretch's synthetic frames. The weights are random
    (no trained checkpoint ships), so this checks the pipeline, not the accuracy: fresh
    estimates at camera rate through the skill's loop, each delivered one camera frame after its
    capture (the simulated clock stands still during inference), and a safe stop at the travel
    bound."""
    robot = MockStretch(seed=0)
    sensor = VisualWrenchSensor(robot, TorchBackend(_net()), SMALL_META, clock=robot.now,
                                config=LiveConfig(delivery_delay=1 / 30))
    res = skills.grasp_blanket(robot, sensor=sensor, config=skills.GraspConfig(max_travel=0.02))
    assert res.reason in ("no_contact", "force_limit")  # random weights: either is a safe stop
    assert not res.success
    assert sensor.frames_processed >= 10  # tare plus descent, one inference per new frame
    robot.sleep(0.5)
    assert not robot.get_status().is_moving()


def test_from_checkpoint_picks_backend_and_filter_from_the_config(tmp_path) -> None:
    net = _net(1)
    cov = (np.eye(6) * 0.5).tolist()
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=cov, library_version=library_version())
    ckpt = tmp_path / "net.pt"
    save_checkpoint(ckpt, net, meta)
    clock = _Clock()
    sensor = VisualWrenchSensor.from_checkpoint(_Camera(clock), ckpt, LiveConfig.from_dict({"backend": "torch"}), clock=clock)
    assert sensor.backend.name == "torch" and sensor.filter is not None
    np.testing.assert_allclose(sensor.filter.config.measurement_cov, np.asarray(cov))  # R from the checkpoint
    clock.t = 0.05
    assert sensor.read().seq == 1
    with pytest.raises(ValueError, match=r"unknown LiveConfig keys: \['gpu'\]"):
        LiveConfig.from_dict({"backend": "torch", "gpu": True})
    with pytest.raises(ValueError, match="onnx_path is required"):
        LiveConfig(backend="onnx")


def test_onnx_with_the_preprocessing_inside_matches_the_torch_pipeline(tmp_path) -> None:
    pytest.importorskip("onnxruntime", reason="onnxruntime is the optional extra 'onnx'")
    pytest.importorskip("onnx", reason="export needs the onnx package (extra 'onnx')")
    net = _net(4)
    meta = CheckpointMeta(gripper="pneumatic", preprocess=PreprocessConfig(gripper="pneumatic"), dropout=0.0,
                          loss_weight_c=None, target_mean=None, residual_cov=None, library_version=library_version())
    ckpt = tmp_path / "net.pt"
    save_checkpoint(ckpt, net, meta)
    backend = OnnxBackend(export_onnx(ckpt, tmp_path / "frames.onnx", frame_size=(480, 640)))
    assert backend.takes_frames and backend.frame_shape == (480, 640, 3)
    clock = _Clock()
    camera = _Camera(clock)
    expected = TorchBackend(net)(preprocess(camera.image, meta.preprocess)[None])
    got = backend.run_frames(camera.image[None])
    assert np.max(np.abs(got - expected)) <= 1e-4 * np.max(np.abs(expected))  # same crop (pneumatic: left 84)
    clock.t = 0.05
    est = VisualWrenchSensor(camera, backend, meta, clock=clock).read()  # the sensor hands it whole frames
    np.testing.assert_allclose(est.raw, got[0], rtol=1e-6)
    with pytest.raises(ValueError, match="takes camera frames"):
        backend(torch.zeros(1, 3, 224, 224))
    with pytest.raises(ValueError, match=r"frames must be uint8 of shape \(B, 480, 640, 3\)"):
        backend.run_frames(np.zeros((1, 240, 320, 3), np.uint8))


class _FrozenCamera:
    """The robot's camera, but from ``at`` (s) on it keeps delivering its last image with new
    frame numbers and times: a stuck camera driver."""

    def __init__(self, robot: MockStretch, at: float) -> None:
        self.robot, self.at, self.last = robot, at, None

    def get_frame(self):
        frame = self.robot.get_frame()
        if self.robot.now() < self.at or self.last is None:
            self.last = frame
            return frame
        return type(frame)(image=self.last.image, t=frame.t, seq=frame.seq)


def test_the_visual_sensor_on_a_frozen_camera_stops_the_skill() -> None:
    """The issue's case on the real live sensor: identical frames give identical network outputs
    with fresh timestamps; the monitor sees the frozen raw output (the filter's keeps moving)."""
    robot = MockStretch(seed=0)
    sensor = VisualWrenchSensor(_FrozenCamera(robot, at=1.0), TorchBackend(_net()), SMALL_META, clock=robot.now)
    res = skills.grasp_blanket(robot, sensor=sensor, config=skills.GraspConfig(max_travel=0.05))
    assert res.reason == "frozen_estimate" and not res.success, res.metrics
    robot.sleep(0.3)
    assert not robot.get_status().is_moving()
    assert float(np.linalg.norm(robot.contact_wrench()[:3])) < 1.0


def test_the_live_sensor_reports_its_delay_and_warns_beyond_what_the_skills_control() -> None:
    """Each estimate says when it arrived; the sensor's report is their delay from capture; a
    95th percentile beyond ``max_delay`` warns once."""
    from robot_io import CameraFrame

    class Clock:
        t = 0.0

        def __call__(self) -> float:
            return self.t

    class Camera:
        def __init__(self, clock) -> None:
            self.clock, self.image = clock, np.full((480, 640, 3), 120, np.uint8)

        def get_frame(self) -> CameraFrame:
            k = int(self.clock() * 30 + 1e-9)
            return CameraFrame(self.image, k / 30, k)

    class Const:
        name = "const"

        def __call__(self, batch):
            return np.zeros((1, 6))

    for delay, warns in ((0.2, False), (0.35, True)):
        clock = Clock()
        sensor = VisualWrenchSensor(Camera(clock), Const(), clock=clock,
                                    config=LiveConfig(kalman=False, image_check=False, delivery_delay=delay))
        assert sensor.delay_stats() is None
        import warnings as _w
        with _w.catch_warnings(record=True) as caught:
            _w.simplefilter("always")
            for k in range(60):
                clock.t = k / 30
                sensor.read()
        stats = sensor.delay_stats()
        assert stats.median == pytest.approx(delay) and stats.n == 60
        said = [str(w.message) for w in caught if "after their frame's capture" in str(w.message)]
        assert len(said) == (1 if warns else 0), said
        if warns:
            assert "350 ms" in said[0] and "beyond the 300 ms the skills control" in said[0]
