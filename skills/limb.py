"""Clean a manikin's limb: lower a cloth onto it and wipe along it with the paper's law.

The paper: "The robot starts by holding a cloth above the manikin's limb. It then lowers the
gripper until the force magnitude exceeds a 5N threshold ... moves its gripper tangent to the
estimated surface normal toward a desired wiping direction ... reverses ... This results in a
back-and-forth motion." One wiped line cleans a strip about as wide as the cloth (4 cm), while
the marker covers the limb's top over ±50° (6 cm across a forearm, 11 cm across a thigh), so
the skill wipes several lines side by side, one pass each, alternating direction.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Callable, Mapping, Sequence

import numpy as np

from controllers import GravityCompensation, SafetyConfig, WipingConfig, WipingResult, cartesian_to_joints, wipe
from controllers.wiping import LIMB_SETTINGS, WipeEnd
from robot_io import StretchDriver, WrenchSource
from robot_io.util.validation import check_vector
from skills.wipe_plan import CLOTH_RADIUS_M, WipePlan

from .common import SkillContext, check_common, check_count, check_force, check_nonneg, check_positive
from .reasons import SkillReason
from .result import SkillResult, TracePoint

#: Wrist pose that points the cloth straight down at the limb (rad).
CLEANING_WRIST = {"wrist_yaw": 0.0, "wrist_pitch": -1.4, "wrist_roll": 0.0}
#: Lowest lift height (m) while repositioning: it clears the bed, the blanket and the limbs of
#: the default scene. A higher target (a high bed, a thick limb) raises it to the target's own
#: height plus :data:`CLEAR_MARGIN`, so the horizontal moves never run lower than the next line's
#: start.
CLEAR_LIFT = 1.0
#: Height (m) over the next line's start at which the cloth crosses to it.
CLEAR_MARGIN = 0.05
#: Lowest hover (m) of the cloth over the limb's top before a line: where the lift cannot reach
#: ``hover`` the cloth hovers lower, down to this; lower still, ``"out_of_reach"`` before it
#: moves across (docs/tuning.md).
MIN_HOVER = 0.015
#: How far (m) past the arm's or the base's limit a line's start may lie and still be wiped,
#: from the limit (that much off the line); farther, ``"out_of_reach"``.
REACH_TOLERANCE = 0.01


def clean_limb(
    robot: StretchDriver,
    plan: WipePlan,
    contact_force: float = 5.0,
    *,
    sensor: WrenchSource | None = None,
    config: WipingConfig | None = None,
    hover: float = 0.05,
    max_retries: int = 2,
    min_wiped: float = 0.8,
    truth: Callable[[], np.ndarray] | None = None,
    safety: SafetyConfig | None = None,
    gravity: GravityCompensation | None = None,
) -> SkillResult:
    """Wipe the limb of ``plan`` with the wiping controller, line by line, holding ``contact_force``.

    Args:
        robot: any driver, holding a cloth.
        plan: where to wipe (:class:`~skills.wipe_plan.WipePlan`, odometry frame): measured by
            hand (:meth:`WipePlan.across`, :func:`plan_from_pose`), from perception, or in
            simulation from the scene (:func:`robot_io.sim.plan_wipe`).
        contact_force: the force to hold (N; paper: 5 N, on ‖F‖; with the default settings the
            force along the line's expected normal); also the approach threshold.
        sensor: wrench source (sensor frame); default the robot's own.
        config: wiping settings; ``contact_force`` overrides its ``contact_force``; ``passes``
            is per line (default 1); the default is
            :data:`controllers.wiping.LIMB_SETTINGS` (a smoothed normal across the path: the
            lines run along the limb; the force regulated along it). Per line the skill sets
            ``normal_prior`` (the line's normal), ``edge_after`` (80 % of the line's length),
            and scales the tare and ``approach_confirm`` with the noise its tare measured
            (:meth:`skills.common.SkillContext.averaging_time`).
        hover: height (m) of the cloth's lowest point above each line's start before it is
            lowered onto the limb.
        max_retries: how often a line that reversed before covering ``min_wiped`` of its length
            is resumed from where it stopped.
        min_wiped: the fraction of each line's length (lines of known length) the cloth must
            have travelled along it for the run to succeed.
        truth: optional ground truth for the force figures (see :func:`controllers.wipe`).
        safety, gravity: as for the other skills.

    Raises:
        ValueError, TypeError: a bad argument (named), before the robot moves: e.g. a
            ``contact_force`` at or above the safety monitor's force limit.

    Refuses, before anything moves, a sensor too noisy for ``contact_force``
    (``estimate_too_noisy``, as :func:`grasp_blanket`), and fails with ``"out_of_reach"``
    before it moves across to a line whose start (``hover`` over the limb's top, the cloth
    pointing down) lies above what the lift reaches (a thick limb on a high bed) even at a
    hover of :data:`MIN_HOVER` (1.5 cm), or beyond the arm's travel (a line far across the bed).

    Repositions cross above the next line's start: at least :data:`CLEAR_LIFT` (1.0 m), else
    that start plus :data:`CLEAR_MARGIN` (5 cm), never lower than the lift already is.

    Fails safe: a line that ends on a sensor fault, the force limit, a run-stop, a driver error
    or an exception lifts the cloth 3 cm off the limb without trusting the estimate
    (``metrics["backed_off_m"]``); ``final_position`` says where it left the gripper.

    Success, as the robot's own sensing knows it: every line made contact and ended normally
    (no safety trip), and the cloth travelled at least ``min_wiped`` of each line's length
    (``"not_wiped"`` otherwise). It cannot tell wiping the limb from wiping the air after a
    false contact: measure the cleaned area with :func:`skills.cleaned_fraction` from two
    overhead images (in simulation :func:`robot_io.sim.judge_clean`). Metrics: ``lines``
    (per line ``contact_fraction``, ``force_error_n`` (mean | ‖F‖ − k_F | in contact, N),
    ``wiped_m``, ``length_m``), ``wiped_fraction`` and, with a ``truth``, ``true_force_error``.
    """
    safety_cfg = check_common(robot, sensor, safety, gravity)
    contact_force = check_force("contact_force", contact_force, safety_cfg)
    if not isinstance(plan, WipePlan):
        raise TypeError(f"plan must be a WipePlan, got {type(plan).__name__}")
    if config is not None and not isinstance(config, WipingConfig):
        raise TypeError(f"config must be a WipingConfig, got {type(config).__name__}")
    if truth is not None and not callable(truth):
        raise TypeError(f"truth must be a callable returning the true contact wrench, got {truth!r}")
    # a limb's lines run along it: a smoothed normal across the path (controllers.wiping.LIMB_SETTINGS)
    cfg = replace(config or WipingConfig(passes=1, **LIMB_SETTINGS), contact_force=contact_force)  # type: ignore[arg-type]
    check_force("config.approach_force", cfg.approach_force_n, safety_cfg)
    hover = check_positive("hover", hover)
    max_retries = check_count("max_retries", max_retries, 0)
    min_wiped = check_nonneg("min_wiped", min_wiped)
    if min_wiped > 1:
        raise ValueError(f"min_wiped must be a fraction in [0, 1], got {min_wiped:g}")
    ctx = SkillContext.open(robot, sensor, safety, gravity)
    metrics: dict[str, object] = {"limb": plan.limb, "contact_force_n": contact_force}

    def body() -> SkillResult:
        ctx.tare(working_force=contact_force)  # refuses a sensor too noisy for the contact force
        lines: list[WipingResult] = []
        wiped: list[tuple[float, float | None]] = []  # per line: travel along it, planned length (m)

        def ended(reason: str, detail: str | None) -> SkillResult:
            """A run that stopped before its last line: what it did so far."""
            _lines_metrics(metrics, lines, wiped)
            return ctx.result("clean_limb", False, reason, metrics, detail)

        slack = max(0.0, hover - MIN_HOVER)
        to_base = _odom_to_base(robot)  # the base turns no more while wiping
        try:
            for i, line in enumerate(plan.lines):
                target = np.array(line.start)
                target[2] = target[2] + hover + CLOTH_RADIUS_M
                d = to_base @ np.array(line.direction)
                line_cfg = _line_config(ctx, cfg, to_base @ np.array(line.normal), line.length)
                ctx.phase = f"reposition {i}"
                _go_above(ctx, target, slack)
                start = _odom_grasp(robot)
                d_odom = _to_odom(robot, d)
                done = 0.0
                for attempt in range(1 + max_retries):
                    ctx.phase = f"wipe {i}"
                    ctx.approach = {"lift": -1.0}  # the cloth presses down on the limb
                    res = wipe(robot, ctx.source.source, d, line_cfg, monitor=ctx.monitor, gravity=gravity, truth=truth)
                    ctx.backed_off += res.backed_off
                    t_start = ctx.robot.now() - res.duration
                    for p in res.trace:
                        ctx.trace.append(TracePoint(t_start + p["t"], tuple(p["wrench"]) if p["wrench"] is not None else (math.nan,) * 6,
                                                    tuple(p["position"]), f"{p['phase']} {i}"))
                    lines.append(res)
                    if res.reason not in (WipeEnd.COMPLETED, WipeEnd.DURATION):
                        wiped.append((done, line.length))
                        return ended(res.reason, res.detail)
                    ctx.approach = None  # the run lifted the cloth off
                    # a pass that reversed early (a noisy normal read as the limb's end) is
                    # resumed from where it stopped, so each line covers the marked length
                    here = _odom_grasp(robot)
                    done = float((here - start) @ d_odom)
                    if line.length is None or done >= min_wiped * line.length:
                        break
                    ctx.phase = f"resume {i}"
                    _go_above(ctx, target + (done + 0.01) * d_odom, slack)
                wiped.append((done, line.length))
        except _OutOfReach as exc:
            return ended(SkillReason.OUT_OF_REACH, str(exc))
        ctx.phase = "clear"
        _lift_to(ctx, max(CLEAR_LIFT, robot.get_status().position("lift")))
        _lines_metrics(metrics, lines, wiped)
        errors = [r.true_force_error if r.true_force_error is not None else r.force_error for r in lines]
        metrics["force_error_n"] = float(np.mean([e for e in errors if e is not None])) if any(e is not None for e in errors) else None
        planned = [(w, n) for w, n in wiped if n is not None]
        if planned:
            metrics["wiped_fraction"] = float(sum(min(w, n) for w, n in planned) / sum(n for _, n in planned))
        short = [(i, w, n) for i, (w, n) in enumerate(wiped) if n is not None and w < min_wiped * n]
        if short:
            i, w, n = short[0]
            return ctx.result("clean_limb", False, SkillReason.NOT_WIPED, metrics,
                              f"{len(short)} line(s) short of {100 * min_wiped:.0f} % of their length "
                              f"(line {i}: {100 * w:.1f} of {100 * n:.1f} cm)")
        return ctx.result("clean_limb", True, SkillReason.DONE, metrics)

    return ctx.run("clean_limb", metrics, body)


def plan_from_pose(robot: StretchDriver, start_pose: Mapping[str, float], direction: Sequence[float],
                   lateral_offsets: Sequence[float] = (0.0,), *, hover: float = 0.05,
                   length: float | None = None, limb: str = "limb") -> WipePlan:
    """A wipe plan from a pose a user jogged the robot to: ``start_pose`` (joint positions, the
    cloth pointing down ``hover`` m above one end of the limb) and the wiping ``direction``
    (base frame at that pose), with parallel lines ``lateral_offsets`` (m) across the limb,
    alternating direction, each ``length`` m long (None: until the limb's end)."""
    hover = check_positive("hover", hover)
    d = check_vector("direction", direction, nonzero=True)
    for joint, value in start_pose.items():
        robot.spec(joint).check_position(value)
    q = robot.kinematics.configuration(dict(start_pose))
    grasp = robot.kinematics.fk(q, "grasp_center", "odom").translation
    d_odom = _turn(d, float(start_pose.get("base_theta", robot.get_status().position("base_theta"))))
    surface = grasp - np.array([0.0, 0.0, hover + CLOTH_RADIUS_M])
    return WipePlan.across(surface, d_odom, lateral_offsets, length=length, limb=limb)


#: A line's pass may reverse at the limb's end (the wiper's ``edge_angle`` rule) only after this
#: fraction of its planned length: noise leans the estimate past the rule early (docs/tuning.md).
EDGE_AFTER_FRACTION = 0.8
#: The longest (s) a line's approach confirmation at rest is made for a noisy estimate: the
#: config's ``approach_confirm`` (1 s in LIMB_SETTINGS) times ``(noise / 3 N)²``
#: (:meth:`~skills.common.SkillContext.averaging_time`; about 3.5 s at twice the paper's error).
APPROACH_CONFIRM_MAX_S = 5.0


def _line_config(ctx: SkillContext, cfg: WipingConfig, normal: np.ndarray, length: float | None) -> WipingConfig:
    """The wiper's settings for one line: its expected normal (regulated along), the edge rule
    armed late on a line of known length, the tare and the approach's confirmation as long as
    the noise needs."""
    changes: dict[str, object] = {}
    if cfg.along_normal:
        changes["normal_prior"] = tuple(float(x) for x in normal)
    if length is not None:
        changes["edge_after"] = max(cfg.edge_after, EDGE_AFTER_FRACTION * length)
    if cfg.approach_confirm > 0:
        changes["approach_confirm"] = ctx.averaging_time(cfg.approach_confirm, APPROACH_CONFIRM_MAX_S)
    changes["tare_samples"] = ctx.averaging_samples(cfg.tare_samples)
    return replace(cfg, **changes)  # type: ignore[arg-type]


def _odom_to_base(robot: StretchDriver) -> np.ndarray:
    """The rotation (3x3) of odometry-frame vectors into base axes (by -base_theta)."""
    theta = robot.get_status().position("base_theta")
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _turn(v: Sequence[float], theta: float, to_base: bool = False) -> np.ndarray:
    """A vector between the base's axes and the odometry frame's, the base turned by ``theta``
    (rad) about z: base -> odometry, or with ``to_base`` odometry -> base."""
    c, s = math.cos(theta), math.sin(theta)
    if to_base:
        return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def _to_odom(robot: StretchDriver, v_base: np.ndarray) -> np.ndarray:
    """A base-frame direction in odometry axes (the base rotated by base_theta)."""
    return _turn(v_base, robot.get_status().position("base_theta"))


def _odom_grasp(robot: StretchDriver) -> np.ndarray:
    status = robot.get_status()
    pos = status.positions()
    q = robot.kinematics.configuration(
        {**pos, "base_x": float(status.extra.get("odom_x", pos["base_x"]))}, base_y=float(status.extra.get("odom_y", 0.0))
    )
    return robot.kinematics.fk(q, "grasp_center", "odom").translation


def _lift_to(ctx: SkillContext, lift: float) -> None:
    robot = ctx.robot
    spec = robot.spec("lift")
    robot.move_to("lift", min(max(lift, spec.lower), spec.upper))
    ctx.wait_until_stopped(timeout=20.0)


class _OutOfReach(Exception):
    """A line's start above what the lift reaches (the skill fails with ``"out_of_reach"``)."""


def _go_above(ctx: SkillContext, target_odom: np.ndarray, slack: float = 0.0) -> None:
    """Raise the cloth clear, set the cleaning wrist, move over ``target_odom``, then lower to it.
    A target up to ``slack`` (m) above what the lift reaches is lowered to it (a lower hover);
    one higher, or one the base or the arm cannot reach within its limits, raises
    :class:`_OutOfReach` before any horizontal move."""
    robot = ctx.robot
    _lift_to(ctx, max(CLEAR_LIFT, robot.get_status().position("lift")))
    for joint, value in CLEANING_WRIST.items():
        robot.move_to(joint, value)
    ctx.wait_until_stopped(timeout=10.0)
    status = robot.get_status()
    delta_base = _turn(target_odom - _odom_grasp(robot), status.position("base_theta"), to_base=True)
    dq = cartesian_to_joints(robot, status, delta_base)
    upper = robot.spec("lift").upper
    target_lift = status.position("lift") + dq["lift"]
    if upper < target_lift <= upper + slack:  # hover lower: the approach starts closer
        delta_base = delta_base - np.array([0.0, 0.0, target_lift - upper])
        dq = cartesian_to_joints(robot, status, delta_base)
        target_lift = status.position("lift") + dq["lift"]
    if target_lift > upper + 1e-6:
        raise _OutOfReach(f"the line's start lies {100 * (target_lift - upper):.1f} cm above what the lift "
                          f"reaches ({upper:g} m) with the cloth pointing down: the limb is too high to wipe")
    horizontal = {}
    for joint in ("base_x", "arm"):
        spec, target = robot.spec(joint), status.position(joint) + dq[joint]
        if not spec.lower - REACH_TOLERANCE <= target <= spec.upper + REACH_TOLERANCE:
            raise _OutOfReach(f"the line's start needs {joint} at {target:.3f} m, outside its limits "
                              f"[{spec.lower:g}, {spec.upper:g}] m")
        # a start just past a limit is wiped from the limit, that much off the line
        horizontal[joint] = min(max(target, spec.lower), spec.upper)
    if dq["lift"] > -CLEAR_MARGIN:  # the target is not well below: cross above it instead
        _lift_to(ctx, min(target_lift + CLEAR_MARGIN, upper))
    for joint, target in horizontal.items():  # horizontal first, at the clear height
        robot.move_to(joint, target)
    ctx.wait_until_stopped(timeout=30.0)
    _lift_to(ctx, target_lift)


def _lines_metrics(metrics: dict[str, object], lines: list[WipingResult], wiped: list[tuple[float, float | None]]) -> None:
    """Into ``metrics``: per wiper run its figures (``lines``), per plan line how far the cloth
    travelled along it (``wiped_m``) and its planned length (``length_m``, None if unknown)."""
    metrics["lines"] = [_line_metrics(r) for r in lines]
    metrics["wiped_m"] = [w for w, _ in wiped]
    metrics["length_m"] = [n for _, n in wiped]


def _line_metrics(res: WipingResult) -> dict[str, object]:
    return {
        "reason": res.reason,
        "contact_fraction": res.contact_fraction,
        "force_error_n": res.force_error,
        "true_force_error_n": res.true_force_error,
        "duration_s": res.duration,
        "unconfirmed_touches": res.unconfirmed_touches,
    }
