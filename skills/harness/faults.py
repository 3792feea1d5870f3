"""Inject sensor and driver faults at a chosen moment, to test that a stack fails safe.

Two small wrappers, each for one side:

- :class:`FaultySource` wraps any wrench source (``read()`` contract) and, from driver time
  ``at`` on, delivers what a failed estimator delivers: a frozen value with new timestamps, a
  "blind" value that no longer follows the force, nothing at all, estimates that arrive late,
  a burst of dropped frames, or estimates marked invalid (as the live sensor marks an image it
  was not trained for).
- :class:`FaultyDriver` wraps a driver and raises :class:`~robot_io.DriverError` from its
  status and motion commands, or engages the run-stop, from ``at`` on.

``benchmarks/bench_faults.py`` runs every fault through every skill on the simulated Stretch;
the tests do the same for single cases. Deterministic: the only random draw (the blind
fault's noise) comes from ``seed``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace
from typing import Callable

import numpy as np

from robot_io.driver import StretchDriver
from robot_io.forwarding import ForwardingDriver
from robot_io.types import DriverError, RobotStatus
from robot_io.util.validation import check_number
from robot_io.wrench import NewEstimates, WrenchEstimate, WrenchSource

#: Faults of :class:`FaultySource`, in the order the fault table prints them.
SOURCE_FAULTS: tuple[str, ...] = (
    "frozen", "blind", "invalid_image", "no_estimate", "stream_lost", "latency_spike", "dropped_burst",
)
#: Faults of :class:`FaultyDriver`.
DRIVER_FAULTS: tuple[str, ...] = ("driver_error", "runstop")


class FaultySource:
    """A wrench source that fails at driver time ``at`` (s).

    Kinds (:data:`SOURCE_FAULTS`):

    - ``"frozen"``: new ``t`` and ``seq`` as the inner source delivers them, but the value
      (``wrench`` and ``raw``) of the last estimate before the fault: a stuck camera, or an
      inference process that re-publishes its last output.
    - ``"blind"``: a free-air value plus fresh white noise of the estimate's own covariance:
      plausible, never frozen, but blind to every force after the fault. The free-air value is
      that of the newest estimate captured at or before ``reference_time`` (e.g. when the
      gripper started its approach, in the same pose), or of the first estimate ever read.
    - ``"invalid_image"``: the camera goes black. With ``camera`` and ``image_check`` given,
      every new estimate is judged by ``image_check`` on the camera's frame (a black frame from
      ``at`` on) and carries its verdict in ``invalid``, as
      :class:`~estimator.deployment.live.VisualWrenchSensor` does; without them, estimates from ``at`` on
      are marked ``invalid=invalid_code`` (default ``"image_dark"``).
    - ``"no_estimate"``: ``read()`` returns None from the start (``at`` is ignored): the
      estimator never delivered.
    - ``"stream_lost"``: ``read()`` returns None from ``at`` on (a crashed estimator).
    - ``"latency_spike"``: for ``duration`` s, each read returns the newest estimate
      captured at least ``delay`` s earlier, with its true capture time and arriving ``delay``
      after it (so its delay shows it; the source does not flag it stale: new ones keep coming).
    - ``"dropped_burst"``: for ``duration`` s, no new estimate: the last one before the
      burst is returned with its growing age.

    Args:
        source: the inner source.
        clock: driver time (s), e.g. ``robot.now``.
        kind: one of :data:`SOURCE_FAULTS`.
        at: when the fault starts (s of driver time).
        duration: how long a latency spike or a burst lasts (s); default 1 s, five times the
            monitor's ``SafetyConfig.stale_timeout`` (0.19 s), so the fault outlasts what the
            monitor must notice rather than slipping between two checks.
        delay: the extra latency of a spike (s); default 0.4 s, past ``SafetyConfig.max_delay``
            (0.3 s), the longest delay the controllers are built for: a spike they must catch.
        seed: seed of the blind fault's noise; fixed by default so a fault trial repeats exactly.
        invalid_code: the code of ``"invalid_image"``; default ``"image_dark"``, what the image
            check says of the black frame this fault shows.
        reference_time: driver time (s) of the blind fault's free-air value (None: the first
            estimate ever read).
        camera: returns the newest camera image (BGR uint8), e.g. ``lambda: robot.get_frame().image``.
        image_check: judges an image: None when usable, else a reason code
            (``estimator.model.image_check.ImageChecker(...).check``).
    """

    def __init__(
        self,
        source: WrenchSource,
        clock: Callable[[], float],
        kind: str,
        at: float,
        *,
        duration: float = 1.0,
        delay: float = 0.4,
        seed: int = 0,
        invalid_code: str = "image_dark",
        reference_time: float | None = None,
        camera: Callable[[], np.ndarray] | None = None,
        image_check: Callable[[np.ndarray], str | None] | None = None,
    ) -> None:
        if kind not in SOURCE_FAULTS:
            raise ValueError(f"unknown source fault {kind!r}; expected one of {', '.join(SOURCE_FAULTS)}")
        if not callable(getattr(source, "read", None)):
            raise TypeError(f"source must have a read() method, got {type(source).__name__}")
        self.source = source
        self.clock = clock
        self.kind = kind
        self.at = check_number("at", at)
        self.duration = check_number("duration", duration, positive=True)
        self.delay = check_number("delay", delay, positive=True)
        self.invalid_code = invalid_code
        self.reference_time = None if reference_time is None else check_number("reference_time", reference_time)
        self._reference: WrenchEstimate | None = None
        if (camera is None) != (image_check is None):
            raise ValueError("give camera and image_check together (or neither)")
        self.camera = camera
        self.image_check = image_check
        self._judged_new = NewEstimates()  # the estimates whose camera frame was judged
        self._verdict: str | None = None  # the code of the last judged frame
        self.frames_checked = 0
        self._rng = np.random.default_rng([int(seed), 7])
        self._first: WrenchEstimate | None = None
        self._before: WrenchEstimate | None = None  # the last estimate read before the fault
        self._history: deque[WrenchEstimate] = deque(maxlen=64)
        self._history_new = NewEstimates()
        self._blind_new = NewEstimates()
        self._blind: WrenchEstimate | None = None

    @property
    def active(self) -> bool:
        """Whether the fault is in effect now."""
        now = self.clock()
        if self.kind == "no_estimate":
            return True
        if self.kind in ("latency_spike", "dropped_burst"):
            return self.at <= now < self.at + self.duration
        return now >= self.at

    def read(self) -> WrenchEstimate | None:
        """The inner source's estimate, or what the fault makes of it."""
        if self.kind == "no_estimate":
            self.source.read()  # the inner source keeps running; nothing comes out
            return None
        est = self.source.read()
        if est is not None:
            if self._first is None:
                self._first = est
            if self.reference_time is not None and est.t <= self.reference_time:
                self._reference = est
            if self._history_new.take(est):
                self._history.append(est)
        if self.kind == "invalid_image" and self.image_check is not None:
            return self._judged(est)
        if not self.active:
            if est is not None:
                self._before = est
            return est
        kind = self.kind
        if kind == "stream_lost":
            return None
        if est is None:
            return None
        if kind == "frozen":
            ref = self._before or est
            return replace(est, wrench=ref.wrench, raw=ref.raw if ref.raw is not None else ref.wrench)
        if kind == "blind":
            if self._blind_new.take(est):  # fresh noise per new estimate, the same on a re-read
                ref = self._reference or self._first or est
                std = np.sqrt(np.clip(np.diag(est.covariance), 0.0, None))
                value = ref.wrench + std * self._rng.standard_normal(6)
                self._blind = replace(est, wrench=value, raw=value)
            return replace(self._blind, age=est.age, stale=est.stale)  # type: ignore[arg-type]
        if kind == "invalid_image":
            return replace(est, invalid=self.invalid_code)
        now = self.clock()
        if kind == "latency_spike":
            late = [e for e in self._history if e.t <= now - self.delay]
            old = late[-1] if late else (self._before or est)
            # each delayed estimate reaches the reader ``delay`` after its capture, as new ones
            # keep coming: not stale by its source's own flag, only late
            arrived = max(old.arrived if old.arrived is not None else old.t, old.t + self.delay)
            return replace(old, age=now - old.t, arrived=min(arrived, now), stale=est.stale)
        # dropped_burst: nothing new since the burst began
        old = self._before or est
        return replace(old, age=now - old.t)


    def _judged(self, est: WrenchEstimate | None) -> WrenchEstimate | None:
        """``est`` with the image check's verdict on the camera's frame (black from ``at`` on)."""
        if est is None:
            return None
        if self._judged_new.is_new(est):
            image = self.camera()  # type: ignore[misc]
            if self.active:
                image = np.zeros_like(image)
            self._verdict = self.image_check(image)  # type: ignore[misc]
            self._judged_new.take(est)
            self.frames_checked += 1
        code = self._verdict
        return est if code is None else replace(est, invalid=code)


