"""The wiping controller: :func:`wipe` wipes a surface below the gripper with the paper's law,
and :class:`~controllers.wiping_result.WipingResult` says how it went.

:func:`wipe` runs the law (:func:`~controllers.wiping_law.wiping_step`) on a
:class:`~robot_io.StretchDriver`, in these parts, one module each:

- :mod:`~controllers.wiping_cycle`: the tared base-frame source, the tick, reading under the
  :class:`~controllers.safety.SafetyMonitor`, the trace;
- :mod:`~controllers.wiping_approach`: straight down until contact (a
  :func:`~controllers.guarded.guarded_move` judged on the low-passed force), confirmed at rest;
- :mod:`~controllers.wiping_force`: the filtered force, the normal, the delay-scaled gains and
  the integral term around the law;
- :mod:`~controllers.wiping_motion`: the law's step as ``base_x``, ``lift`` and ``arm`` motion
  through the grasp centre's Jacobian (the wrist is held), above the minimum height and off the
  joints' limits;
- :mod:`~controllers.wiping_passes`: one law step per new estimate, with the paper's reversals
  (minimum height, no contact for 3 s) and a few more (end of the limb, pass length, stall,
  joint limit);
- here: the order of the parts, the retract, the back-off after a failure and the result.

Driver time only. Its settings are :class:`~controllers.wiping_config.WipingConfig`; what the
paper's law needed to work on the simulated forearm (an integral term against the friction
tilt, a reversal at the end of a limb), measured, is in ``docs/controllers.md``. The law, the
config and the Cartesian map can be imported from here too, beside the controller that uses
them.
"""

from __future__ import annotations

import math

import numpy as np

from robot_io import StretchDriver, WrenchSource

from .cartesian import CARTESIAN_JOINTS, cartesian_to_joints
from .frames import GravityCompensation
from .retreat import back_off, halt
from .runtime import ControlAbort
from .safety import BACKOFF_REASONS, SafetyMonitor, SafetyTrip, exception_reason
from .vectors import check_vector
from .wiping_approach import Approach
from .wiping_config import LimbWipingConfig, WipingConfig
from .wiping_cycle import WipeCycle
from .wiping_force import ForceLoop
from .wiping_law import WipingStep, wiping_step
from .wiping_passes import Passes
from .wiping_result import RETRACT, WipeEnd, WipingResult

__all__ = [
    "LimbWipingConfig",
    "WipeEnd",
    "WipingConfig",
    "WipingResult",
    "WipingStep",
    "cartesian_to_joints",
    "wipe",
    "wiping_step",
]

#: Joints the controller moves (the wrist and base rotation are held).
MOVED_JOINTS: tuple[str, ...] = CARTESIAN_JOINTS


class _Wipe:
    """One run of :func:`wipe`: its parts, and what it did so far for the result."""

    def __init__(self, robot: StretchDriver, direction: np.ndarray, cfg: WipingConfig, monitor: SafetyMonitor) -> None:
        self.robot = robot
        self.cfg = cfg
        self.cycle = WipeCycle(robot, cfg, monitor)
        self.force = ForceLoop(cfg, monitor)
        self.approach = Approach(self.cycle, self.force)
        self.passes = Passes(self.cycle, self.force, direction)
        self.backoff_detail = ""

    def retract(self) -> None:
        """Lift the cloth by ``retract`` (m) and wait until the lift stops, tracing the cycles."""
        cfg, robot, cycle = self.cfg, self.robot, self.cycle
        if cfg.retract <= 0:
            return
        status = robot.get_status()
        spec = robot.spec("lift")
        target = min(status.position("lift") + cfg.retract, spec.upper)
        speed = min(max(2 * cfg.approach_speed, 0.01), spec.max_speed)
        robot.move_to("lift", target, speed)
        end = robot.now() + cfg.retract / speed + 2.0
        while robot.now() < end:
            cycle.tick()
            est, status, _ = cycle.read()
            cycle.record(RETRACT, est, cycle.grasp_position(status))
            if not status.is_moving():
                break

    def back_off_if_needed(self, reason: str) -> float:
        """After a failure that may have left the cloth pressing, lift it off; the distance (m)."""
        if self.cfg.backoff <= 0 or reason not in BACKOFF_REASONS:
            return 0.0
        res = back_off(self.robot, {"lift": -1.0}, self.cfg.backoff, period=self.cfg.period)
        self.backoff_detail = res.detail
        return res.distance

    def with_backoff(self, detail: str) -> str:
        """``detail`` with the back-off's own note, if any."""
        return f"{detail} (back-off: {self.backoff_detail})" if self.backoff_detail else detail

    def result(self, success: bool, reason: str, detail: str = "", backed_off: float = 0.0) -> WipingResult:
        """The run's result, from what its parts recorded."""
        passes = self.passes
        return WipingResult(
            success=success,
            reason=reason,
            detail=detail,
            duration=self.robot.now() - self.cycle.t0,
            passes_completed=passes.completed,
            contact_fraction=passes.stats.contact_fraction(),
            force_error=passes.stats.force_error(),
            reversals=passes.reversals,
            trace=self.cycle.trace,
            backed_off=backed_off,
            final_position=self._final_position(),
            unconfirmed_touches=self.approach.unconfirmed,
        )

    def _final_position(self) -> list[float] | None:
        try:
            return self.cycle.grasp_position(self.robot.get_status()).tolist()
        except Exception:  # noqa: BLE001 - a failed driver: nothing to report
            return None


