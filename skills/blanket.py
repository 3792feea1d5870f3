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

import numpy as np

from controllers import GravityCompensation, GuardedMoveResult, SafetyConfig, SlowDown, StopCondition, guarded_move
from controllers.guarded import CONTACT, MAX_TRAVEL, TIMEOUT, TRAVEL_END
from robot_io import StretchDriver, WrenchSource

from .common import (
    SkillContext,
    holds_something,
    check_common,
    check_count,
    check_force,
    check_lift_room,
    check_nonneg,
    check_positive,
    check_speed,
)
from .reasons import SkillReason
from .result import SkillResult

# Each setting's why in short; the measurements behind them: docs/tuning.md.

#: The cover's pull debounce (new estimates over the threshold): the pull builds slowly, so
#: waiting longer than the guarded move's 5 costs little and stops fewer pulls on noise.
COVER_DEBOUNCE = 8
#: The cover's drag probe: the first ``PROBE_TRAVEL`` (m) of the drive, stopped only by a pull
#: over ``PROBE_PULL`` (N, a blanket already taut), measures the blanket's sliding drag (the
#: lower mean of its last two quarters); the pull then stops at ``threshold`` over that drag,
#: since a heavy or grippy blanket drags with more than the paper's 2.5 N.
PROBE_TRAVEL = 0.06
PROBE_PULL = 8.0
#: The pull slows to ``PULL_SLOW_SPEED`` (m/s) within ``PULL_SLOW_MARGIN`` (N) of its stop, on
#: ``PULL_SLOW_DEBOUNCE`` new estimates: a heavy blanket is a stiff tether.
PULL_SLOW_MARGIN = 1.0
PULL_SLOW_SPEED = 0.02
PULL_SLOW_DEBOUNCE = 3

#: The cover's lowering before the release: 1 cm/s, slowed to 0.4 cm/s past 2 N (base +z),
#: stopped at 4 N on 2 new estimates or after 9 s; an early stop only releases a little higher.
LOWER_SPEED = 0.01
LOWER_TIMEOUT = 9.0
LOWER_SLOW_DOWN = SlowDown(threshold=2.0, speed=0.004, debounce=2)
LOWER_STOP = StopCondition(force_axis="z", force_sign=1, force_threshold=4.0, debounce=2)

#: The grasp's contact confirmation: after the descent stops on the estimate, the gripper stands
#: still for ``confirm_s`` and the mean vertical force must reach this fraction of the
#: threshold, else the stop was noise and the descent goes on slowly.
CONFIRM_FRACTION = 1.0
#: The confirmation's time at the paper's error (s), and the longest it is made for a noisier
#: estimate (:meth:`~skills.common.SkillContext.averaging_time`: about 3.5 s at twice the error).
CONFIRM_S = 1.0
CONFIRM_MAX_S = 5.0
#: Time skipped before the confirmation's average (s): the error that tripped the stop is
#: correlated over 0.2 s.
CONFIRM_SETTLE_S = 0.3
#: The grasp's descent: 2 cm/s, slowed to 0.75 cm/s once the vertical force passes 2 N on two
#: new estimates: the force at rest grows with the speed at the touch.
GRASP_SPEED = 0.02
GRASP_SLOW_DOWN = SlowDown(threshold=2.0, speed=0.0075, debounce=2)
#: Unconfirmed stops after which the grasp gives up (``unconfirmed_contact``): at twice the
#: paper's error up to 8 occur on the way down.
MAX_FALSE_TRIPS = 12

_DOWN = np.array([0.0, 0.0, -1.0])
_FORWARD = np.array([1.0, 0.0, 0.0])


