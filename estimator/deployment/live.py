"""The live visual wrench sensor: camera -> preprocessing -> VFTS-Net -> filter -> tare.

:class:`VisualWrenchSensor` has the same ``read()`` contract as the simulated sensor, so skills
and controllers take either. It runs synchronously (:meth:`~VisualWrenchSensor.step` once per
frame, from the caller's loop) or on a background thread at camera rate
(:meth:`~VisualWrenchSensor.start` / :meth:`~VisualWrenchSensor.stop`). Each estimate carries the
frame's capture time; :meth:`~VisualWrenchSensor.read` says how old it is and whether it is
stale, so a camera that stops delivering shows up as a stale estimate, never as an old value
passed off as new.

Each new frame is first checked by :class:`~estimator.model.image_check.ImageChecker` (with the
checkpoint's training-image statistics when it has them, else the absolute check alone). A
frame the model was not trained for (black, overexposed, covered lens, camera pointed away)
gives an estimate with ``invalid`` set to the reason code; such an estimate is never fed to the
filter and never used for a tare.
"""

from __future__ import annotations

import math
import os
import queue
import threading
import time
import warnings
from collections import deque
from dataclasses import dataclass, replace
from typing import Callable, Protocol

import numpy as np

from robot_io import CameraFrame, DelayStats, Tare, WrenchEstimate, default_error_std
from robot_io.wrench import WrenchStage
from robot_io.polling import collect_estimates
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

from estimator.deployment.backends import Backend, make_backend
from estimator.model.checkpoint import CheckpointMeta, load_checkpoint
from estimator.deployment.filtering import KalmanConfig, WrenchKalmanFilter
from estimator.model.image_check import ImageChecker, ImageStats
from estimator.model.preprocess import PreprocessConfig, preprocess_array


class FrameSource(Protocol):
    """Anything with ``get_frame() -> CameraFrame`` (a driver, a USB camera)."""

    def get_frame(self) -> CameraFrame:
        """The newest camera image with its capture time."""


@dataclass(frozen=True)
class LiveConfig(ConfigBase):
    """Settings of the live sensor.

    Attributes:
        backend: ``"torch"`` (eager, channels_last) or ``"onnx"`` (ONNX Runtime, needs ``onnx_path``).
        onnx_path: the model written by ``vfts-export`` (for ``backend="onnx"``).
        threads: inference threads (None: the library's default).
        kalman: smooth with :class:`~estimator.deployment.filtering.WrenchKalmanFilter`; its measurement
            covariance is the checkpoint's validation residual covariance when it has one. The
            estimates report that residual covariance, filtered or not (not the filter's
            posterior, which would be overconfident: the network's errors are correlated).
        bandwidth_hz: the Kalman filter's bandwidth (Hz; of the switching model's move mode,
            :class:`~estimator.deployment.filtering.KalmanConfig`).
        stale_after: the newest estimate reads stale once no new one has arrived for this long
            (s since its arrival: the camera stopped, or the network fell behind); a steady
            delay from capture to estimate is not staleness.
        poll_period: how often the background thread looks for a new frame (s).
        residual_cov: 6x6 covariance reported with the estimates (default: the
            checkpoint's validation residual covariance, else the paper-level diagonal).
        image_check: check every frame for images the model was not trained for
            (:mod:`estimator.model.image_check`) and mark their estimates ``invalid``. Leave it on on
            a robot; off only to benchmark the network alone.
        delivery_delay: simulation only (s, >= 0): an estimate becomes readable this long after
            its frame's capture time. A simulated clock stands still while the network runs, so
            without a delay an estimate would reach the controller at the instant its frame was
            taken; :func:`simulated_delay` gives the honest value (the measured inference time
            rounded up to whole camera frames). Leave 0 on a robot, where real time passes.
        max_delay: the longest delay (s) from capture to estimate the skills control
            (``controllers.SafetyConfig.max_delay``, 0.3 s): when the 95th percentile of the
            last ``DELAY_WINDOW`` estimates' delays passes it, the sensor warns once (and again
            after it came back under). :meth:`VisualWrenchSensor.delay_stats` reports it.
        pipelined: on the background thread (:meth:`VisualWrenchSensor.start`), overlap the
            network on one frame with the checks and preprocessing of the next and the filter
            of the last, on a second thread; False (default): one thread does each frame in
            turn. Off by default: on a 2-core host the overlap lost (``bench_live.py``: 0.56x
            and 0.71x the frames per second of one thread in turn, fp32 and int8, with the
            network on one thread instead of two); try it where cores are spare. The
            synchronous :meth:`~VisualWrenchSensor.step` always does one frame in turn.
    """

    backend: str = "torch"
    onnx_path: str | None = None
    threads: int | None = None
    kalman: bool = True
    bandwidth_hz: float = 10.0
    stale_after: float = 0.2
    poll_period: float = 1 / 120
    residual_cov: np.ndarray | None = None
    image_check: bool = True
    delivery_delay: float = 0.0
    max_delay: float = 0.3
    pipelined: bool = False

    def __post_init__(self) -> None:
        check_fields(self)
        if self.backend not in ("torch", "onnx"):
            raise ValueError(f"LiveConfig.backend must be 'torch' or 'onnx', got {self.backend!r}")
        if self.backend == "onnx" and not self.onnx_path:
            raise ValueError("LiveConfig.onnx_path is required with backend 'onnx' (write one with vfts-export)")
        for name in ("bandwidth_hz", "stale_after", "poll_period", "max_delay"):
            check_number(f"LiveConfig.{name}", getattr(self, name), positive=True)
        check_number("LiveConfig.delivery_delay", self.delivery_delay, nonneg=True)


