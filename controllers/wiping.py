"""The wiping controller: :func:`wipe` wipes a surface below the gripper with the paper's law,
and :class:`WipingResult` says how it went.

:func:`wipe` runs the law (:func:`~controllers.wiping_law.wiping_step`) on a
:class:`~robot_io.StretchDriver`: tare in the air, approach straight down until contact (a
:func:`~controllers.guarded.guarded_move` judged on the low-passed force), then
one law step per new estimate, converted to ``base_x``, ``lift`` and ``arm`` motion through
the grasp centre's Jacobian (:func:`~controllers.cartesian.cartesian_to_joints`; the wrist is
held), with the paper's reversals (minimum height, no contact for 3 s) and a few more (end of
the limb, pass length, stall, joint limit), under a :class:`~controllers.safety.SafetyMonitor`.
Driver time only. Its settings are :class:`~controllers.wiping_config.WipingConfig`; what the
paper's law needed to work on the simulated forearm (an integral term against the friction
tilt, a reversal at the end of a limb), measured, is in ``docs/controllers.md``.

The law, the config and the Cartesian map are re-exported here (their old home).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from robot_io import RobotStatus, StretchDriver, Tare, WrenchEstimate, WrenchSource
from robot_io.util import numeric
from robot_io.util.reasons import Reason

from .cartesian import CARTESIAN_JOINTS, cartesian_to_joints
from .frames import CompensatedWrench, GravityCompensation, collect_fresh
from .delay import delay_gain_scale
from .guarded import DEFAULT_SENSOR_LATENCY, guarded_move
from .guarded_result import MoveEnd
from .low_pass import LowPass
from .reversal import ReversalPolicy
from .retreat import back_off, halt
from .runtime import ControlAbort, base_frame_source, collect_at_rest, run_tare, tare_timeout, wait_for_estimate, wait_until_still
from .safety import BACKOFF_REASONS, SafetyMonitor, SafetyTrip, StopReason, exception_reason
from .stop_condition import StopCondition
from .vectors import check_vector, unit
from .wiping_config import LIMB_SETTINGS, WipingConfig
from .wiping_law import TAPER_ANGLE, WipingStep, _wiping_step, wiping_step

__all__ = [
    "LIMB_SETTINGS",
    "WipingConfig",
    "WipingResult",
    "WipingStep",
    "cartesian_to_joints",
    "wipe",
    "WipeEnd",
    "wiping_step",
]

#: Joints the controller moves (the wrist and base rotation are held).
MOVED_JOINTS: tuple[str, ...] = CARTESIAN_JOINTS


class WipeEnd(Reason):
    """How a wipe ended when the safety monitor did not stop it (its reasons are
    :class:`~controllers.safety.StopReason`). A ``str`` enum: each member equals its value."""

    #: ``passes`` passes were wiped.
    COMPLETED = "completed"
    #: ``duration`` passed first.
    DURATION = "duration"
    #: The approach found no contact within its travel (nothing touched).
    NO_CONTACT = "no_contact"


COMPLETED, DURATION, NO_CONTACT = WipeEnd.COMPLETED, WipeEnd.DURATION, WipeEnd.NO_CONTACT

#: Time (s) skipped after the approach stops before its confirmation averages: the error that
#: tripped it is correlated over ~0.2 s (the simulated VFTS error's AR time constant).
APPROACH_SETTLE = 0.2

#: Phases in the trace.
APPROACH, WIPE, REVERSE, RETRACT = "approach", "wipe", "reverse", "retract"



# --------------------------------------------------------------------------------------- result
@dataclass
class WipingResult:
    """What :func:`wipe` did.

    Attributes:
        success: the run made contact and ended normally: ``passes`` passes done or
            ``duration`` reached. This is the controller's own view: it cannot tell a false
            contact (noise above the approach threshold) from a real one; the contact and
            force figures below, and with a ``truth`` the true ones, tell how well it wiped.
        reason: ``"completed"``, ``"duration"``, ``"no_contact"`` (the approach found nothing;
            :class:`WipeEnd`),
            or the safety monitor's reason (``"force_limit"``, ``"stale_estimate"``,
            ``"joint_limit"``, ``"runstop"``, ...) or ``"exception"``.
        detail: human-readable detail (the trip's or the exception's text).
        duration: driver time from the call to the end (s).
        passes_completed: passes ended by a reversal (the last one by reaching ``passes``).
        contact_fraction: per pass started (the last may be partial), the fraction of its
            control cycles with a new estimate whose force magnitude, as the controller saw it
            (filtered), is >= 0.5 k_F: "in contact".
        force_error: mean ``| ||F|| - k_F |`` (N) over wipe-phase cycles in contact, from the
            controller's (filtered) estimate; None if there were none.
        true_force_error: the same from the ``truth`` given to :func:`wipe` (the gripper's
            weight excluded), over the cycles in true contact (true ``||F||`` >= 0.5 k_F);
            None without a ``truth`` or when there were none.
        true_contact_fraction: per pass, the fraction of cycles in true contact (with a
            ``truth`` only, else None).
        backed_off: how far the cloth was lifted off after a failure (m; see
            ``WipingConfig.backoff``), 0 when none was needed.
        final_position: the grasp centre at the end (base frame, m), where the run left it.
        unconfirmed_touches: approach stops that the mean at rest did not confirm
            (``approach_confirm``): runs of noise the descent went on through.
        reversals: ``{"t", "reason"}`` per reversal; reasons ``"edge"``, ``"min_z"``,
            ``"contact_lost"``, ``"pass_length"``, ``"stalled"``, ``"joint_margin"``
            (:class:`~controllers.reversal.Reversal`).
        trace: per control cycle: ``t`` (s since the call), ``phase`` (``"approach"``,
            ``"wipe"``, ``"reverse"`` on the cycle a pass reverses, ``"retract"``), ``wrench``
            (the estimate, base frame, or None), ``position`` (grasp centre, base frame, m),
            ``odom_position`` (grasp centre, odometry frame, m: the base moves), ``direction``
            (unit wiping direction, base frame), and with a ``truth`` ``true_wrench`` (true
            contact wrench, base frame).
    """

    success: bool
    reason: str
    detail: str = ""
    duration: float = 0.0
    passes_completed: int = 0
    contact_fraction: list[float] = field(default_factory=list)
    force_error: float | None = None
    true_force_error: float | None = None
    true_contact_fraction: list[float] | None = None
    reversals: list[dict[str, object]] = field(default_factory=list)
    trace: list[dict[str, object]] = field(default_factory=list)
    backed_off: float = 0.0
    final_position: list[float] | None = None
    unconfirmed_touches: int = 0

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return {
            "backed_off": self.backed_off,
            "unconfirmed_touches": self.unconfirmed_touches,
            "final_position": None if self.final_position is None else list(self.final_position),
            "success": self.success,
            "reason": self.reason,
            "detail": self.detail,
            "duration": self.duration,
            "passes_completed": self.passes_completed,
            "contact_fraction": list(self.contact_fraction),
            "force_error": self.force_error,
            "true_force_error": self.true_force_error,
            "true_contact_fraction": None if self.true_contact_fraction is None else list(self.true_contact_fraction),
            "reversals": [dict(r) for r in self.reversals],
            "trace": [dict(c) for c in self.trace],
        }


class _BaseTared:
    """A base-frame source with a base-frame tare applied."""

    def __init__(self, source: WrenchSource, tare: Tare) -> None:
        self.source = source
        self.tare_state = tare

    def read(self) -> WrenchEstimate | None:
        """The source's newest estimate less the tare; None before the first."""
        est = self.source.read()
        return None if est is None else self.tare_state.apply(est)