def grasp_blanket(
    robot: StretchDriver,
    threshold: float = 3.0,
    *,
    sensor: WrenchSource | None = None,
    speed: float = GRASP_SPEED,
    max_travel: float = 0.30,
    timeout: float = 45.0,
    lift_height: float = 0.10,
    relieve: float = 0.006,
    debounce: int | None = None,
    empty_closed_aperture_m: float = 0.0,
    confirm_s: float | None = None,
    safety: SafetyConfig | None = None,
    gravity: GravityCompensation | None = None,
) -> SkillResult:
    """Descend onto the blanket's edge until the vertical force exceeds ``threshold``, grasp, lift.

    Args:
        robot: any driver; the gripper should start open above the blanket's edge.
        threshold: vertical force (N, base +z: the bed pushing up) that ends the descent; paper:
            3 N. Must be below the safety monitor's force limit.
        sensor: wrench source (sensor frame); default the robot's own.
        speed: descent speed of the lift (m/s, > 0; the skill moves down) until the force starts
            to rise; then :data:`GRASP_SLOW_DOWN` (0.75 cm/s; a ``speed`` at or below it
            descends at ``speed`` all the way).
        max_travel: longest descent (m); no contact within it fails with ``"no_contact"``.
        timeout: longest descent time (s).
        lift_height: how far to lift the blanket after closing (m); the lift must have that
            much room above its start height.
        relieve: how far the lift backs off after the confirmed contact, before closing (m).
            The descent comes to rest past the first touch (estimate latency, debounce and
            braking), pressing the fingertips in with more than the threshold; backing off 6 mm
            leaves them on or just above the blanket, as a person would ease off before
            pinching.
        debounce: consecutive estimates over the threshold (default: the guarded move's).
        empty_closed_aperture_m: the aperture (m) the closed gripper reports when empty; a
            larger one after closing means the blanket is between the fingers.
        confirm_s: how long (s) the gripper stands still after the descent stops, to confirm
            the contact: the mean vertical force of the estimates meanwhile must reach
            :data:`CONFIRM_FRACTION` of ``threshold``, else the stop was noise and the descent
            resumes at the slow speed (at most :data:`MAX_FALSE_TRIPS` times;
            ``metrics["false_trips"]``). 0: no confirmation, the first stop counts. None
            (default): :data:`CONFIRM_S` (1 s) at the paper's error, longer for a noisier
            estimate, as the noise the tare measured needs (at most :data:`CONFIRM_MAX_S`;
            ``metrics["confirm_s"]``).
        safety: limits of the safety monitor (default 25 N, 0.19 s, frozen-output and effort
            cross-checks).
        gravity: gravity compensation; the wrench is tared at the start pose anyway.

    Raises:
        ValueError, TypeError: a bad argument (named), before the robot moves.

    Refuses, before anything moves, a sensor too noisy for ``threshold`` (``estimate_too_noisy``:
    :data:`~skills.common.NOISE_SIGMAS` (3.5) standard deviations of the force noise at rest
    would reach the force limit from it;
    :meth:`skills.common.SkillContext.tare`).

    Fails safe: a sensor fault, the force limit, a run-stop, a driver error or any exception
    stops the robot; if it may be pressing it backs the lift off by 3 cm without trusting the
    estimate (``metrics["backed_off_m"]``), and ``final_position`` says where it left the
    gripper.

    Success, as the robot's own sensing knows it: the closed gripper's aperture exceeds
    ``empty_closed_aperture_m`` by :data:`~skills.common.HELD_MARGIN_M` (3 mm: something lies
    between the fingertips; ``"not_grasped"`` otherwise) and the lift rose at least half of
    ``lift_height`` (``"not_lifted"``). Metrics: ``contact_force_n`` (the vertical
    force that tripped), ``descent_m``, ``overshoot_m``, ``aperture_after_close_m``,
    ``lifted_m``.
    """
    threshold, speed, max_travel, timeout, stop = _guarded_args(
        robot, "lift", "z", 1, threshold, speed, max_travel, timeout, debounce, sensor, safety, gravity)
    lift_height = check_positive("lift_height", lift_height)
    check_lift_room("lift_height", robot, lift_height)
    relieve = check_nonneg("relieve", relieve)
    confirm_s = None if confirm_s is None else check_nonneg("confirm_s", confirm_s)
    empty_closed_aperture_m = check_nonneg("empty_closed_aperture_m", empty_closed_aperture_m)
    ctx = SkillContext.open(robot, sensor, safety, gravity)
    metrics: dict[str, object] = {"threshold_n": threshold}

    def body() -> SkillResult:
        ctx.tare(working_force=threshold)
        confirm = ctx.averaging_time(CONFIRM_S, CONFIRM_MAX_S) if confirm_s is None else confirm_s
        metrics["confirm_s"] = confirm
        travel_left, time_left, descent, false_trips = max_travel, timeout, 0.0, 0
        while True:
            start = ctx.grasp_position()
            ctx.phase = "descend"
            ctx.approach = {"lift": -1.0}
            # after a stop the mean at rest did not confirm, the surface may be millimetres
            # below: go on at the slow speed, not at ``speed`` (a firm mattress met at 2 cm/s
            # right after a false stop took 26 N)
            v = min(speed, GRASP_SLOW_DOWN.speed) if false_trips else speed
            move = guarded_move(robot, ctx.source, joint="lift", speed=-v, stop=stop,
                                max_travel=travel_left, timeout=time_left, monitor=ctx.monitor,
                                backoff=ctx.backoff,
                                slow_down=GRASP_SLOW_DOWN if v > GRASP_SLOW_DOWN.speed else None)
            ctx.add_guarded(move, "descend", start, _DOWN)
            descent += move.travel
            metrics.update(descent_m=descent, overshoot_m=move.overshoot, false_trips=false_trips,
                           contact_force_n=None if move.trip_wrench is None else move.trip_wrench[2])
            if not move.contact or move.stop_reason != CONTACT:
                return ctx.result("grasp_blanket", False, _reason(move), metrics, _why(move, ctx))
            if confirm == 0.0:
                break
            ctx.phase = "confirm contact"
            held = ctx.hold_still(CONFIRM_SETTLE_S, confirm, CONFIRM_FRACTION * threshold, _vertical)
            metrics["confirm_force_n"] = held.measure
            if held.confirmed:
                break
            # a run of noise, not the blanket: go on down with what is left of the travel
            false_trips += 1
            metrics["false_trips"] = false_trips
            travel_left -= move.travel
            time_left -= move.duration or 0.0
            if false_trips > MAX_FALSE_TRIPS or travel_left <= 0.0 or time_left <= 0.0:
                return ctx.result("grasp_blanket", False, SkillReason.UNCONFIRMED_CONTACT, metrics,
                                  f"{false_trips} stops on the estimate were not confirmed at rest "
                                  f"(last mean {held.measure:+.2f} N < {CONFIRM_FRACTION * threshold:.2f} N)")
        if relieve > 0:
            ctx.phase = "relieve"
            robot.move_by("lift", relieve)
            ctx.wait_until_stopped(timeout=5.0)
        ctx.phase = "close"
        robot.close_gripper()
        ctx.wait_until_stopped(timeout=5.0)
        aperture = robot.get_status().gripper_aperture_m
        metrics["aperture_after_close_m"] = aperture
        ctx.phase = "lift"
        z0 = ctx.grasp_position()[2]
        robot.move_by("lift", lift_height)
        ctx.wait_until_stopped(timeout=10.0)
        lifted = ctx.grasp_position()[2] - z0
        metrics["lifted_m"] = lifted
        if not holds_something(aperture, empty_closed_aperture_m):
            return ctx.result("grasp_blanket", False, SkillReason.NOT_GRASPED, metrics,
                              f"the closed gripper's aperture {1000 * aperture:.1f} mm is that of an empty grasp")
        ok = lifted >= 0.5 * lift_height
        return ctx.result("grasp_blanket", ok, SkillReason.DONE if ok else SkillReason.NOT_LIFTED, metrics)

    return ctx.run("grasp_blanket", metrics, body)


