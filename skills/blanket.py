"""The paper's two fabric skills: grasp a blanket off a bed, pull a blanket over a manikin.

Both follow the paper's trials (Section V, Table II):

- grasp: "the robot starts with the gripper above the edge of a blanket and then moves downward
  until the vertical force estimated by VFTS-Net exceeds a 3 N threshold. The robot then closes
  its gripper and picks the blanket up."
- cover: "the trial begins with the blanket in the gripper, then the mobile base is commanded
  to travel toward the head of the bed. When the horizontal force ... exceeds a threshold of
  2.5 N, the robot lowers and releases the blanket."

Forces are the force the world applies to the gripper in the base frame (x forward, y left,
z up). The bed pushing up on the fingertips is +Fz; a taut blanket held while driving forward
pulls the gripper back, -Fx.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TypeVar

import numpy as np

from controllers import (GravityCompensation, GuardedMoveConfig, GuardedMoveResult, MoveEnd, SafetyConfig, SlowDown,
                         StopCondition, guarded_move)
from robot_io import StretchDriver, WrenchSource

from .blanket_config import CoverConfig, GraspConfig
from .common import SkillContext, check_common, check_force, check_lift_room, check_speed, holds_something
from .reasons import SkillReason
from .result import SkillResult

C = TypeVar("C", GraspConfig, CoverConfig)

_DOWN = np.array([0.0, 0.0, -1.0])
_FORWARD = np.array([1.0, 0.0, 0.0])
#: How a guarded move that ran out of travel or time, or met the end of the joint's travel, ended.
_NO_CONTACT_ENDS = (MoveEnd.MAX_TRAVEL, MoveEnd.TIMEOUT, MoveEnd.TRAVEL_END)


def grasp_blanket(
    robot: StretchDriver,
    threshold: float = 3.0,
    *,
    config: GraspConfig | None = None,
    sensor: WrenchSource | None = None,
    safety: SafetyConfig | None = None,
    gravity: GravityCompensation | None = None,
) -> SkillResult:
    """Descend onto the blanket's edge until the vertical force exceeds ``threshold``, grasp, lift.

    The descent (at ``config.speed``, slowed by ``config.slow_down`` once the force starts to
    rise) stops when the vertical force exceeds ``threshold`` on ``config.debounce`` new
    estimates; the gripper then stands still and the mean force must confirm the contact
    (``config.confirm_s``), else the stop was noise and the descent goes on at the slow speed.
    After a confirmed contact the lift backs off by ``config.relieve``, the gripper closes and
    the lift rises by ``config.lift_height``.

    Args:
        robot: any driver; the gripper should start open above the blanket's edge.
        threshold: vertical force (N, base +z: the bed pushing up) that ends the descent; paper:
            3 N. Must be below the safety monitor's force limit, and above the slow-down's
            threshold when the descent slows.
        config: the skill's settings (:class:`~skills.blanket_config.GraspConfig`; default
            ``GraspConfig()``).
        sensor: wrench source (sensor frame); default the robot's own.
        safety: limits of the safety monitor (default 25 N, 0.19 s, frozen-output and effort
            cross-checks).
        gravity: gravity compensation; the wrench is tared at the start pose anyway.

    Raises:
        ValueError, TypeError: a bad argument (named), before the robot moves.

    Refuses, before anything moves, a sensor too noisy for ``threshold`` (``estimate_too_noisy``:
    :data:`~skills.common.NOISE_SIGMAS` standard deviations of the force noise at rest would
    reach the force limit from it; :meth:`skills.common.SkillContext.tare`).

    Fails safe: a sensor fault, the force limit, a run-stop, a driver error or any exception
    stops the robot; if it may be pressing it backs the lift off by 3 cm without trusting the
    estimate (``metrics["backed_off_m"]``), and ``final_position`` says where it left the
    gripper.

    Success, as the robot's own sensing knows it: the closed gripper's aperture exceeds
    ``config.empty_closed_aperture_m`` by :data:`~skills.common.HELD_MARGIN_M` (3 mm: something
    lies between the fingertips; ``"not_grasped"`` otherwise) and the lift rose at least half
    of ``config.lift_height`` (``"not_lifted"``). Metrics: ``contact_force_n`` (the vertical
    force that tripped), ``descent_m``, ``overshoot_m``, ``aperture_after_close_m``,
    ``lifted_m``, ``confirm_s``, ``confirm_force_n``, ``false_trips``.
    """
    cfg = _config("config", config, GraspConfig)
    _, threshold, stop = _guarded_args(robot, "z", 1, threshold, cfg.debounce, sensor, safety, gravity)
    check_speed("GraspConfig.speed", cfg.speed, robot, "lift")
    check_lift_room("GraspConfig.lift_height", robot, cfg.lift_height)
    slow = cfg.slow_down
    if cfg.speed > slow.speed and slow.threshold >= threshold:
        raise ValueError(f"threshold = {threshold:g} N must be above GraspConfig.slow_down.threshold "
                         f"({slow.threshold:g} N), where the descent slows")
    ctx = SkillContext.open(robot, sensor, safety, gravity)
    metrics: dict[str, object] = {"threshold_n": threshold}
    confirm_minimum = cfg.confirm_fraction * threshold

    def body() -> SkillResult:
        ctx.tare(working_force=threshold)
        confirm = ctx.averaging_time(cfg.confirm_base_s, cfg.confirm_max_s) if cfg.confirm_s is None else cfg.confirm_s
        metrics["confirm_s"] = confirm
        travel_left, time_left, descent, false_trips = cfg.max_travel, cfg.timeout, 0.0, 0
        while True:
            start = ctx.grasp_position()
            ctx.phase = "descend"
            ctx.approach = {"lift": -1.0}
            # after a stop the mean at rest did not confirm, the surface may be millimetres
            # below: go on at the slow speed (a firm mattress met at 2 cm/s right after a
            # false stop is pressed with 26 N, over the force limit)
            v = min(cfg.speed, slow.speed) if false_trips else cfg.speed
            descend = GuardedMoveConfig(speed=-v, stop=stop, slow_down=slow if v > slow.speed else None,
                                        backoff=ctx.backoff)
            move = guarded_move(robot, ctx.source, descend, joint="lift", max_travel=travel_left, timeout=time_left,
                                monitor=ctx.monitor)
            ctx.add_guarded(move, "descend", start, _DOWN)
            descent += move.travel
            metrics.update(descent_m=descent, overshoot_m=move.overshoot, false_trips=false_trips,
                           contact_force_n=None if move.trip_wrench is None else move.trip_wrench[2])
            if not move.contact or move.stop_reason != MoveEnd.CONTACT:
                return ctx.result("grasp_blanket", False, _reason(move), metrics, _why(move, ctx))
            if confirm == 0.0:
                break
            ctx.phase = "confirm contact"
            held = ctx.hold_still(cfg.confirm_settle_s, confirm, confirm_minimum, _vertical)
            metrics["confirm_force_n"] = held.measure
            if held.confirmed:
                break
            # a run of noise, not the blanket: go on down with what is left of the travel
            false_trips += 1
            metrics["false_trips"] = false_trips
            travel_left -= move.travel
            time_left -= move.duration or 0.0
            if false_trips > cfg.max_false_trips or travel_left <= 0.0 or time_left <= 0.0:
                return ctx.result("grasp_blanket", False, SkillReason.UNCONFIRMED_CONTACT, metrics,
                                  f"{false_trips} stops on the estimate were not confirmed at rest "
                                  f"(last mean {held.measure:+.2f} N < {confirm_minimum:.2f} N)")
        if cfg.relieve > 0:
            ctx.phase = "relieve"
            robot.move_by("lift", cfg.relieve)
            ctx.wait_until_stopped(timeout=5.0)
        ctx.phase = "close"
        robot.close_gripper()
        ctx.wait_until_stopped(timeout=5.0)
        aperture = robot.get_status().gripper_aperture_m
        metrics["aperture_after_close_m"] = aperture
        ctx.phase = "lift"
        z0 = ctx.grasp_position()[2]
        robot.move_by("lift", cfg.lift_height)
        ctx.wait_until_stopped(timeout=10.0)
        lifted = ctx.grasp_position()[2] - z0
        metrics["lifted_m"] = lifted
        if not holds_something(aperture, cfg.empty_closed_aperture_m):
            return ctx.result("grasp_blanket", False, SkillReason.NOT_GRASPED, metrics,
                              f"the closed gripper's aperture {1000 * aperture:.1f} mm is that of an empty grasp")
        ok = lifted >= 0.5 * cfg.lift_height
        return ctx.result("grasp_blanket", ok, SkillReason.DONE if ok else SkillReason.NOT_LIFTED, metrics)

    return ctx.run("grasp_blanket", metrics, body)


def cover_manikin(
    robot: StretchDriver,
    threshold: float = 2.5,
    *,
    config: CoverConfig | None = None,
    sensor: WrenchSource | None = None,
    safety: SafetyConfig | None = None,
    gravity: GravityCompensation | None = None,
) -> SkillResult:
    """With the blanket's corner in the gripper, drive toward the head of the bed until the pull
    exceeds ``threshold``, then lower and release the blanket.

    The drive's first ``config.probe_travel`` (6 cm) measures the blanket's sliding drag
    (``metrics["drag_n"]``; a blanket already pulling over ``config.probe_pull``, 8 N, or
    ``threshold`` if higher, counts as taut there); the pull then stops at ``threshold`` over
    that drag on ``config.debounce`` new estimates, slowing within ``config.pull_slow_margin``
    of it. The lowering (at most ``config.lower_by``) is guarded by ``config.lower_stop``.

    Args:
        robot: any driver holding the blanket's corner (e.g. after :func:`grasp_blanket`, or
            :meth:`MockStretch.hand_blanket`); the head of the bed lies ahead (base +x).
        threshold: horizontal pull (N, base -x on the gripper) over the blanket's sliding drag
            that stops the base; paper: 2.5 N (on a light blanket whose drag is well under a
            newton). Must be below the safety monitor's force limit and above
            ``config.pull_slow_margin``, and so must ``threshold`` plus the drag be below the
            limit (else ``"blanket_too_heavy"``, after the probe).
        config: the skill's settings (:class:`~skills.blanket_config.CoverConfig`; default
            ``CoverConfig()``).
        sensor: as in :func:`grasp_blanket`.
        safety: as in :func:`grasp_blanket`.
        gravity: as in :func:`grasp_blanket`.

    Raises and fails safe as :func:`grasp_blanket`; a failure during the pull backs the base
    off (slackening the blanket), one while lowering raises the lift.

    Success, as the robot's own sensing knows it: the gripper held something at the start,
    the pull stopped the base (only a held blanket pulls back), and the lowering and release
    ran. Whether the blanket lies over the manikin up to the shoulders needs a person's eye (in
    simulation :func:`robot_io.sim.judge_cover`). Metrics: ``pull_force_n``, ``drive_m``,
    ``drag_n``, ``aperture_at_start_m``, ``lowered_m``, ``lower_contact``.
    """
    cfg = _config("config", config, CoverConfig)
    safety_cfg, threshold, stop = _guarded_args(robot, "x", -1, threshold, cfg.debounce, sensor, safety, gravity)
    check_speed("CoverConfig.speed", cfg.speed, robot, "base_x")
    check_speed("CoverConfig.lower_speed", cfg.lower_speed, robot, "lift")
    check_force("CoverConfig.probe_pull", cfg.probe_pull, safety_cfg)
    for name in ("force_threshold", "magnitude_threshold"):
        if getattr(cfg.lower_stop, name) is not None:
            check_force(f"CoverConfig.lower_stop.{name}", getattr(cfg.lower_stop, name), safety_cfg)
    if cfg.speed > cfg.pull_slow_speed and threshold <= cfg.pull_slow_margin:
        raise ValueError(f"threshold = {threshold:g} N must be above CoverConfig.pull_slow_margin "
                         f"({cfg.pull_slow_margin:g} N), below its stop where the pull slows")
    ctx = SkillContext.open(robot, sensor, safety, gravity)
    metrics: dict[str, object] = {"threshold_n": threshold}

    def body() -> SkillResult:
        aperture = robot.get_status().gripper_aperture_m
        metrics["aperture_at_start_m"] = aperture
        if not holds_something(aperture, cfg.empty_closed_aperture_m):
            return ctx.result("cover_manikin", False, SkillReason.NOT_HOLDING_BLANKET, metrics,
                              f"the gripper's aperture {1000 * aperture:.1f} mm is not that of a closed "
                              "gripper holding a blanket")
        ctx.tare(working_force=threshold)  # the hanging blanket's weight is tared out: what remains is the pull
        start = ctx.grasp_position()
        ctx.phase = "pull"
        ctx.approach = {"base_x": 1.0}  # the pull tightens the blanket: backing off slackens it
        probe_travel = min(cfg.probe_travel, cfg.max_travel)
        probing = GuardedMoveConfig(speed=cfg.speed, stop=replace(stop, force_threshold=max(cfg.probe_pull, threshold)),
                                    backoff=ctx.backoff)
        probe = guarded_move(robot, ctx.source, probing, joint="base_x", max_travel=probe_travel, timeout=cfg.timeout,
                             monitor=ctx.monitor)
        ctx.add_guarded(probe, "pull", start, _FORWARD)
        metrics["drive_m"] = probe.travel
        move = probe
        if probe.stop_reason == MoveEnd.MAX_TRAVEL and probe_travel < cfg.max_travel:
            drag = _sliding_pull(probe, probe_travel)
            metrics["drag_n"] = drag
            limit = ctx.monitor.config.force_limit
            pull_stop = replace(stop, force_threshold=threshold + max(drag, 0.0))
            if pull_stop.force_threshold >= limit:  # type: ignore[operator]
                return ctx.result("cover_manikin", False, SkillReason.BLANKET_TOO_HEAVY, metrics,
                                  f"the blanket drags with {drag:.1f} N: {threshold:g} N over it reaches the "
                                  f"{limit:g} N force limit")
            start = ctx.grasp_position()
            slow = (SlowDown(threshold=float(pull_stop.force_threshold) - cfg.pull_slow_margin,  # type: ignore[arg-type]
                             speed=cfg.pull_slow_speed, debounce=cfg.pull_slow_debounce)
                    if cfg.speed > cfg.pull_slow_speed else None)
            pulling = GuardedMoveConfig(speed=cfg.speed, stop=pull_stop, slow_down=slow, backoff=ctx.backoff)
            move = guarded_move(robot, ctx.source, pulling, joint="base_x", max_travel=cfg.max_travel - probe.travel,
                                timeout=max(cfg.timeout - (probe.duration or 0.0), 1e-3), monitor=ctx.monitor)
            ctx.add_guarded(move, "pull", start, _FORWARD)
        metrics.update(drive_m=probe.travel + (move.travel if move is not probe else 0.0),
                       pull_force_n=None if move.trip_wrench is None else -move.trip_wrench[0])
        if not move.contact or move.stop_reason != MoveEnd.CONTACT:
            return ctx.result("cover_manikin", False, _reason(move), metrics, _why(move, ctx))
        ctx.phase = "lower"
        ctx.approach = {"lift": -1.0}  # lowering onto the manikin
        room = robot.get_status().position("lift") - robot.spec("lift").lower
        if room > 1e-3:
            # guarded: on a high or firm bed the fingertips reach the mattress within lower_by,
            # and unguarded at the lift's default speed they press into it with up to 221 N
            # before the force limit stops them (benchmarks/bench_scenes.py)
            start = ctx.grasp_position()
            low = guarded_move(robot, ctx.source, cfg.lowering(ctx.backoff), joint="lift",
                               max_travel=min(cfg.lower_by, room), timeout=cfg.lower_timeout, monitor=ctx.monitor)
            ctx.add_guarded(low, "lower", start, _DOWN)
            metrics.update(lowered_m=low.travel, lower_contact=low.contact)
            if low.stop_reason not in (MoveEnd.CONTACT, *_NO_CONTACT_ENDS):  # lowered, if less
                return ctx.result("cover_manikin", False, _reason(low), metrics, _why(low, ctx))
        ctx.phase = "release"
        robot.open_gripper()
        ctx.wait_until_stopped(timeout=5.0)
        ctx.phase = "clear"
        robot.move_by("lift", min(cfg.lower_by, robot.spec("lift").upper - robot.get_status().position("lift")))
        ctx.wait_until_stopped(timeout=10.0)
        return ctx.result("cover_manikin", True, SkillReason.DONE, metrics)

    return ctx.run("cover_manikin", metrics, body)


def _vertical(wrench: np.ndarray) -> float:
    """The vertical force (N, base +z: the bed pushing up) of a base-frame wrench."""
    return float(wrench[2])


def _sliding_pull(probe: GuardedMoveResult, travel: float) -> float:
    """The blanket's sliding drag (N, base -x on the gripper) from a probe of ``travel`` (m): the
    lower of the mean pulls over its third and its fourth quarter, so a pull already rising (the
    blanket going taut within the probe) is not taken for drag; cycles without an estimate are
    skipped; 0 if none had one."""
    means = []
    for lo, hi in ((0.5, 0.75), (0.75, 1.0 + 1e-9)):
        pulls = [-p.wrench[0] for p in probe.trace if p.wrench is not None and lo * travel <= p.travel < hi * travel]
        if pulls:
            means.append(float(np.mean(pulls)))
    return min(means) if means else 0.0


def _config(name: str, value: C | None, kind: type[C]) -> C:
    """``value``, or ``kind()`` for None; TypeError naming ``name`` for anything but a ``kind``."""
    if value is None:
        return kind()
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {type(value).__name__}")
    return value


def _guarded_args(robot: StretchDriver, axis: str, sign: int, threshold: float, debounce: int,
                  sensor: WrenchSource | None, safety: SafetyConfig | None,
                  gravity: GravityCompensation | None) -> tuple[SafetyConfig, float, StopCondition]:
    """Check the arguments every blanket skill takes (ValueError/TypeError before anything
    moves); return the safety config in force, the threshold and the skill's stop condition
    (``sign`` times the force along base ``axis`` over ``threshold`` on ``debounce`` new
    estimates)."""
    safety_cfg = check_common(robot, sensor, safety, gravity)
    threshold = check_force("threshold", threshold, safety_cfg)
    stop = StopCondition(force_axis=axis, force_sign=sign, force_threshold=threshold, debounce=debounce)
    return safety_cfg, threshold, stop


def _reason(move: GuardedMoveResult) -> str:
    """A skill's reason for a guarded move that did not end on a contact: ``no_contact`` when it
    ran out of travel or time, else the safety monitor's reason."""
    return SkillReason.NO_CONTACT if move.stop_reason in _NO_CONTACT_ENDS else str(move.stop_reason)


def _why(move: GuardedMoveResult, ctx: SkillContext) -> str | None:
    """The error text or the safety trip's detail behind a guarded move that did not make contact."""
    if move.error:
        return move.error
    return ctx.monitor.trip.detail if ctx.monitor.trip is not None else None
