"""Recording sessions in the authors' dataset layout: camera frames, reference F/T readings and the
robot's state with its efforts, one synchronized sample at a time.

No torch here (only :mod:`estimator.data.layout` and :mod:`robot_io`), so it runs on the
robot's computer. The same code records from a real Stretch (the USB camera, the ATI Net F/T,
the stretch_body driver) and from the simulated one (its camera, its reference sensor
:class:`robot_io.sim.ft_sensor.SimForceTorqueSensor`); ``vfts-record`` is its command line.

Before each session the wrist is levelled and the F/T sensor biased, as the authors did (their
``level_robot.py``, then the Net F/T's bias). Each sample is written as it is taken, each file
whole or not at all (:func:`~estimator.data.layout.write_sample`), so a recording killed at
any moment keeps every completed sample readable; ``session.json`` beside the three folders says
how the session was recorded (clock offset, the F/T-minus-frame time offsets, what was skipped,
and with the Net F/T the counts per N and per N·m its labels were scaled with: ``label_scaling``).
"""

from __future__ import annotations

import json
import math
import os
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Protocol

import numpy as np

from robot_io import CameraFrame, RobotStatus, StretchDriver, WrenchEstimate
from robot_io.polling import poll_estimate
from robot_io.specs import robot_effort_constants
from robot_io.util.config import ConfigBase, check_fields
from robot_io.util.validation import check_number

from estimator.data.layout import state_record, write_atomic, write_sample

#: The authors' level pose of the wrist (rad), set before the F/T bias (their ``level_robot.py``).
LEVEL_POSE: dict[str, float] = {"wrist_yaw": 0.0, "wrist_pitch": 0.0, "wrist_roll": 0.0}

#: The splits the authors' recorder accepts (``--stage``).
SPLITS: tuple[str, ...] = ("train", "test", "raw")


class RecordingError(RuntimeError):
    """The recording could not go on (no new frame or reading in time, a failed level or bias)."""


class Camera(Protocol):
    """Anything with ``get_frame() -> CameraFrame`` (a driver, the USB camera)."""

    def get_frame(self) -> CameraFrame:
        """The newest camera image with its capture time."""


class LabelSource(Protocol):
    """The reference F/T sensor: a wrench source (``read()``) that can be biased (``bias()``)."""

    def read(self) -> WrenchEstimate | None:
        """The newest reference wrench (the ``read()`` contract of :class:`robot_io.WrenchSource`), or
        None before the first."""

    def bias(self) -> None:
        """Zero the sensor on its present load (the Net F/T's bias); do it at rest, out of contact."""


@dataclass(frozen=True)
class RecorderConfig(ConfigBase):
    """How a session is recorded.

    Attributes:
        split: ``"train"``, ``"test"`` or ``"raw"``: the top folder under the data root.
        prefix: session name prefix; the session folder is ``<prefix>_<k>``, ``k`` the number of
            sessions of that prefix in the split already (the authors' naming).
        samples: samples per session (int >= 1).
        rate_hz: samples per second at most (> 0); a sample needs a new camera frame, so the
            camera's rate bounds it too (30 Hz on the Stretch's camera).
        max_label_gap_s: a reading captured more than this before or after its frame's capture
            (s) is not paired with it; the sample is skipped and counted (the authors' mean
            offset was a few ms).
        wait_s: longest wait for a new frame or a fresh reading (s); then :class:`RecordingError`.
        level: level the wrist (:data:`LEVEL_POSE`) and bias the F/T sensor before the session.
        level_timeout_s: longest wait for the wrist to reach the level pose (s).
        settle_s: time at rest after levelling, before the bias, and after it, before the first
            reading counts (s).
        stem_style: ``"new"`` (``1663012345_123``) or ``"old"`` (``repr`` of the time).
    """

    split: str = "train"
    prefix: str = "session"
    samples: int = 300
    rate_hz: float = 15.0
    max_label_gap_s: float = 0.05
    wait_s: float = 2.0
    level: bool = True
    level_timeout_s: float = 15.0
    settle_s: float = 0.5
    stem_style: str = "new"

    def __post_init__(self) -> None:
        check_fields(self)
        if self.split not in SPLITS:
            raise ValueError(f"RecorderConfig.split must be one of {', '.join(SPLITS)}, got {self.split!r}")
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", self.prefix):
            raise ValueError(f"RecorderConfig.prefix must be a plain folder name (letters, digits, _ . -), "
                             f"got {self.prefix!r}")
        if self.samples < 1:
            raise ValueError(f"RecorderConfig.samples must be an int >= 1, got {self.samples!r}")
        for name in ("rate_hz", "max_label_gap_s", "wait_s", "level_timeout_s"):
            check_number(f"RecorderConfig.{name}", getattr(self, name), positive=True)
        check_number("RecorderConfig.settle_s", self.settle_s, nonneg=True)
        if self.stem_style not in ("new", "old"):
            raise ValueError(f"RecorderConfig.stem_style must be 'new' or 'old', got {self.stem_style!r}")