class FaultyDriver(ForwardingDriver):
    """A driver around ``inner`` that fails at driver time ``at`` (s).

    - ``"driver_error"``: the first ``count`` calls at or after ``at`` of
      :meth:`~robot_io.StretchDriver.get_status`, ``move_to``, ``move_by`` and ``set_velocity``
      raise :class:`~robot_io.DriverError` (1: a glitch on the serial link, such as a failed
      status read; None: every call, a lost link). ``stop()`` always works, as a real
      robot's motors stop when commands stop.
    - ``"runstop"``: the run-stop is engaged at ``at`` (someone pressed the button), during
      whatever wait spans that moment.
    """

    def __init__(self, inner: StretchDriver, kind: str, at: float, count: int | None = 1) -> None:
        if kind not in DRIVER_FAULTS:
            raise ValueError(f"unknown driver fault {kind!r}; expected one of {', '.join(DRIVER_FAULTS)}")
        if count is not None and (isinstance(count, bool) or not isinstance(count, int) or count < 1):
            raise ValueError(f"count must be an int >= 1 or None, got {count!r}")
        super().__init__(inner)
        self.kind = kind
        self.at = check_number("at", at)
        self._left = count
        self._fired = False

    def _fail_now(self) -> None:
        if self.kind == "driver_error" and self.inner.now() >= self.at and (self._left is None or self._left > 0):
            if self._left is not None:
                self._left -= 1
            raise DriverError(f"simulated driver fault at t = {self.at:.3f} s: a command to the robot failed")

    def _get_status(self) -> RobotStatus:
        self._fail_now()
        return super()._get_status()

    def _move_to(self, joint: str, position: float, speed: float, accel: float) -> None:
        self._fail_now()
        super()._move_to(joint, position, speed, accel)

    def _set_velocity(self, joint: str, velocity: float, accel: float) -> None:
        self._fail_now()
        super()._set_velocity(joint, velocity, accel)

    def _sleep(self, seconds: float) -> None:
        now = self.inner.now()
        if self.kind == "runstop" and not self._fired and now + seconds >= self.at:
            super()._sleep(max(0.0, self.at - now))
            self.runstop()
            self._fired = True
            super()._sleep(max(0.0, now + seconds - self.inner.now()))
            return
        super()._sleep(seconds)


def inject_driver_fault(robot: StretchDriver, kind: str, at: float, count: int | None = 1) -> FaultyDriver:
    """``robot`` behind a :class:`FaultyDriver` of ``kind`` at driver time ``at`` (s): run the
    stack on the returned driver."""
    return FaultyDriver(robot, kind, at, count)


__all__ = ["DRIVER_FAULTS", "FaultyDriver", "FaultySource", "SOURCE_FAULTS", "inject_driver_fault"]