def cover_manikin(
    robot: StretchDriver,
    threshold: float = 2.5,
    *,
    sensor: WrenchSource | None = None,
    speed: float = 0.05,
    max_travel: float = 1.2,
    timeout: float = 60.0,
    lower_by: float = 0.08,
    debounce: int | None = COVER_DEBOUNCE,
    empty_closed_aperture_m: float = 0.0,
    safety: SafetyConfig | None = None,
    gravity: GravityCompensation | None = None,
) -> SkillResult:
    """With the blanket's corner in the gripper, drive toward the head of the bed until the pull
    exceeds ``threshold``, then lower and release the blanket.

    Args:
        robot: any driver holding the blanket's corner (e.g. after :func:`grasp_blanket`, or
            :meth:`MockStretch.hand_blanket`); the head of the bed lies ahead (base +x).
        threshold: horizontal pull (N, base -x on the gripper) over the blanket's sliding drag
            that stops the base; paper: 2.5 N (on a light blanket whose drag is well under a
            newton). The drag is measured over the drive's first :data:`PROBE_TRAVEL` (6 cm;
            ``metrics["drag_n"]``), and a blanket already pulling over :data:`PROBE_PULL` (8 N,
            or ``threshold`` if higher) there counts as taut. Must be below the safety
            monitor's force limit, and so must ``threshold`` plus the drag (else
            ``"blanket_too_heavy"``, after the probe).
        speed: base speed (m/s, > 0; the base drives forward).
        max_travel: longest drive (m); reaching it fails with ``"no_contact"`` (never taut).
        timeout: longest drive time (s).
        lower_by: how far at most the lift lowers the blanket before opening (m); the lowering
            is guarded and stops earlier when the fingertips meet the mattress or the manikin.
        debounce: consecutive estimates over the threshold (default :data:`COVER_DEBOUNCE`, 8).
        empty_closed_aperture_m: as in :func:`grasp_blanket`: a gripper that is not closed on
            something at the start fails with ``"not_holding_blanket"`` before anything moves.
        safety, gravity: as in :func:`grasp_blanket`.

    Raises and fails safe as :func:`grasp_blanket`; a failure during the pull backs the base
    off (slackening the blanket), one while lowering raises the lift.

    Success, as the robot's own sensing knows it: the gripper held something at the start,
    the pull stopped the base (only a held blanket pulls back), and the lowering and release
    ran. Whether the blanket lies over the manikin up to the shoulders needs a person's eye (in
    simulation :func:`robot_io.sim.judge_cover`). Metrics: ``pull_force_n``, ``drive_m``,
    ``drag_n``, ``aperture_at_start_m``.
    """
    threshold, speed, max_travel, timeout, stop = _guarded_args(
        robot, "base_x", "x", -1, threshold, speed, max_travel, timeout, debounce, sensor, safety, gravity)
    lower_by = check_positive("lower_by", lower_by)
    empty_closed_aperture_m = check_nonneg("empty_closed_aperture_m", empty_closed_aperture_m)
    ctx = SkillContext.open(robot, sensor, safety, gravity)
    metrics: dict[str, object] = {"threshold_n": threshold}

    def body() -> SkillResult:
        aperture = robot.get_status().gripper_aperture_m
        metrics["aperture_at_start_m"] = aperture
        if not holds_something(aperture, empty_closed_aperture_m):
            return ctx.result("cover_manikin", False, SkillReason.NOT_HOLDING_BLANKET, metrics,
                              f"the gripper's aperture {1000 * aperture:.1f} mm is not that of a closed "
                              "gripper holding a blanket")
        ctx.tare(working_force=threshold)  # the hanging blanket's weight is tared out: what remains is the pull
        start = ctx.grasp_position()
        ctx.phase = "pull"
        ctx.approach = {"base_x": 1.0}  # the pull tightens the blanket: backing off slackens it
        probe_travel = min(PROBE_TRAVEL, max_travel)
        probe = guarded_move(robot, ctx.source, joint="base_x", speed=speed,
                             stop=replace(stop, force_threshold=max(PROBE_PULL, threshold)), max_travel=probe_travel,
                             timeout=timeout, monitor=ctx.monitor, backoff=ctx.backoff)
        ctx.add_guarded(probe, "pull", start, _FORWARD)
        metrics["drive_m"] = probe.travel
        move = probe
        if probe.stop_reason == MAX_TRAVEL and probe_travel < max_travel:
            drag = _sliding_pull(probe, probe_travel)
            metrics["drag_n"] = drag
            limit = ctx.monitor.config.force_limit
            pull_stop = replace(stop, force_threshold=threshold + max(drag, 0.0))
            if pull_stop.force_threshold >= limit:  # type: ignore[operator]
                return ctx.result("cover_manikin", False, SkillReason.BLANKET_TOO_HEAVY, metrics,
                                  f"the blanket drags with {drag:.1f} N: {threshold:g} N over it reaches the "
                                  f"{limit:g} N force limit")
            start = ctx.grasp_position()
            slow = (SlowDown(threshold=float(pull_stop.force_threshold) - PULL_SLOW_MARGIN,  # type: ignore[arg-type]
                             speed=PULL_SLOW_SPEED, debounce=PULL_SLOW_DEBOUNCE)
                    if speed > PULL_SLOW_SPEED else None)
            move = guarded_move(robot, ctx.source, joint="base_x", speed=speed, stop=pull_stop,
                                max_travel=max_travel - probe.travel, timeout=max(timeout - (probe.duration or 0.0), 1e-3),
                                monitor=ctx.monitor, backoff=ctx.backoff, slow_down=slow)
            ctx.add_guarded(move, "pull", start, _FORWARD)
        metrics.update(drive_m=probe.travel + (move.travel if move is not probe else 0.0),
                       pull_force_n=None if move.trip_wrench is None else -move.trip_wrench[0])
        if not move.contact or move.stop_reason != CONTACT:
            return ctx.result("cover_manikin", False, _reason(move), metrics, _why(move, ctx))
        ctx.phase = "lower"
        ctx.approach = {"lift": -1.0}  # lowering onto the manikin
        room = robot.get_status().position("lift") - robot.spec("lift").lower
        if room > 1e-3:
            # guarded: on a high or firm bed the fingertips reach the mattress within lower_by,
            # and an unguarded lowering at the lift's default speed pressed into it before the
            # force limit stopped it (peak true force 221 N in benchmarks/bench_scenes.py)
            start = ctx.grasp_position()
            low = guarded_move(robot, ctx.source, joint="lift", speed=-LOWER_SPEED, stop=LOWER_STOP,
                               max_travel=min(lower_by, room), timeout=LOWER_TIMEOUT, monitor=ctx.monitor,
                               backoff=ctx.backoff, slow_down=LOWER_SLOW_DOWN)
            ctx.add_guarded(low, "lower", start, _DOWN)
            metrics.update(lowered_m=low.travel, lower_contact=low.contact)
            if low.stop_reason not in (CONTACT, MAX_TRAVEL, TIMEOUT, TRAVEL_END):  # lowered, if less
                return ctx.result("cover_manikin", False, _reason(low), metrics, _why(low, ctx))
        ctx.phase = "release"
        robot.open_gripper()
        ctx.wait_until_stopped(timeout=5.0)
        ctx.phase = "clear"
        robot.move_by("lift", min(lower_by, robot.spec("lift").upper - robot.get_status().position("lift")))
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