@dataclass
class SessionSummary:
    """What a recorded session holds.

    Attributes:
        path: the session folder.
        samples: samples written.
        skipped: samples not written, by reason (``stale_label``, ``invalid_label:<code>``,
            ``label_gap``).
        epoch_offset_s: wall-clock (epoch) time minus the recording clock at the start (s): the
            stems are recording-clock times plus it.
        label_minus_frame_s: mean, std, min and max of the reading's capture time minus its
            frame's (s): the offset between the camera's and the sensor's samples.
        bias: the reading just after the bias (N, N·m), None without levelling.
        complete: False while recording (and in a session a kill left behind).
    """

    path: Path
    samples: int = 0
    skipped: dict[str, int] = field(default_factory=dict)
    epoch_offset_s: float = 0.0
    label_minus_frame_s: dict[str, float] = field(default_factory=dict)
    bias: list[float] | None = None
    complete: bool = False

    def to_dict(self) -> dict[str, object]:
        """A JSON-serializable dict."""
        d = asdict(self)
        d["path"] = str(self.path)
        return d


def next_session_dir(root: str | os.PathLike[str], split: str, prefix: str) -> Path:
    """``root/split/<prefix>_<k>``, ``k`` the number of entries in ``root/split`` whose names
    start with ``prefix`` (the authors' numbering), made unique if that name exists."""
    base = Path(root) / split
    k = sum(1 for p in base.iterdir() if p.name.startswith(prefix)) if base.is_dir() else 0
    while (base / f"{prefix}_{k}").exists():
        k += 1
    return base / f"{prefix}_{k}"


def level_and_bias(robot: StretchDriver, labels: LabelSource, config: RecorderConfig) -> np.ndarray:
    """Stop the robot, level the wrist (:data:`LEVEL_POSE`, slowly), wait until the robot is
    still, let it settle, bias the F/T sensor; the reading ``settle_s`` after the bias (N, N·m). The gripper
    must be out of contact (the operator's job, as with the authors' bias by hand).

    Raises:
        RecordingError: the robot did not come to rest in ``level_timeout_s``, or the sensor
            gives no reading after the bias.
    """
    robot.stop()
    for joint, value in LEVEL_POSE.items():
        spec = robot.spec(joint)
        robot.move_to(joint, value, speed=min(0.3, spec.max_speed))
    if not robot.wait_until_stopped(timeout=config.level_timeout_s):
        robot.stop()
        raise RecordingError(f"the wrist did not reach the level pose within {config.level_timeout_s} s")
    robot.sleep(config.settle_s)
    labels.bias()
    robot.sleep(config.settle_s)  # readings already on their way still carry the old offset
    after = labels.read()
    if after is None:
        raise RecordingError("the F/T sensor gave no reading after its bias")
    return np.asarray(after.wrench, dtype=float)


