"""The live sensor's delivery delay in simulation (LiveConfig.delivery_delay) and the measured
inference latency that sets it (inference_seconds, simulated_delay)."""

from __future__ import annotations

import numpy as np
import pytest

from estimator.deployment.live import LiveConfig, VisualWrenchSensor, inference_seconds, simulated_delay
from robot_io import CameraFrame, Tare


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class _Camera:
    """A new frame every 1/30 s of the clock."""

    def __init__(self, clock: _Clock) -> None:
        self.clock = clock
        self.image = np.full((480, 640, 3), 120, np.uint8)

    def get_frame(self) -> CameraFrame:
        idx = int(self.clock() * 30 + 1e-9)
        return CameraFrame(self.image, idx / 30, idx)


class _CountingBackend:
    """Returns Fx = the number of the call (1, 2, ...), so each estimate names its frame."""

    name = "counting"

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, batch: np.ndarray) -> np.ndarray:
        self.calls += 1
        return np.array([[float(self.calls), 0, 0, 0, 0, 0]])


def _sensor(delay: float) -> tuple[VisualWrenchSensor, _Clock]:
    clock = _Clock()
    sensor = VisualWrenchSensor(_Camera(clock), _CountingBackend(), clock=clock,
                                config=LiveConfig(kalman=False, image_check=False, delivery_delay=delay))
    return sensor, clock


def test_without_delay_an_estimate_is_readable_at_once() -> None:
    sensor, clock = _sensor(0.0)
    est = sensor.read()
    assert est is not None and est.wrench[0] == 1 and est.t == 0.0 and est.age == 0.0


def test_an_estimate_arrives_a_delay_after_its_frame_and_in_order() -> None:
    delay = 2 / 30
    sensor, clock = _sensor(delay)
    seen = []
    for k in range(12):  # read at 60 Hz for 0.2 s
        clock.t = k / 60
        est = sensor.read()
        seen.append(None if est is None else (est.t, float(est.wrench[0]), est.age))
    assert seen[:4] == [None] * 4  # the first frame (t = 0) is readable from t = 2/30 on
    for t_read, item in zip((k / 60 for k in range(12)), seen):
        if item is None:
            continue
        t_frame, fx, age = item
        assert t_frame + delay <= t_read + 1e-9  # never before its delay
        assert age == pytest.approx(t_read - t_frame)
        assert age < delay + 1 / 30 + 1e-9  # the newest delivered frame, not an older one
    frames = [fx for _, fx, _ in filter(None, seen)]
    assert frames == sorted(frames)  # in capture order


def test_a_new_tare_applies_to_estimates_not_yet_delivered() -> None:
    sensor, clock = _sensor(1 / 30)
    sensor.read()  # frame 0 computed (Fx = 1), pending
    sensor.tare_state = Tare(bias=np.array([1.0, 0, 0, 0, 0, 0]))
    clock.t = 1 / 30
    est = sensor.read()
    assert est is not None and est.t == 0.0 and est.wrench[0] == pytest.approx(0.0)  # tared on delivery


def test_a_steady_delay_longer_than_the_stale_limit_is_not_stale() -> None:
    clock = _Clock()
    sensor = VisualWrenchSensor(_Camera(clock), _CountingBackend(), clock=clock,
                                config=LiveConfig(kalman=False, image_check=False, delivery_delay=0.3, stale_after=0.2))
    for k in range(9):  # frames 0-8 computed as they come, none delivered before t = 0.3
        clock.t = k / 30
        assert sensor.read() is None
    clock.t = 0.31
    est = sensor.read()
    # 0.31 s old, but it arrived 0.01 s ago and new ones keep coming: late, not stale
    assert est is not None and not est.stale and est.arrived == pytest.approx(0.3)
    assert est.delay == pytest.approx(0.3) and est.age == pytest.approx(0.31)
    for k in range(10, 40):  # every frame arrives 0.3 s after its capture
        clock.t = k / 30 + 1e-6
        est = sensor.read()
        assert not est.stale and est.delay == pytest.approx(0.3) and est.age == pytest.approx(0.3, abs=1e-3)


def test_stale_when_no_new_estimate_arrives_for_the_stale_limit() -> None:
    clock = _Clock()
    camera = _Camera(clock)
    sensor = VisualWrenchSensor(camera, _CountingBackend(), clock=clock,
                                config=LiveConfig(kalman=False, image_check=False, delivery_delay=0.3, stale_after=0.2))
    for k in range(20):
        clock.t = k / 30
        sensor.read()
    camera.get_frame = lambda: CameraFrame(camera.image, 19 / 30, 19)  # the camera stops at frame 19
    clock.t = 19 / 30 + 0.3 + 0.19  # the last frame arrived 0.19 s ago
    assert not sensor.read().stale
    clock.t = 19 / 30 + 0.3 + 0.21  # 0.21 s since the last arrival
    est = sensor.read()
    assert est.stale and est.t == pytest.approx(19 / 30)


def test_measured_inference_time_becomes_whole_camera_frames() -> None:
    assert simulated_delay(0.0) == 1  # at least one frame
    assert simulated_delay(0.010) == 1
    assert simulated_delay(1 / 30) == 1
    assert simulated_delay(0.034) == 2
    assert simulated_delay(0.1, camera_hz=15) == 2
    with pytest.raises(ValueError, match="seconds"):
        simulated_delay(-0.01)
    sensor, _ = _sensor(0.0)
    seconds = inference_seconds(sensor, sensor.camera.image, runs=3)
    assert 0.0 < seconds < 1.0
    assert sensor.backend.calls == 5  # two warm-up runs, then three timed
    assert sensor.frames_processed == 0  # the filter, tare and estimates are untouched
    with pytest.raises(ValueError, match="runs"):
        inference_seconds(sensor, sensor.camera.image, runs=0)


def test_bad_delay_raises() -> None:
    with pytest.raises(ValueError, match="delivery_delay"):
        LiveConfig(delivery_delay=-0.1)