def wipe(
    robot: StretchDriver,
    sensor: WrenchSource,
    direction: object,
    config: WipingConfig | None = None,
    *,
    monitor: SafetyMonitor | None = None,
    tare: bool = True,
    gravity: GravityCompensation | None = None,
) -> WipingResult:
    """Wipe a surface below the gripper back and forth along ``direction`` with the paper's law.

    Start with the cloth held a few centimetres above the limb, out of contact.

    1. Tare: a sensor-frame source is wrapped in a :class:`~controllers.frames.CompensatedWrench`
       (base frame, with ``gravity`` compensation, default the URDF's gripper load) and tared
       here, in the air; a ``CompensatedWrench`` given is tared as is; a base-frame source gets
       a base-frame tare (:func:`~controllers.runtime.base_frame_source`; ``gravity`` with a
       base-frame source is refused). ``tare=False`` skips it. No fresh estimate for the tare: ``stale_estimate``.
    2. Approach: a :func:`~controllers.guarded.guarded_move` straight down at ``approach_speed``
       until the low-passed force's pressing measure (:func:`~controllers.wiping_approach.approach_condition`: ``||F||``,
       the upward force with ``approach_vertical``, or the force along ``normal_prior`` with
       ``along_normal``) exceeds ``approach_force`` on ``approach_debounce`` consecutive
       estimates, braking to rest; with ``approach_confirm`` the touch is confirmed at rest
       (else the descent goes on). None within ``approach_travel``: the result has
       ``success=False``, reason ``"no_contact"``.
    3. Wipe: per new estimate, low-passed (``force_filter``), one :func:`~controllers.wiping_law.wiping_step` with the
       integral term; its base-frame displacement becomes ``base_x``, ``lift``, ``arm``
       displacements (:func:`~controllers.cartesian.cartesian_to_joints`), each commanded with ``move_to`` at
       ``|dq| / period`` (at most the joint's max speed; the target is at least the braking
       distance away, so the joint cruises at that speed until the next command). Out of
       contact it searches along the last normal and moves back toward the last contact
       point. The direction reverses at the end of the limb (``edge_angle``), when the grasp
       centre reaches ``min_z``, after ``no_contact_timeout`` s without contact, when the pass
       is ``max_pass_length`` long, when it stalls, or when lift or arm would come within
       ``joint_margin`` of a soft limit. It ends after ``passes`` passes (``"completed"``) or
       ``duration`` s (``"duration"``), then lifts the cloth by ``retract`` and waits until the
       robot is at rest.

    The result says what the controller's own sensing saw; a ground truth (a reference F/T
    sensor, the simulator) scores the run from outside at the trace's times
    (:func:`robot_io.sim.judges.judge_wipe`).

    Every cycle runs ``monitor.check`` (default :class:`SafetyMonitor` ``(robot)``, reset at the
    start); a trip has stopped the robot and becomes the result's reason. Any ``Exception``
    stops the robot and gives reason ``"exception"`` with the error text. Either way ``wipe``
    returns once the robot is at rest (at most 2 s of braking). Uses driver time only.

    Raises:
        ValueError / TypeError: a zero or non-finite ``direction`` or a wrong ``config`` type,
            before anything moves.

    Args:
        robot: the Stretch (real or simulated).
        sensor: a wrench source (``read()`` contract), sensor or base frame.
        direction: the first pass's wiping direction (base frame, any non-zero length; the
            simulated forearm lies along base x at base_theta 0).
        config: settings; default :class:`WipingConfig`.
        monitor: the safety monitor.
        tare: tare the source at the start pose.
        gravity: gravity compensation for a sensor-frame source.
    """
    cfg = config if config is not None else WipingConfig()
    if not isinstance(cfg, WipingConfig):
        raise TypeError(f"config must be a WipingConfig, got {type(cfg).__name__}")
    d = check_vector("direction", direction)
    dn = float(np.linalg.norm(d))
    if dn < 1e-12:
        raise ValueError("direction must be a non-zero vector")
    mon = monitor if monitor is not None else SafetyMonitor(robot)
    mon.config.check_force_setting("WipingConfig.contact_force", cfg.contact_force)
    mon.config.check_force_setting("WipingConfig.approach_force", cfg.approach_force_n)
    mon.reset()
    run = _Wipe(robot, d / dn, cfg, mon)
    try:
        run.cycle.prepare(sensor, tare, gravity)
        contact_z, normal = run.approach.run()
        reason = run.passes.run(contact_z, normal)
        robot.stop()
        run.retract()
        halt(robot)
        return run.result(True, reason)
    except ControlAbort as stop:
        halt(robot)
        backed = run.back_off_if_needed(stop.reason)
        return run.result(False, stop.reason, run.with_backoff(stop.detail), backed)
    except Exception as exc:  # noqa: BLE001 - any failure must stop the robot and be reported
        reason = exception_reason(exc)
        detail = f"{type(exc).__name__}: {exc}"
        failed = halt(robot)
        if failed:
            detail += f" (and stopping failed: {failed})"
        if mon.trip is None:
            mon.trip = SafetyTrip(reason, detail, math.nan)
        backed = run.back_off_if_needed(reason)
        return run.result(False, reason, run.with_backoff(detail), backed)