#: How many of the newest estimates' delays the live sensor keeps for its report: 3 s of
#: estimates at the camera rate (90).
DELAY_WINDOW = round(3 * CAMERA_RATE_HZ)


#: The error as a diagonal covariance (N², N·m²), when a checkpoint has none: the simulated
#: sensor's default error squared (the paper's per-axis RMSE, tendon gripper).
PAPER_LEVEL_COV = np.diag(np.square(default_error_std("tendon")))


class VisualWrenchSensor:
    """Estimates the wrench from the eye-in-hand camera (sensor frame, N and N·m).

    Args:
        camera: where frames come from (``robot.get_frame`` on a driver).
        backend: VFTS-Net inference (:class:`~estimator.deployment.backends.TorchBackend` or ``OnnxBackend``).
        meta: the checkpoint's metadata (its preprocessing and residual covariance are used).
        clock: the time base of the frames' capture times (``robot.now`` on a driver).
        filter: optional smoothing (e.g. :class:`~estimator.deployment.filtering.WrenchKalmanFilter`).
        tare: the initial tare (sensor frame); :meth:`tare` takes a new one.
        config: freshness, polling and image-check settings.
        image_checker: the frame check to use (default with ``config.image_check``: one built
            from ``meta.image_stats`` when the checkpoint has them, else the absolute check).
            Must be None when ``config.image_check`` is False.

    A frame the check flags yields an estimate with ``invalid`` set to the reason code (see
    :data:`estimator.model.image_check.REASONS`), its own ``t`` and a new ``seq`` like any other.
    The network still runs on it: ``raw`` is the network's output and ``wrench`` that output
    minus the tare, *unfiltered*, both only for logging (do not act on them). The frame is not
    fed to the filter, so the filter's state stays that of the last good frame, and the next
    good frame continues from there (a long gap restarts it, see ``KalmanConfig.max_gap``).
    :attr:`frames_flagged` counts flagged frames (:attr:`frames_processed` counts all).
    """

    def __init__(
        self,
        camera: FrameSource,
        backend: Backend,
        meta: CheckpointMeta | None = None,
        clock: Callable[[], float] = time.monotonic,
        filter: WrenchStage | None = None,
        tare: Tare | None = None,
        config: LiveConfig = LiveConfig(),
        image_checker: ImageChecker | None = None,
    ) -> None:
        if config.image_check and image_checker is None:
            stats = meta.image_stats if meta is not None else None
            image_checker = ImageChecker(ImageStats.from_dict(stats) if stats is not None else None)
        elif not config.image_check and image_checker is not None:
            raise ValueError("an image_checker was given but LiveConfig.image_check is False")
        self.image_checker = image_checker
        self.camera = camera
        self.backend = backend
        self.preprocess_config = meta.preprocess if meta is not None else PreprocessConfig()
        cov = config.residual_cov
        if cov is None and meta is not None and meta.residual_cov is not None:
            cov = np.asarray(meta.residual_cov, float)
        self._cov = np.asarray(cov if cov is not None else PAPER_LEVEL_COV, float)
        if self._cov.shape != (6, 6):
            raise ValueError(f"residual covariance must be 6x6, got {self._cov.shape}")
        self.clock = clock
        self.filter = filter
        self.tare_state = tare or Tare()
        self.config = config
        self._lock = threading.Lock()
        self._latest: WrenchEstimate | None = None
        self._pending: deque[WrenchEstimate] = deque()  # computed, not yet delivered (delivery_delay)
        self._last_frame_seq: int | None = None
        self._seq = 0
        self._thread: threading.Thread | None = None
        self._stop_event = threading.Event()
        self._fatal: BaseException | None = None  # a model failure: every later estimate is stale
        self._camera_error: BaseException | None = None  # until the camera gives a frame again
        self.frames_processed = 0
        self.frames_flagged = 0
        self._delays: deque[float] = deque(maxlen=DELAY_WINDOW)  # s, capture to estimate
        self._delay_warned = False

    def delay_stats(self) -> DelayStats | None:
        """The delay from capture to estimate (s, the sensor's clock) of the last
        :data:`DELAY_WINDOW` estimates: median, 95th percentile, spread; None before one."""
        with self._lock:
            delays = list(self._delays)
        return DelayStats.from_delays(delays)

    def _note_delay(self, delay: float) -> None:
        """Keep ``delay`` (s); warn once when the window's 95th percentile passes ``max_delay``
        (the skills would refuse to run, or stop on ``late_estimate``)."""
        self._delays.append(delay)
        if len(self._delays) < DELAY_WINDOW // 3:
            return
        p95 = float(np.percentile(self._delays, 95))
        if p95 > self.config.max_delay + 1e-9 and not self._delay_warned:
            self._delay_warned = True
            warnings.warn(f"VFTS live sensor: estimates arrive {1000 * p95:.0f} ms after their frame's capture "
                          f"(95th percentile of {len(self._delays)}), beyond the {1000 * self.config.max_delay:.0f} ms "
                          "the skills control; fewer buffered camera frames, int8 or fewer threads elsewhere "
                          "shorten it (docs/hardware.md)", RuntimeWarning, stacklevel=2)
        elif p95 <= self.config.max_delay + 1e-9:
            self._delay_warned = False

    @classmethod
    def from_checkpoint(
        cls,
        camera: FrameSource,
        checkpoint: str | os.PathLike[str],
        config: LiveConfig = LiveConfig(),
        clock: Callable[[], float] = time.monotonic,
    ) -> "VisualWrenchSensor":
        """A live sensor for a checkpoint, with the backend and filter the config names; the image
        check uses the checkpoint's training-image statistics when it has them."""
        model, meta = load_checkpoint(checkpoint)
        backend = make_backend(config.backend, model=model, onnx_path=config.onnx_path, threads=config.threads)
        filt = None
        if config.kalman:
            filt = WrenchKalmanFilter(KalmanConfig(measurement_cov=meta.residual_cov, bandwidth_hz=config.bandwidth_hz))
        return cls(camera, backend, meta, clock=clock, filter=filt, config=config)

    # ------------------------------------------------------------------ synchronous use
    def step(self) -> WrenchEstimate | None:
        """Process the camera's newest frame if it is new; return the new estimate (or None).

        A frame the image check flags gives an estimate with ``invalid`` set (see the class
        docstring); it is not fed to the filter.
        """
        frame = self._grab()
        if frame is None:
            return None
        job = self._prepare(frame)
        return self._finish(job, self._network(job.input))

    @property
    def error(self) -> BaseException | None:
        """Why the estimates read as stale: a model failure (for good), else the camera's last
        failure while it gives no frame (it clears when the camera gives frames again, e.g.
        :class:`robot_io.usb_camera.UsbCamera` after it reconnects); None while all is well."""
        return self._fatal if self._fatal is not None else self._camera_error

    def _grab(self) -> CameraFrame | None:
        """The camera's newest frame if it is new, else None; a camera failure is kept in
        :attr:`error` (the estimates read as stale) and the next call tries again."""
        try:
            frame = self.camera.get_frame()
        except Exception as exc:  # noqa: BLE001 - the camera may come back (a reconnect)
            with self._lock:
                self._camera_error = exc
            return None
        if self._camera_error is not None:
            with self._lock:
                self._camera_error = None
        if frame.seq == self._last_frame_seq:
            return None
        self._last_frame_seq = frame.seq
        return frame

    def _prepare(self, frame: CameraFrame) -> "_Job":
        """Everything before the network: the image check and, unless the graph does it, the
        preprocessing."""
        invalid = self.image_checker.check(frame.image) if self.image_checker is not None else None
        return _Job(frame, invalid, self._network_input(frame.image))

    def _network_input(self, image: np.ndarray) -> np.ndarray:
        """The network's input for one BGR uint8 frame: the frame as a batch of one for an ONNX
        graph with the preprocessing inside, else the preprocessed (1, 3, crop, crop) tensor."""
        if getattr(self.backend, "takes_frames", False):
            return image[None]
        return preprocess_array(image, self.preprocess_config)

    def _network(self, x: np.ndarray) -> np.ndarray:
        """The network's raw wrench (6,) for a prepared input (a frame batch or a tensor)."""
        if getattr(self.backend, "takes_frames", False):
            return np.asarray(self.backend.run_frames(x), float)[0]
        return np.asarray(self.backend(x)[0], float)

    def _finish(self, job: "_Job", raw: np.ndarray) -> WrenchEstimate:
        """Everything after the network: the finiteness check, the filter, the tare, publishing."""
        frame, invalid = job.frame, job.invalid
        if not np.all(np.isfinite(raw)):
            raise ValueError(f"VFTS-Net returned a non-finite wrench for frame {frame.seq}: {raw.tolist()}")
        est = WrenchEstimate(t=frame.t, wrench=raw, covariance=self._cov, frame="sensor", seq=self._seq + 1, raw=raw,
                             invalid=invalid)
        if self.filter is not None and invalid is None:
            # keeps raw = its input's wrench, the network's output. The covariance stays the
            # network's residual covariance: the filter's posterior assumes independent errors
            # from frame to frame, but VFTS-Net's are correlated over seconds (a bias per scene
            # and pose), which no smoothing removes; the plausibility checks need the real one.
            est = replace(self.filter.update(est), covariance=self._cov)
        delay = self.config.delivery_delay
        # it arrives now, or after the simulated delay; ``arrived - t`` is its delay
        untared = replace(est, arrived=frame.t + delay if delay > 0.0 else max(frame.t, self.clock()))
        est = self.tare_state.apply(untared)
        with self._lock:
            self._note_delay(float(untared.arrived) - frame.t)  # type: ignore[arg-type]
            self._seq += 1
            if delay > 0.0:
                self._pending.append(untared)  # tared when delivered, with the tare of that moment
            else:
                self._latest = est
            self.frames_processed += 1
            if invalid is not None:
                self.frames_flagged += 1
        return est

    def infer(self, image: np.ndarray) -> np.ndarray:
        """The network's raw wrench (6,) (N, N·m, sensor frame) for one BGR uint8 camera frame:
        preprocessing and inference only (no image check, filter, tare or bookkeeping)."""
        return self._network(self._network_input(image))

    def _deliver(self) -> None:
        """Move the estimates whose delivery time has come to :attr:`_latest` (under the lock)."""
        now = self.clock()
        while self._pending and self._pending[0].t + self.config.delivery_delay <= now + 1e-9:
            self._latest = self.tare_state.apply(self._pending.popleft())

    def read(self) -> WrenchEstimate | None:
        """The newest estimate with its age (s) at this moment and whether it is stale.

        Without a background thread, ``read`` first processes the camera's newest frame if it
        is new (synchronous use: a controller's loop drives the sensor). A camera failure is kept
        in :attr:`error` and the estimates read as stale until the camera gives frames again; a
        model failure makes every later estimate stale.
        """
        if self._thread is None and self._fatal is None:
            try:
                self.step()
            except Exception as exc:  # noqa: BLE001 - the failure shows up as stale estimates
                with self._lock:
                    self._fatal = exc
        with self._lock:
            self._deliver()
            est = self._latest
            failed = self._fatal is not None or self._camera_error is not None
        if est is None:
            return None
        now = self.clock()
        since = now - (est.arrived if est.arrived is not None else est.t)
        return replace(est, age=now - est.t, stale=failed or since > self.config.stale_after)

    def tare(self, n: int = 15, timeout: float = 2.0, sleep: Callable[[float], None] | None = None) -> Tare:
        """Zero the estimate like the ATI bias: average ``n`` new estimates and subtract them.

        Call with the gripper at rest and out of contact (the authors levelled the wrist first).
        ``sleep`` waits between frames (a driver's ``sleep`` in simulation; default real time).
        Estimates marked ``invalid`` (flagged frames) are skipped; TimeoutError when fewer than
        ``n`` usable ones arrive within ``timeout`` s (its message counts the flagged frames).
        """
        wait = sleep or time.sleep
        old, self.tare_state = self.tare_state, Tare()
        flagged: dict[str, int] = {}
        last_flagged_seq: list[int | None] = [None]

        def usable(est: WrenchEstimate) -> bool:
            if est.invalid is None:
                return True
            if est.seq != last_flagged_seq[0]:  # the thread's newest estimate may be read twice
                flagged[est.invalid] = flagged.get(est.invalid, 0) + 1
                last_flagged_seq[0] = est.seq
            return False

        read = self.step if self._thread is None else self._fresh_from_thread
        try:
            samples = collect_estimates(read, n, now=self.clock, sleep=wait, poll=self.config.poll_period,
                                        timeout=timeout, accept=usable, what="usable new frames")
        except TimeoutError as exc:
            self.tare_state = old
            why = f" ({sum(flagged.values())} frames flagged: {flagged})" if flagged else ""
            if self.error is not None:
                why += f" (the camera or model failed: {type(self.error).__name__}: {self.error})"
            raise TimeoutError(f"{exc}{why}") from None
        except BaseException:
            self.tare_state = old
            raise
        self.tare_state = Tare.from_estimates(samples)
        return self.tare_state

    def _fresh_from_thread(self) -> WrenchEstimate | None:
        """The thread's newest estimate unless it is stale (the tare's read)."""
        est = self.read()
        return None if est is None or est.stale else est

    # ------------------------------------------------------------------ background thread
    def start(self) -> None:
        """Process frames on background threads until :meth:`stop` (real-time use only).

        With ``config.pipelined`` two threads overlap: one runs the network on a
        frame while the other checks and prepares the next and finishes (filters, tares,
        publishes) the one before, so the sensor keeps up with the network alone as long as
        that other work takes less time than an inference and a core is free for it (give
        the network ``threads`` = cores - 1). Otherwise one thread runs :meth:`step` in turn.
        """
        if self._thread is not None:
            return
        self._stop_event.clear()
        target = self._run_pipelined if self.config.pipelined else self._run
        self._thread = threading.Thread(target=target, name="vfts-live", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the background thread (waits for it)."""
        self._stop_event.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._thread = None

    def _run(self) -> None:
        while not self._stop_event.is_set():
            try:
                if self.step() is None:
                    self._stop_event.wait(self.config.poll_period)
            except Exception as exc:  # noqa: BLE001 - a model failure makes read() stale for good
                with self._lock:
                    self._fatal = exc
                return

    def _run_pipelined(self) -> None:
        jobs: queue.Queue[_Job | None] = queue.Queue()
        done: queue.Queue[tuple[_Job, np.ndarray | BaseException]] = queue.Queue()

        def network() -> None:
            while (job := jobs.get()) is not None:
                try:
                    done.put((job, self._network(job.input)))
                except BaseException as exc:  # noqa: BLE001 - handed to the other thread
                    done.put((job, exc))
                    return

        worker = threading.Thread(target=network, name="vfts-network", daemon=True)
        worker.start()
        running: _Job | None = None  # on the network now
        ready: _Job | None = None  # checked and prepared, next in line
        try:
            while not self._stop_event.is_set():
                if ready is None:
                    frame = self._grab()
                    ready = self._prepare(frame) if frame is not None else None
                if running is None:
                    if ready is None:
                        self._stop_event.wait(self.config.poll_period)
                        continue
                    running, ready = ready, None
                    jobs.put(running)
                    continue
                try:  # wait for the network, looking up now and then for stop() or a new frame
                    job, raw = done.get(timeout=self.config.poll_period if ready is None else 0.5)
                except queue.Empty:
                    continue
                running = None
                if isinstance(raw, BaseException):
                    raise raw
                if ready is not None:  # keep the network busy before finishing its last result
                    running, ready = ready, None
                    jobs.put(running)
                self._finish(job, raw)
        except Exception as exc:  # noqa: BLE001 - a camera or model failure makes read() stale
            if running is not None:  # the camera failed: the frame on the network is still good
                try:
                    job, raw = done.get(timeout=2.0)
                    if not isinstance(raw, BaseException):
                        self._finish(job, raw)
                except Exception:  # noqa: BLE001 - the first failure is the one to report
                    pass
            with self._lock:
                self._fatal = exc
        finally:
            jobs.put(None)
            worker.join(timeout=2.0)

    def __enter__(self) -> "VisualWrenchSensor":
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


@dataclass(frozen=True)
class _Job:
    """A frame on its way through the sensor: its image check's verdict and the network input."""

    frame: CameraFrame
    invalid: str | None
    input: np.ndarray


def inference_seconds(sensor: VisualWrenchSensor, image: np.ndarray, runs: int = 7) -> float:
    """The median wall time (s) of one frame through ``sensor``'s preprocessing and network on
    this machine, after two warm-up runs (the filter and the tare are not touched)."""
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be an int >= 1, got {runs!r}")
    times = []
    for k in range(runs + 2):
        started = time.perf_counter()
        sensor.infer(image)
        if k >= 2:
            times.append(time.perf_counter() - started)
    return float(np.median(times))


def simulated_delay(seconds: float, camera_hz: float = CAMERA_RATE_HZ) -> int:
    """Frames of latency for an inference time (s): rounded up to whole camera frames (at
    ``camera_hz``, Hz), at least one (a frame's estimate cannot be used before the next frame arrives)."""
    check_number("seconds", seconds, nonneg=True)
    check_number("camera_hz", camera_hz, positive=True)
    return max(1, math.ceil(seconds * camera_hz - 1e-9))