class SessionRecorder:
    """Records sessions from a robot, a camera and a reference F/T sensor into a data root.

    Args:
        robot: the driver (its status gives the robot state; its ``sleep`` paces the loop).
        camera: gives the frames (BGR uint8, capture time on ``clock``).
        labels: the reference F/T sensor (readings' times on ``clock``).
        root: the data root (sessions go to ``root/<split>/<prefix>_<k>``).
        config: the settings.
        clock: the clock the frames' and readings' capture times are on (s): ``robot.now`` by
            default (the simulated robot's; a real driver's is ``time.monotonic``, as the USB
            camera's and the Net F/T client's).
        wall: the wall clock for the stems (s since the epoch); default ``time.time``.
    """

    def __init__(self, robot: StretchDriver, camera: Camera, labels: LabelSource, root: str | os.PathLike[str],
                 config: RecorderConfig | None = None, *, clock: Callable[[], float] | None = None,
                 wall: Callable[[], float] = time.time) -> None:
        self.robot, self.camera, self.labels = robot, camera, labels
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise ValueError(f"data root {self.root} is a file, not a folder")
        self.config = config or RecorderConfig()
        if not isinstance(self.config, RecorderConfig):
            raise TypeError(f"config must be a RecorderConfig, got {type(self.config).__name__}")
        self.clock = clock or robot.now
        self.wall = wall

    def record_session(self, step: Callable[[RobotStatus, WrenchEstimate | None], None] | None = None,
                       on_sample: Callable[[int], None] | None = None) -> SessionSummary:
        """Record one session of ``config.samples`` samples and return its summary.

        ``step(status, reading)``, if given, is called once per loop before the sample is
        taken (a scripted operator, e.g. :class:`controllers.press_cycle.PressCycle`; None
        while a person drives the robot). ``on_sample(n)`` is called after
        each written sample (progress).

        Raises:
            RecordingError: no new frame or fresh reading within ``wait_s``, or levelling failed.
                Every sample written before stays on disk, and ``session.json`` says
                ``"complete": false``.
        """
        cfg = self.config
        constants = robot_effort_constants(self.robot)  # the units of a robot state's lift and arm N
        out = next_session_dir(self.root, cfg.split, cfg.prefix)
        out.mkdir(parents=True)
        summary = SessionSummary(out, epoch_offset_s=self.wall() - self.clock())
        self._write_summary(summary)
        if cfg.level:
            summary.bias = level_and_bias(self.robot, self.labels, cfg).tolist()
            self._write_summary(summary)
        gaps: list[float] = []
        last_seq: int | None = None
        period = 1.0 / cfg.rate_hz
        next_t = self.clock()
        while summary.samples < cfg.samples:
            status = self.robot.get_status()
            if step is not None:
                step(status, self.labels.read())
            frame = self._new_frame(last_seq)
            last_seq = frame.seq
            label = self._fresh_label(frame)
            reason = self._refusal(label, frame)
            if reason is not None:
                summary.skipped[reason] = summary.skipped.get(reason, 0) + 1
            else:
                assert label is not None
                off = summary.epoch_offset_s
                write_sample(out, frame.t + off, frame.image, label.t + off, label.wrench,
                             state_record(self.robot.get_status(), constants), cfg.stem_style)
                summary.samples += 1
                gaps.append(label.t - frame.t)
                if on_sample is not None:
                    on_sample(summary.samples)
            next_t += period
            wait = next_t - self.clock()
            if wait > 0:
                self.robot.sleep(wait)
            else:
                next_t = self.clock()
        if gaps:
            g = np.asarray(gaps)
            summary.label_minus_frame_s = {"mean": float(g.mean()), "std": float(g.std()),
                                           "min": float(g.min()), "max": float(g.max())}
        summary.complete = True
        self._write_summary(summary)
        return summary

    def _new_frame(self, last_seq: int | None) -> CameraFrame:
        """The camera's next frame (another ``seq`` than the last one), waiting up to ``wait_s``."""
        deadline = self.clock() + self.config.wait_s
        while True:
            frame = self.camera.get_frame()
            if frame.seq != last_seq:
                return frame
            if self.clock() >= deadline:
                raise RecordingError(f"no new camera frame within {self.config.wait_s} s (the last was #{frame.seq})")
            self.robot.sleep(0.005)

    def _fresh_label(self, frame: CameraFrame) -> WrenchEstimate | None:
        """The newest reading, waited for (up to ``wait_s``) until it is not older than the frame
        by more than ``max_label_gap_s``; the last one read (possibly stale) otherwise."""
        earliest = frame.t - self.config.max_label_gap_s
        got = poll_estimate(self.labels.read, now=self.clock, sleep=self.robot.sleep, poll=0.002,
                            deadline=self.clock() + self.config.wait_s,
                            accept=lambda est: not est.stale and est.t >= earliest)
        if got.estimate is None and got.last is None:
            raise RecordingError(f"the F/T sensor gave no reading within {self.config.wait_s} s")
        return got.estimate if got.estimate is not None else got.last

    def _refusal(self, label: WrenchEstimate | None, frame: CameraFrame) -> str | None:
        """Why ``label`` may not label ``frame``, or None."""
        if label is None or label.stale:
            return "stale_label"
        if label.invalid is not None:
            return f"invalid_label:{label.invalid}"
        if not math.isfinite(label.t) or abs(label.t - frame.t) > self.config.max_label_gap_s:
            return "label_gap"
        return None

    def _write_summary(self, summary: SessionSummary) -> None:
        data = {"recorder": asdict(self.config), **summary.to_dict()}
        scaling = getattr(self.labels, "scaling", None)  # the Net F/T's (robot_io.netft.NetFTClient.scaling)
        if scaling is not None:
            data["label_scaling"] = {**asdict(scaling), "counts_per_newton": scaling.counts_per_newton,
                                     "counts_per_newton_metre": scaling.counts_per_newton_metre}
        write_atomic(summary.path / "session.json", json.dumps(data, indent=1).encode("utf-8"))


__all__ = [
    "LEVEL_POSE",
    "SPLITS",
    "Camera",
    "LabelSource",
    "RecorderConfig",
    "RecordingError",
    "SessionRecorder",
    "SessionSummary",
    "level_and_bias",
    "next_session_dir",
]
