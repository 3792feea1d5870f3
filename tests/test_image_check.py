"""The image check: normal simulated views pass, unusable ones are flagged with the right code,
the statistics survive dict/JSON/checkpoint round trips, and the live sensor marks flagged
frames invalid without feeding them to its filter."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import torch

from estimator.model.checkpoint import CheckpointMeta, library_version, load_checkpoint, save_checkpoint
from estimator.deployment.filtering import KalmanConfig, WrenchKalmanFilter
from estimator.model.image_check_config import ImageCheckConfig
from estimator.model.image_check import (
    IMAGE_COVERED,
    IMAGE_DARK,
    IMAGE_OVEREXPOSED,
    IMAGE_UNFAMILIAR,
    REASONS,
    ImageChecker,
    ImageStats,
    default_check,
    image_stats_of,
)
from estimator.deployment.live import LiveConfig, VisualWrenchSensor
from estimator.model.net import VFTSNet
from estimator.model.preprocess import PreprocessConfig
from robot_io import CameraFrame
from robot_io.sim import MockStretch
from robot_io.sim.camera import render_gripper_image

def _frames(seeds: range, per_seed: int, salt: int) -> list[np.ndarray]:
    """Simulated views over seeds, apertures, held objects and wrenches (every 4th a large, clipped load)."""
    out = []
    holdings = (None, "cloth", "blanket")
    for s in seeds:
        rng = np.random.default_rng([salt, s])
        for k in range(per_seed):
            w = np.concatenate([rng.uniform(-10, 10, 3), rng.uniform(-0.6, 0.6, 3)])
            if k % 4 == 0:
                w *= 2.5
            out.append(render_gripper_image(w, rng.uniform(0.0, 0.12), holding=holdings[k % 3], seed=s,
                                            frame_index=int(rng.integers(0, 10_000))))
    return out


@pytest.fixture(scope="module")
def stats() -> ImageStats:
    return ImageStats.from_images(_frames(range(0, 10), 16, salt=1))  # 160 training views, seeds 0-9


@pytest.fixture(scope="module")
def normal_frames() -> list[np.ndarray]:
    frames = _frames(range(100, 125), 5, salt=2)  # 125 views from seeds the statistics never saw
    for seed in (200, 201, 202):
        robot = MockStretch(seed=seed)
        for _ in range(3):
            frames.append(robot.get_frame().image)
            robot.sleep(0.2)
    return frames


@pytest.fixture(scope="module")
def base_frame() -> np.ndarray:
    return render_gripper_image([2.0, -1.0, -3.0, 0.0, 0.0, 0.1], 0.06, holding="cloth", seed=300, frame_index=7)


def _smooth_scene(seed: int = 0) -> np.ndarray:
    """Random smooth texture spanning the grey range: a scene that is not the gripper."""
    noise = np.random.default_rng(seed).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    return cv2.normalize(cv2.GaussianBlur(noise, (0, 0), 15), None, 0, 255, cv2.NORM_MINMAX)


def test_normal_views_are_never_flagged(stats, normal_frames) -> None:
    checker = ImageChecker(stats)
    assert len(normal_frames) >= 130
    flags = [checker.check(f) for f in normal_frames]
    assert flags.count(None) == len(flags), {r: flags.count(r) for r in set(flags)}
    assert all(default_check(f) is None for f in normal_frames)  # nor by the absolute check
    distances = [checker.measure(f)[1] for f in normal_frames]
    assert max(distances) < 0.9 * checker.limits.max_distance  # with room to spare


def test_unusable_views_are_flagged_with_their_reason(stats, base_frame) -> None:
    checker = ImageChecker(stats)
    dark_blur = cv2.GaussianBlur((base_frame * 0.3).astype(np.uint8), (0, 0), 40)  # a finger over the lens
    cases = {
        IMAGE_DARK: [np.zeros_like(base_frame), np.full_like(base_frame, 8), (base_frame * 0.3).astype(np.uint8)],
        IMAGE_OVEREXPOSED: [np.full_like(base_frame, 250), np.full_like(base_frame, 255)],
        IMAGE_COVERED: [np.full_like(base_frame, 128), dark_blur],
        IMAGE_UNFAMILIAR: [_smooth_scene(0), _smooth_scene(1), cv2.flip(base_frame, 0),  # another scene, upside down
                           np.roll(base_frame, 160, axis=0)],  # the gripper a third of the view up
    }
    for reason, images in cases.items():
        for i, image in enumerate(images):
            assert checker.check(image) == reason, (reason, i)
            assert stats.check(image) == reason
    # a view of the bare bed sheet (camera turned away from the gripper): featureless and far from training
    sheet = cv2.resize(base_frame[:150], (640, 480), interpolation=cv2.INTER_LINEAR)
    assert checker.check(sheet) in (IMAGE_COVERED, IMAGE_UNFAMILIAR)


def test_the_absolute_check_alone_catches_plainly_unusable_frames(base_frame) -> None:
    checker = ImageChecker(None)
    assert checker.check(np.zeros_like(base_frame)) == IMAGE_DARK
    assert checker.check(np.full_like(base_frame, 250)) == IMAGE_OVEREXPOSED
    assert checker.check(np.full_like(base_frame, 128)) == IMAGE_COVERED
    noisy_grey = np.clip(np.random.default_rng(0).normal(90, 20, base_frame.shape), 0, 255).astype(np.uint8)
    assert checker.check(noisy_grey) == IMAGE_COVERED  # sensor noise is not texture
    assert checker.check(cv2.GaussianBlur((base_frame * 0.3).astype(np.uint8), (0, 0), 40)) == IMAGE_COVERED
    # Without training statistics another scene cannot be told apart: that needs the checkpoint's stats.
    assert checker.check(_smooth_scene()) is None and checker.check(base_frame) is None
    assert checker.limits.max_distance is None and checker.limits.min_brightness is None


def test_lighting_and_mounting_changes_the_model_was_trained_for_pass(stats, base_frame) -> None:
    """Brightness/contrast within the training colour jitter (0.5 by default), noise, a slight
    blur and a camera mount a few pixels off are not flags."""
    checker = ImageChecker(stats)
    b = base_frame.astype(np.float32)
    variants = {
        "dim 0.6": b * 0.6,
        "bright 1.35": b * 1.35,
        "low contrast": 0.6 * b + 0.4 * b.mean(),
        "gamma 0.7": 255 * (b / 255) ** 0.7,
        "noise 8": b + np.random.default_rng(0).normal(0, 8, b.shape),
        "blur 3 px": cv2.GaussianBlur(b, (0, 0), 3),
        "shifted 12 px": np.roll(b, 12, axis=1),
    }
    for name, v in variants.items():
        assert checker.check(np.clip(v, 0, 255).astype(np.uint8)) is None, name


def test_limits_come_from_the_training_range_never_looser_than_the_absolute_ones(base_frame) -> None:
    frames = _frames(range(0, 4), 8, salt=3)
    bright = ImageStats.from_images(frames)
    dim = ImageStats.from_images([(f * 0.5).astype(np.uint8) for f in frames])
    assert dim.brightness[0] == pytest.approx(0.5 * bright.brightness[0], rel=0.02)
    cfg = ImageCheckConfig()
    for s in (bright, dim):
        lim = ImageChecker(s).limits
        assert lim.max_dark_fraction <= cfg.max_dark_fraction
        assert lim.max_saturated_fraction <= cfg.max_saturated_fraction
        assert lim.min_texture >= cfg.min_texture
        assert lim.min_brightness == pytest.approx((1 - cfg.brightness_margin) * s.brightness[0])
        expected = max(cfg.min_unfamiliar_distance, cfg.unfamiliar_factor * s.distance[1])
        assert lim.max_distance == pytest.approx(expected)
    very_dim = (base_frame * 0.3).astype(np.uint8)  # 0.6 of the dim set's brightness
    assert ImageChecker(bright).check(very_dim) == IMAGE_DARK
    assert ImageChecker(dim).check(very_dim) is None  # a model trained on dim frames takes it
    # a checker built with stats measures with the stats' settings, whatever the config says
    assert ImageChecker(bright, ImageCheckConfig(dark_level=60.0)).check(very_dim) == IMAGE_DARK


def test_stats_roundtrip_through_dict_and_json(stats, normal_frames, base_frame) -> None:
    d = stats.to_dict()
    again = ImageStats.from_dict(json.loads(json.dumps(d)))
    assert again.to_dict() == d
    np.testing.assert_array_equal(again.template_mean, stats.template_mean)
    assert again.template_size == (40, 30) and again.n_images == 160
    a, b = ImageChecker(stats), ImageChecker(again)
    for image in normal_frames[:5] + [np.zeros_like(base_frame), _smooth_scene()]:
        assert a.check(image) == b.check(image)
        assert a.measure(image)[1] == pytest.approx(b.measure(image)[1])
    with pytest.raises(ValueError, match=r"unknown image stats keys: \['colour'\]"):
        ImageStats.from_dict({**d, "colour": 1})
    with pytest.raises(ValueError, match=r"image stats lack keys: \['texture'\]"):
        ImageStats.from_dict({k: v for k, v in d.items() if k != "texture"})
    with pytest.raises(ValueError, match="template_mean .* and template_spread .* differ in shape"):
        ImageStats.from_dict({**d, "template_spread": [[1.0] * 10] * 10})
    with pytest.raises(ValueError, match="brightness range is reversed"):
        ImageStats.from_dict({**d, "brightness": [200.0, 100.0]})
    with pytest.raises(ValueError, match="template_spread must be > 0"):
        ImageStats.from_dict({**d, "template_spread": np.zeros((30, 40)).tolist()})


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory, stats):
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("ckpt") / "net.pt"
    meta = CheckpointMeta(gripper="tendon", preprocess=PreprocessConfig(), dropout=0.0, loss_weight_c=None,
                          target_mean=None, residual_cov=None, library_version=library_version(),
                          image_stats=stats.to_dict())
    save_checkpoint(path, VFTSNet().eval(), meta)
    return path, meta


def test_stats_roundtrip_through_a_checkpoint_and_old_metas_still_load(checkpoint, stats) -> None:
    path, meta = checkpoint
    _, loaded = load_checkpoint(path)
    assert loaded.image_stats == stats.to_dict() == meta.image_stats
    np.testing.assert_array_equal(ImageStats.from_dict(loaded.image_stats).template_spread, stats.template_spread)
    old = {k: v for k, v in meta.to_dict().items() if k != "image_stats"}  # written before the image check
    assert CheckpointMeta.from_dict(old).image_stats is None
    with pytest.raises(ValueError, match="unknown checkpoint meta keys"):
        CheckpointMeta.from_dict({**old, "image_statistics": {}})
    with pytest.raises(ValueError, match="image stats lack keys"):
        CheckpointMeta.from_dict({**old, "image_stats": {"n_images": 3}})
    with pytest.raises(ValueError, match="image_stats must be a mapping"):
        CheckpointMeta.from_dict({**old, "image_stats": [1, 2]})


class _Camera:
    """Each get_frame() is a new frame at 30 Hz: the simulated view, black for frame numbers in ``black``."""

    def __init__(self, black: range, clock=None) -> None:
        self.black, self.seq, self.clock = black, 0, clock
        self.views = _frames(range(400, 402), 4, salt=4)

    def get_frame(self) -> CameraFrame:
        self.seq += 1
        if self.clock is not None:
            self.clock.t = self.seq / 30
        image = self.views[self.seq % len(self.views)]
        if self.seq in self.black:
            image = np.zeros_like(image)
        return CameraFrame(image, self.seq / 30, self.seq)


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class _MeanBackend:
    """A stand-in network, fast and image dependent: every output is ``10 (mean input - 0.5)``
    (the default preprocessing gives inputs in [0, 1]: a black frame gives -5)."""

    name = "mean"

    def __call__(self, batch) -> np.ndarray:
        return np.full((1, 6), 10.0 * (float(np.asarray(batch).mean()) - 0.5))


def test_a_camera_that_turns_black_gives_invalid_estimates_and_recovers(stats) -> None:
    clock = _Clock()
    camera = _Camera(black=range(6, 11), clock=clock)
    filt = WrenchKalmanFilter(KalmanConfig())
    sensor = VisualWrenchSensor(camera, _MeanBackend(), clock=clock, filter=filt, image_checker=ImageChecker(stats))
    ests = []
    for k in range(1, 15):
        ests.append(sensor.step())
        if k == 5:
            state_before = filt.state
        if k == 10:
            np.testing.assert_array_equal(filt.state, state_before)  # flagged frames never reach the filter
    assert [e.seq for e in ests] == list(range(1, 15))
    assert [e.t for e in ests] == pytest.approx([k / 30 for k in range(1, 15)])
    assert [e.invalid for e in ests] == [None] * 5 + [IMAGE_DARK] * 5 + [None] * 4
    assert sensor.frames_flagged == 5 and sensor.frames_processed == 14
    black = ests[5]
    np.testing.assert_allclose(black.raw, -5.0)  # the network's output on a black frame, unfiltered
    np.testing.assert_allclose(black.wrench, black.raw)  # (zero tare)
    assert not np.allclose(ests[4].wrench, black.wrench)  # good frames are filtered, far from the black output


def test_read_keeps_the_invalid_code_and_tare_skips_flagged_frames(stats) -> None:
    clock = _Clock()
    sensor = VisualWrenchSensor(_Camera(black=range(1, 4), clock=clock), _MeanBackend(), clock=clock,
                                image_checker=ImageChecker(stats), config=LiveConfig(kalman=False))
    est = sensor.read()
    assert est.invalid == IMAGE_DARK and est.seq == 1 and not est.stale
    assert est.to_dict()["invalid"] == IMAGE_DARK
    tare = sensor.tare(n=3, sleep=lambda dt: None)  # frames 2-3 are black, 4-6 are used
    assert sensor.frames_flagged == 3 and sensor.frames_processed == 6
    assert np.all(tare.bias > -3.0)  # no black frame's output (-5) in the bias
    assert sensor.read().invalid is None
    blind = VisualWrenchSensor(_Camera(black=range(1, 1000), clock=clock), _MeanBackend(), clock=clock,
                               image_checker=ImageChecker(stats))
    with pytest.raises(TimeoutError, match=r"0 of 3 usable new frames.*frames flagged: \{'image_dark'"):
        blind.tare(n=3, timeout=0.2, sleep=lambda dt: None)
    assert np.all(blind.tare_state.bias == 0.0)  # the old tare is kept


def test_from_checkpoint_wires_the_stats_and_the_check_can_be_turned_off(checkpoint) -> None:
    path, _ = checkpoint
    clock = _Clock()
    sensor = VisualWrenchSensor.from_checkpoint(_Camera(black=range(2, 3), clock=clock), path, clock=clock)
    assert sensor.image_checker is not None and sensor.image_checker.stats is not None
    assert [sensor.step().invalid for _ in range(3)] == [None, IMAGE_DARK, None]
    # the authors' checkpoints have no statistics: the absolute check still runs
    plain = VisualWrenchSensor(_Camera(black=range(1, 2)), _MeanBackend())
    assert plain.image_checker is not None and plain.image_checker.stats is None
    assert plain.step().invalid == IMAGE_DARK
    off = VisualWrenchSensor(_Camera(black=range(1, 2)), _MeanBackend(), config=LiveConfig(image_check=False))
    assert off.image_checker is None and off.step().invalid is None
    assert LiveConfig.from_dict({"image_check": False}).image_check is False


def test_image_stats_of_samples_the_raw_training_frames_without_touching_the_global_rngs(tmp_path) -> None:
    from estimator.data.layout import write_sample
    from estimator.data.index import scan_dataset

    views = _frames(range(500, 503), 4, salt=5)
    for k, image in enumerate(views):
        write_sample(tmp_path / "train" / "s0", 1663012345.0 + k, image, 1663012345.008 + k, np.zeros(6))
    (tmp_path / "train" / "s0" / "cam" / "1663012345_000.jpg").write_bytes(b"not a jpeg")  # unreadable: skipped
    samples = scan_dataset(tmp_path, "train").samples
    np_state, torch_state = np.random.get_state()[1].copy(), torch.get_rng_state().clone()
    d, n = image_stats_of(samples, seed=0, max_images=8)
    assert np.array_equal(np.random.get_state()[1], np_state) and torch.equal(torch.get_rng_state(), torch_state)
    assert 7 <= n <= 8 and d["n_images"] == n
    assert image_stats_of(samples, seed=0, max_images=8) == (d, n)  # seeded
    d_all, n_all = image_stats_of(samples, seed=0, hflip=True)
    assert n_all == 11 and d_all["n_images"] == 22  # each readable frame and its mirror image
    assert ImageChecker(ImageStats.from_dict(d_all)).check(cv2.flip(views[3], 1)) is None
    assert image_stats_of([], seed=0) == (None, 0)


def test_bad_inputs_raise_clear_errors(stats, base_frame) -> None:
    checker = ImageChecker(stats)
    with pytest.raises(ValueError, match=r"shape \(H, W, 3\)"):
        checker.check(base_frame[..., 0])
    with pytest.raises(ValueError, match="must be uint8"):
        checker.check(base_frame.astype(np.float32))
    with pytest.raises(ValueError, match="must be a numpy array"):
        checker.check(base_frame.tolist())
    with pytest.raises(ValueError, match="smaller than the 80x60 px thumbnail"):
        checker.check(np.zeros((40, 40, 3), np.uint8))
    with pytest.raises(ValueError, match="at least one image"):
        ImageStats.from_images([])
    with pytest.raises(ValueError, match=r"image 1 must have shape \(H, W, 3\)"):
        ImageStats.from_images([base_frame, base_frame[..., :2]])
    for kw, msg in [
        ({"max_dark_fraction": 0.0}, r"max_dark_fraction must be in \(0, 1\]"),
        ({"thumb_size": (4, 4)}, "thumb_size must be at least 8x8"),
        ({"template_size": (100, 30)}, "template_size .* must not exceed thumb_size"),
        ({"saturated_level": 10.0}, "saturated_level .* must be above dark_level"),
        ({"unfamiliar_factor": 0.5}, "unfamiliar_factor must be in"),
        ({"min_texture": float("nan")}, "ImageCheckConfig.min_texture: expected a finite float, got nan"),
        ({"brightness_margin": True}, "ImageCheckConfig.brightness_margin: expected a finite float, got True"),
    ]:
        with pytest.raises(ValueError, match=msg):
            ImageCheckConfig(**kw)
    with pytest.raises(ValueError, match="stats must be ImageStats"):
        ImageChecker(stats.to_dict())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="LiveConfig.image_check: expected true or false, got 'yes'"):
        LiveConfig(image_check="yes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="image_checker was given but LiveConfig.image_check is False"):
        VisualWrenchSensor(_Camera(black=range(0)), _MeanBackend(), image_checker=checker,
                           config=LiveConfig(image_check=False))
    assert set(REASONS) == {IMAGE_DARK, IMAGE_OVEREXPOSED, IMAGE_COVERED, IMAGE_UNFAMILIAR}