def approach_condition(cfg: WipingConfig) -> StopCondition:
    """The approach's stop condition: the force along the expected normal (``along_normal``
    with a ``normal_prior``), the upward force (``approach_vertical``), else ``||F||``, over
    ``approach_force`` (N) on ``approach_debounce`` consecutive new estimates."""
    n, debounce = cfg.approach_force_n, cfg.approach_debounce
    if cfg.along_normal and cfg.normal_prior is not None:
        return StopCondition(force_direction=cfg.normal_prior, force_threshold=n, debounce=debounce)
    if cfg.approach_vertical:
        return StopCondition(force_axis="z", force_threshold=n, debounce=debounce)
    return StopCondition(magnitude_threshold=n, debounce=debounce)


# --------------------------------------------------------------------------------------- controller
class _Wiper:
    def __init__(self, robot: StretchDriver, direction: np.ndarray, cfg: WipingConfig, monitor: SafetyMonitor,
                 truth: Callable[[], np.ndarray] | None = None) -> None:
        self.robot = robot
        self.cfg = cfg
        self.monitor = monitor
        self.direction = direction
        self.t0 = robot.now()
        self.trace: list[dict[str, object]] = []
        self.unconfirmed = 0  # approach trips not confirmed at rest
        self.truth = truth
        self.simulated = truth is not None  # a ground truth to score against
        self.last_seq: int | None = None
        self.f_lp = LowPass(cfg.force_filter)
        self._gain_scale: float | None = None  # set once the tare has measured the delay
        self.n_lp = LowPass(cfg.normal_filter) if cfg.normal_filter is not None else None
        self.approach_stop = approach_condition(cfg)
        self.next_tick = self.t0
        self.source: Any = None
        self._sensor: WrenchSource | None = None
        self.backoff_detail = ""
        # per-pass statistics
        self.pass_cycles: list[int] = [0]
        self.pass_contact: list[int] = [0]
        self.pass_true_contact: list[int] = [0]
        self.errors: list[float] = []
        self.true_errors: list[float] = []
        self.reversals: list[dict[str, object]] = []
        self.passes_completed = 0
        self.law_numbers: tuple | None = None  # the config's numbers for the law, once checked (law)

    # -------------------------------------------------------------- helpers
    def tick(self) -> None:
        """Sleep until the next control cycle (driver time)."""
        self.next_tick += self.cfg.period
        wait = self.next_tick - self.robot.now()
        if wait > 0:
            self.robot.sleep(wait)
        else:  # fell behind: do not try to catch up
            self.next_tick = self.robot.now()

    def read(self) -> tuple[WrenchEstimate | None, RobotStatus, bool]:
        """Read the source and the status, run the monitor; return (estimate, status, is_new)."""
        est = self.source.read()
        status = self.robot.get_status()
        trip = self.monitor.check(est, status)
        if trip is not None:
            raise ControlAbort(trip.reason, trip.detail)
        if est is not None and est.frame != "base":
            raise ValueError(f"the wrench source must give base-frame estimates, got frame {est.frame!r}")
        is_new = est is not None and est.seq != self.last_seq
        if est is not None:
            self.last_seq = est.seq
        return est, status, is_new

    def grasp_position(self, status: RobotStatus, relative_to: str = "base") -> np.ndarray:
        return self.robot.kinematics.fk(status, "grasp_center", relative_to).translation

    def true_force(self, status: RobotStatus) -> np.ndarray | None:
        if not self.simulated:
            return None
        r = self.robot.kinematics.sensor_to_base(status)
        w = np.asarray(self.truth(), dtype=float)  # type: ignore[misc]
        return np.concatenate([r @ w[:3], r @ w[3:]])

    def record(
        self, phase: str, est: WrenchEstimate | None, status: RobotStatus, position: np.ndarray
    ) -> np.ndarray | None:
        true_w = self.true_force(status)
        entry: dict[str, object] = {
            "t": self.robot.now() - self.t0,
            "phase": phase,
            "wrench": None if est is None else est.wrench.tolist(),
            "position": position.tolist(),
            "odom_position": self.grasp_position(status, "odom").tolist(),
            "direction": self.direction.tolist(),
        }
        if true_w is not None:
            entry["true_wrench"] = true_w.tolist()
        self.trace.append(entry)
        return true_w

    def command(self, status: RobotStatus, dq: Mapping[str, float], period: float) -> None:
        """Command each joint to move by ``dq`` over one ``period``.

        The speed is ``|dq| / period`` (at most the joint's max speed). The target is ``dq``
        away, or the braking distance at that speed (``v² / 2a``, default acceleration) when
        that is farther, so that a joint re-commanded every period cruises at the speed
        instead of braking toward a target it never reaches: every joint then makes its own
        share of the Cartesian step and the gripper moves in the direction the law asks.
        """
        for joint, delta in dq.items():
            spec = self.robot.spec(joint)
            current = status.position(joint)
            speed = min(max(abs(delta) / period, 1e-3), spec.max_speed)
            if abs(delta) < 1e-7:
                target = current
            else:
                reach = max(abs(delta), speed * speed / (2.0 * spec.default_accel))
                target = current + math.copysign(reach, delta)
            target = min(max(target, spec.lower), spec.upper)
            self.robot.move_to(joint, target, speed)

    # -------------------------------------------------------------- phases
    def prepare(self, sensor: WrenchSource, tare: bool, gravity: GravityCompensation | None) -> None:
        """Move the wrist (``wrist``), wait at rest, make the base-frame source
        (:func:`~controllers.runtime.base_frame_source`, the URDF's gripper load by default) and
        tare it: a base-frame source that is not a ``CompensatedWrench`` gets a base-frame tare."""
        cfg, robot = self.cfg, self.robot
        self._sensor = sensor
        if cfg.wrist:
            for joint, value in cfg.wrist.items():
                robot.move_to(joint, value)
        self.wait_still(sensor, 10.0)  # the tare needs the robot at rest
        frame = None if isinstance(sensor, CompensatedWrench) else self.wait_first(sensor).frame
        src = base_frame_source(sensor, robot, frame, gravity, default_gravity=True)
        if tare and isinstance(src, CompensatedWrench):
            self.tare(lambda n: src.tare(n, timeout=tare_timeout(n, cfg.period)))
        elif tare:
            base = _BaseTared(sensor, Tare())

            def base_tare(n: int) -> Tare:
                base.tare_state = Tare.from_estimates(collect_fresh(sensor, robot, n, tare_timeout(n, cfg.period)))
                return base.tare_state

            self.tare(base_tare)
            src = base
        self.source = src

    def wait_still(self, sensor: WrenchSource, timeout: float) -> None:
        """Wait until the robot is at rest (before the tare), under the monitor (raw estimates)."""

        def check() -> None:
            trip = self.monitor.check(sensor.read())
            if trip is not None:
                raise ControlAbort(trip.reason, trip.detail)

        if not wait_until_still(self.robot, timeout, self.cfg.period, each=check):
            raise ControlAbort(StopReason.EXCEPTION, f"the robot did not come to rest within {timeout} s")

    def wait_first(self, sensor: WrenchSource) -> WrenchEstimate:
        """The source's first estimate, waited for at rest up to the monitor's
        ``first_estimate_wait`` (s: the longest delay allowed and the longest gap)."""
        got = wait_for_estimate(self.robot, sensor.read, poll=self.cfg.period / 4,
                                timeout=self.monitor.first_estimate_wait)
        if got.estimate is None:
            raise ControlAbort(StopReason.NO_ESTIMATE, "no estimate arrived before the start")
        return got.estimate

    def tare(self, fn: Callable[[int], object]) -> None:
        """Run the tare ``fn(tare_samples)`` (:func:`~controllers.runtime.run_tare`, which also
        takes the delay it measured as the monitor's reference), then restart the monitor's
        clock and the control ticks."""
        run_tare(self.robot, self.monitor, lambda: fn(self.cfg.tare_samples), self._sensor, "tare: ")
        self.monitor.reset()
        self.next_tick = self.robot.now()

    def approach(self) -> tuple[float, np.ndarray]:
        """Move straight down until contact; return the contact height (m, base z of the grasp
        centre at the trip) and the normal (the filtered force's direction at the trip).

        The descent is a :func:`~controllers.guarded.guarded_move` along base -z at
        ``approach_speed`` under this wipe's monitor, its stop condition
        (:func:`approach_condition`) judged on the low-passed force, whose state the wipe
        carries on. With ``approach_confirm``, a trip is confirmed at rest: the mean pressing
        force over that time must reach ``min_force``, else the descent goes on (a run of
        noise, not a touch) with the travel and time it has left."""
        cfg, robot = self.cfg, self.robot
        start_z = float(self.grasp_position(robot.get_status())[2])
        deadline = robot.now() + 1.5 * cfg.approach_travel / cfg.approach_speed + 1.0
        while True:
            seg_z = float(self.grasp_position(robot.get_status())[2])
            travelled = start_z - seg_z
            left, time_left = cfg.approach_travel - travelled, deadline - robot.now()
            if left <= 1e-4 or time_left <= 0:
                raise ControlAbort(NO_CONTACT, f"no contact above {cfg.approach_force_n} N within "
                                               f"{travelled:.3f} m of descent")
            res = guarded_move(robot, self.source, direction=(0.0, 0.0, -1.0), speed=cfg.approach_speed,
                               stop=self.approach_stop, max_travel=left, timeout=time_left, monitor=self.monitor,
                               period=cfg.period, backoff=None, force_filter=self.filter, reset_monitor=False,
                               on_cycle=lambda status, est: self.record(APPROACH, est, status,
                                                                       self.grasp_position(status)))
            self.next_tick = robot.now()
            if not res.contact:
                self.approach_failed(res.stop_reason, res.error, start_z)
            trip_f = np.asarray(res.trip_force, dtype=float)
            if cfg.approach_confirm <= 0 or self.confirm_contact():
                return seg_z - float(res.travel_at_trip or 0.0), trip_f / float(np.linalg.norm(trip_f))
            self.unconfirmed += 1
            deadline += cfg.approach_confirm + 0.5

    def approach_failed(self, reason: str, error: str | None, start_z: float) -> None:
        """End the wipe for an approach that stopped without a contact (raises ControlAbort)."""
        if reason in (MoveEnd.MAX_TRAVEL, MoveEnd.TIMEOUT, MoveEnd.TRAVEL_END):
            travelled = start_z - float(self.grasp_position(self.robot.get_status())[2])
            raise ControlAbort(NO_CONTACT, f"no contact above {self.cfg.approach_force_n} N within "
                                           f"{travelled:.3f} m of descent ({reason})")
        trip = self.monitor.trip
        detail = error if error is not None else (trip.detail if trip is not None else "")
        if trip is None:
            self.monitor.trip = SafetyTrip(reason, detail, math.nan)
        raise ControlAbort(reason, detail)

    def pressing(self, f: np.ndarray) -> float:
        """How hard the cloth presses in the approach (N): the approach's stop measure
        (:meth:`StopCondition.force_measure`)."""
        return self.approach_stop.force_measure(f)

    def confirm_contact(self) -> bool:
        """At rest for ``approach_confirm`` s: does the mean pressing force of the new raw
        estimates reach ``min_force``? Frames right after the stop are skipped (the error that
        tripped the approach is correlated over ~0.2 s)."""
        cfg = self.cfg

        def cycle() -> tuple[WrenchEstimate | None, bool]:
            self.tick()
            est, status, is_new = self.read()
            self.record(APPROACH, est, status, self.grasp_position(status))
            if is_new and est is not None:
                self.filter(est)  # the filter sees every new estimate, the settle's too
            return est, is_new

        values = collect_at_rest(self.robot, APPROACH_SETTLE, cfg.approach_confirm, cycle,
                                 lambda est: self.pressing(est.force))
        return bool(values) and float(np.mean(values)) >= cfg.min_force_n

    def filter(self, est: WrenchEstimate) -> np.ndarray:
        """First-order low-pass of the estimated force (base frame), time constant
        ``force_filter``; steps the normal's slower filter (``normal_filter``) too."""
        if self.n_lp is not None:
            self.n_lp(est)
        return self.f_lp(est)

    def normal(self) -> np.ndarray | None:
        """The surface normal the law steps along: None (the filtered force's own direction, the
        paper's law), or the more slowly filtered force (``normal_filter``), without its part
        along the wiping direction when ``normal_across_path`` (the surface is parallel to the
        path: what F shows along it is friction and noise)."""
        cfg = self.cfg
        if cfg.normal_filter is None and not cfg.normal_across_path:
            return None
        n = (self.n_lp.state if self.n_lp is not None else self.f_lp.state)
        if n is None:
            return None
        n = n.copy()
        if cfg.normal_prior is not None:
            n = n + cfg.prior_weight * np.asarray(cfg.normal_prior)
        if cfg.normal_across_path:
            n = n - float(n @ self.direction) * self.direction
        return n if numeric.norm(n) > 1e-6 else None

    def gain_scale(self) -> float:
        """The factor on the law's gains for the delay the tare measured (95th percentile;
        ``delay_scaled_gain``): :func:`~controllers.delay.delay_gain_scale` against the delay
        the gains were tuned at, the force low-pass's time constant as the filter's lag."""
        if self._gain_scale is None:
            measured = self.monitor.delay
            self._gain_scale = 1.0
            if self.cfg.delay_scaled_gain and measured is not None:
                self._gain_scale = delay_gain_scale(measured.p95, float(self.cfg.force_filter), float(self.cfg.period),
                                                    DEFAULT_SENSOR_LATENCY)
        return self._gain_scale

    def law(self, force: np.ndarray, last_normal: np.ndarray, integral: float) -> WipingStep:
        """:func:`wiping_step` on the filtered force (finite: the monitor passed its estimate),
        with the config's numbers checked on the first call only."""
        cfg = self.cfg
        if self.law_numbers is None:
            # wiping_step's checks of the config's numbers (it checks them on every call)
            probe = np.array([0.0, 0.0, 1.0])
            wiping_step(probe, cfg.contact_force, probe, gain=cfg.gain, step=cfg.step, min_force=cfg.min_force_n,
                        max_normal_step=cfg.max_normal_step, search_step=cfg.search_step, max_force=cfg.max_force_n)
            cap = float(cfg.max_normal_step)
            self.law_numbers = (float(cfg.contact_force), float(cfg.gain) * self.gain_scale(), float(cfg.step),
                                float(cfg.min_force_n), cap,
                                cap if cfg.search_step is None else float(cfg.search_step),
                                None if cfg.max_force_n is None else float(cfg.max_force_n))
        k, g, s, fmin, cap, search, cap_f = self.law_numbers
        normal = self.normal()
        return _wiping_step(
            force, k, unit("direction", self.direction), g, s, fmin, cap, search, float(integral), TAPER_ANGLE,
            None if last_normal is None else unit("last_normal", last_normal),
            None if normal is None else unit("normal", normal), cfg.along_normal, cap_f,
        )

    def joint_step(self, status: RobotStatus, pos: np.ndarray, dx: np.ndarray, min_z: float) -> dict[str, float]:
        """Joint displacements for ``dx``, never commanding the grasp centre below ``min_z``."""
        dx = dx.copy()
        if pos[2] + dx[2] < min_z:  # going up is always allowed
            dx[2] = max(dx[2], min(min_z - pos[2], 0.0) if pos[2] >= min_z else 0.0)
        return cartesian_to_joints(self.robot, status, dx)

    def displacement(self, step: WipingStep, odom: np.ndarray, last_contact_p: np.ndarray) -> np.ndarray:
        """The law's step, or, out of contact after a reversal, a return to the last contact point.

        Out of contact the law searches along the last normal only; after a reversal off the
        surface that would never bring the cloth back. So while the last contact point lies
        ahead along the wiping direction (horizontally), the cloth returns instead: it first
        rises to the height of that point (it may have sunk beside the surface, and moving
        sideways there would push into the surface's side), then moves horizontally toward
        it, up to ``step`` per cycle each; from above that point the law's search resumes.
        """
        dx = step.displacement.copy()
        if step.in_contact:
            return dx
        d_h = np.array([self.direction[0], self.direction[1], 0.0])
        norm = float(np.linalg.norm(d_h))
        if norm < 1e-9:
            return dx
        d_h /= norm
        back = float((last_contact_p - odom) @ d_h)
        if back <= 0.5 * self.cfg.step:
            return dx
        below = float(last_contact_p[2] - odom[2])
        if below > 0.5 * self.cfg.step:
            return np.array([0.0, 0.0, min(self.cfg.step, below)])
        return min(self.cfg.step, back) * d_h + np.array([0.0, 0.0, max(below, 0.0)])

    def wipe_phase(self, contact_z: float, normal: np.ndarray) -> str:
        cfg, robot = self.cfg, self.robot
        min_z = cfg.min_z if cfg.min_z is not None else contact_z - cfg.max_drop
        end_t = self.t0 + cfg.duration
        thresh = cfg.contact_threshold
        status = robot.get_status()
        last_normal = normal
        integral = 0.0
        last_contact_p = self.grasp_position(status, "odom")
        rules = ReversalPolicy(edge_angle=cfg.edge_angle, edge_after=cfg.edge_after, min_z=min_z,
                               no_contact_timeout=cfg.no_contact_timeout, stall_distance=cfg.stall_distance,
                               max_pass_length=cfg.max_pass_length, now=robot.now(), start=last_contact_p,
                               normal=normal)
        while True:
            self.tick()
            est, status, is_new = self.read()
            now = robot.now()
            pos = self.grasp_position(status)
            if now >= end_t:
                return DURATION
            if not is_new or est is None:  # no new estimate (dropped frame): keep the last command
                self.record(WIPE, est, status, pos)
                continue
            force = self.filter(est)
            step = self.law(force, last_normal, integral)
            mag = step.force_magnitude
            odom = self.grasp_position(status, "odom")
            # ---- statistics (the controller's filtered estimate)
            self.pass_cycles[-1] += 1
            if mag >= thresh:
                self.pass_contact[-1] += 1
                self.errors.append(abs(mag - cfg.contact_force))
            if step.in_contact:
                last_contact_p = odom
            reason = rules.check(now, odom, float(pos[2]), force, step.in_contact, self.direction)
            dq = self.joint_step(status, pos, self.displacement(step, odom, last_contact_p), min_z)
            reason = rules.check_joints(reason, self.near_limit(status, dq))
            true_w = self.record(REVERSE if reason else WIPE, est, status, pos)
            if true_w is not None:
                tm = float(np.linalg.norm(true_w[:3]))
                if tm >= thresh:
                    self.pass_true_contact[-1] += 1
                    self.true_errors.append(abs(tm - cfg.contact_force))
            if reason is not None:
                self.reversals.append({"t": now - self.t0, "reason": str(reason)})
                self.passes_completed += 1
                if self.passes_completed >= cfg.passes:
                    return COMPLETED
                rules.reversed(reason, now, odom)
                self.direction = -self.direction
                self.pass_cycles.append(0)
                self.pass_contact.append(0)
                self.pass_true_contact.append(0)
                step = self.law(force, last_normal, integral)  # this cycle's step in the new direction
                dq = self.joint_step(status, pos, self.displacement(step, odom, last_contact_p), min_z)
            rules.end_cycle(step.in_contact)
            if step.in_contact:
                last_normal = step.normal
                # integral term: frozen out of contact, bounded by the tangential step (anti-windup)
                integral = float(np.clip(integral + cfg.integral_gain * self.gain_scale() * (mag - cfg.contact_force),
                                         -cfg.step, cfg.step))
            self.command(status, self.clamp_to_margin(status, dq), cfg.period)

    def near_limit(self, status: RobotStatus, dq: Mapping[str, float]) -> bool:
        m = self.cfg.joint_margin
        for joint in ("lift", "arm"):
            spec = self.robot.spec(joint)
            target = status.position(joint) + dq[joint]
            if (dq[joint] > 0 and target > spec.upper - m) or (dq[joint] < 0 and target < spec.lower + m):
                return True
        return False

    def clamp_to_margin(self, status: RobotStatus, dq: Mapping[str, float]) -> dict[str, float]:
        out = dict(dq)
        m = self.cfg.joint_margin
        for joint in ("lift", "arm"):
            spec = self.robot.spec(joint)
            cur = status.position(joint)
            lo, hi = spec.lower + m, spec.upper - m
            target = cur + out[joint]
            if out[joint] > 0 and target > hi:
                out[joint] = max(hi - cur, 0.0)
            elif out[joint] < 0 and target < lo:
                out[joint] = min(lo - cur, 0.0)
        return out

    def retract(self) -> None:
        cfg, robot = self.cfg, self.robot
        if cfg.retract <= 0:
            return
        status = robot.get_status()
        spec = robot.spec("lift")
        target = min(status.position("lift") + cfg.retract, spec.upper)
        speed = min(max(2 * cfg.approach_speed, 0.01), spec.max_speed)
        robot.move_to("lift", target, speed)
        end = robot.now() + cfg.retract / speed + 2.0
        while robot.now() < end:
            self.tick()
            est, status, _ = self.read()
            self.record(RETRACT, est, status, self.grasp_position(status))
            if not status.is_moving():
                break

    def back_off_if_needed(self, reason: str) -> float:
        """After a failure that may have left the cloth pressing, lift it off; the distance (m)."""
        if self.cfg.backoff <= 0 or reason not in BACKOFF_REASONS:
            return 0.0
        res = back_off(self.robot, {"lift": -1.0}, self.cfg.backoff, period=self.cfg.period)
        self.backoff_detail = res.detail
        return res.distance

    def result(self, success: bool, reason: str, detail: str = "", backed_off: float = 0.0) -> WipingResult:
        n = len(self.pass_cycles)
        # the open pass (no reversal yet) counts in the statistics only if it has cycles
        keep = [i for i in range(n) if self.pass_cycles[i] > 0]
        frac = [self.pass_contact[i] / self.pass_cycles[i] for i in keep]
        true_frac = [self.pass_true_contact[i] / self.pass_cycles[i] for i in keep] if self.simulated else None
        return WipingResult(
            success=success,
            reason=reason,
            detail=detail,
            duration=self.robot.now() - self.t0,
            passes_completed=self.passes_completed,
            contact_fraction=frac,
            force_error=float(np.mean(self.errors)) if self.errors else None,
            true_force_error=float(np.mean(self.true_errors)) if self.simulated and self.true_errors else None,
            true_contact_fraction=true_frac,
            reversals=self.reversals,
            trace=self.trace,
            backed_off=backed_off,
            final_position=self._final_position(),
            unconfirmed_touches=self.unconfirmed,
        )

    def _final_position(self) -> list[float] | None:
        try:
            return self.grasp_position(self.robot.get_status()).tolist()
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
    truth: Callable[[], np.ndarray] | None = None,
) -> WipingResult:
    """Wipe a surface below the gripper back and forth along ``direction`` with the paper's law.

    Start with the cloth held a few centimetres above the limb, out of contact.

    1. Tare: a sensor-frame source is wrapped in a :class:`~controllers.frames.CompensatedWrench`
       (base frame, with ``gravity`` compensation, default the URDF's gripper load) and tared
       here, in the air; a ``CompensatedWrench`` given is tared as is; a base-frame source gets
       a base-frame tare (:func:`~controllers.runtime.base_frame_source`; ``gravity`` with a
       base-frame source is refused). ``tare=False`` skips it. No fresh estimate for the tare: ``stale_estimate``.
    2. Approach: a :func:`~controllers.guarded.guarded_move` straight down at ``approach_speed``
       until the low-passed force's pressing measure (:func:`approach_condition`: ``||F||``,
       the upward force with ``approach_vertical``, or the force along ``normal_prior`` with
       ``along_normal``) exceeds ``approach_force`` on ``approach_debounce`` consecutive
       estimates, braking to rest; with ``approach_confirm`` the touch is confirmed at rest
       (else the descent goes on). None within ``approach_travel``: the result has
       ``success=False``, reason ``"no_contact"``.
    3. Wipe: per new estimate, low-passed (``force_filter``), one :func:`wiping_step` with the
       integral term; its base-frame displacement becomes ``base_x``, ``lift``, ``arm``
       displacements (:func:`cartesian_to_joints`), each commanded with ``move_to`` at
       ``|dq| / period`` (at most the joint's max speed; the target is at least the braking
       distance away, so the joint cruises at that speed until the next command). Out of
       contact it searches along the last normal and moves back toward the last contact
       point. The direction reverses at the end of the limb (``edge_angle``), when the grasp
       centre reaches ``min_z``, after ``no_contact_timeout`` s without contact, when the pass
       is ``max_pass_length`` long, when it stalls, or when lift or arm would come within
       ``joint_margin`` of a soft limit. It ends after ``passes`` passes (``"completed"``) or
       ``duration`` s (``"duration"``), then lifts the cloth by ``retract`` and waits until the
       robot is at rest.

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
        truth: optional ground truth: a callable giving the true contact wrench now (sensor
            frame, N and N·m, the gripper's weight excluded), e.g. a reference F/T sensor's
            reading or the simulator's (``MockStretch.true_contact_wrench``). It only feeds
            ``true_force_error``, ``true_contact_fraction`` and the trace's ``true_wrench``;
            the controller never acts on it.
    """
    cfg = config if config is not None else WipingConfig()
    if truth is not None and not callable(truth):
        raise TypeError(f"truth must be a callable returning the true contact wrench, got {truth!r}")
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
    wiper = _Wiper(robot, d / dn, cfg, mon, truth)
    try:
        wiper.prepare(sensor, tare, gravity)
        contact_z, normal = wiper.approach()
        reason = wiper.wipe_phase(contact_z, normal)
        robot.stop()
        wiper.retract()
        halt(robot)
        return wiper.result(True, reason)
    except ControlAbort as stop:
        halt(robot)
        backed = wiper.back_off_if_needed(stop.reason)
        return wiper.result(False, stop.reason, _with_backoff(stop.detail, wiper), backed)
    except Exception as exc:  # noqa: BLE001 - any failure must stop the robot and be reported
        reason = exception_reason(exc)
        detail = f"{type(exc).__name__}: {exc}"
        failed = halt(robot)
        if failed:
            detail += f" (and stopping failed: {failed})"
        if mon.trip is None:
            mon.trip = SafetyTrip(reason, detail, math.nan)
        backed = wiper.back_off_if_needed(reason)
        return wiper.result(False, reason, _with_backoff(detail, wiper), backed)


def _with_backoff(detail: str, wiper: "_Wiper") -> str:
    note = getattr(wiper, "backoff_detail", "")
    return f"{detail} (back-off: {note})" if note else detail