def _guarded_args(robot: StretchDriver, joint: str, axis: str, sign: int, threshold: float, speed: float,
                  max_travel: float, timeout: float, debounce: int | None, sensor: WrenchSource | None,
                  safety: SafetyConfig | None, gravity: GravityCompensation | None
                  ) -> tuple[float, float, float, float, StopCondition]:
    """Check the arguments of a skill built on one guarded move (ValueError/TypeError before
    anything moves); return them with the move's stop condition."""
    cfg = check_common(robot, sensor, safety, gravity)
    threshold = check_force("threshold", threshold, cfg)
    speed = check_speed("speed", speed, robot, joint)
    max_travel = check_positive("max_travel", max_travel)
    timeout = check_positive("timeout", timeout)
    stop = StopCondition(force_axis=axis, force_sign=sign, force_threshold=threshold,
                         **({"debounce": check_count("debounce", debounce, 1)} if debounce is not None else {}))
    return threshold, speed, max_travel, timeout, stop


def _reason(move: GuardedMoveResult) -> str:
    """A skill's reason for a guarded move that did not end on a contact: ``no_contact`` when it
    ran out of travel or time, else the safety monitor's reason."""
    return SkillReason.NO_CONTACT if move.stop_reason in (MAX_TRAVEL, TIMEOUT, TRAVEL_END) else str(move.stop_reason)


def _why(move: GuardedMoveResult, ctx: SkillContext) -> str | None:
    """The error text or the safety trip's detail behind a guarded move that did not make contact."""
    if move.error:
        return move.error
    return ctx.monitor.trip.detail if ctx.monitor.trip is not None else None
