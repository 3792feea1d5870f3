"""Clean a manikin's limb: lower a cloth onto it and wipe along it with the paper's law.

The paper: "The robot starts by holding a cloth above the manikin's limb. It then lowers the
gripper until the force magnitude exceeds a 5N threshold ... moves its gripper tangent to the
estimated surface normal toward a desired wiping direction ... reverses ... This results in a
back-and-forth motion." One wiped line cleans a strip about as wide as the cloth (4 cm), while
a marker drawn over a limb's top is wider (the simulated scenes draw it over ±50°: 6 cm across
a forearm, 11 cm across a thigh), so the skill wipes the lines of a :class:`WipePlan` side by
side, one pass each, alternating direction. Its settings: :class:`~skills.limb_config.CleaningConfig`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping, Sequence

import numpy as np

from controllers import GravityCompensation, SafetyConfig, WipingConfig, WipingResult, cartesian_to_joints, wipe
from controllers.wiping_result import WipeEnd
from robot_io import StretchDriver, WrenchSource
from robot_io.util.validation import check_vector
from skills.wipe_plan import CLOTH_RADIUS_M, WipePlan

from .common import SkillContext, check_common, check_force, check_positive
from .limb_config import CleaningConfig
from .reasons import SkillReason
from .result import SkillResult

#: Wrist pose that points the cloth straight down at the limb (rad).
CLEANING_WRIST = {"wrist_yaw": 0.0, "wrist_pitch": -1.4, "wrist_roll": 0.0}


def clean_limb(
    robot: StretchDriver,
    plan: WipePlan,
    contact_force: float = 5.0,
    *,
    config: CleaningConfig | None = None,
    sensor: WrenchSource | None = None,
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
            force along the line's expected normal); also the approach threshold. It replaces
            ``config.wiping.contact_force``.
        config: the skill's settings (:class:`~skills.limb_config.CleaningConfig`: the wiper's
            settings per line, the hover, the retries, the fraction to wipe, ...); default
            ``CleaningConfig()``.
        sensor: wrench source (sensor frame); default the robot's own.
        safety: limits of the safety monitor, as for the other skills.
        gravity: gravity compensation, as for the other skills.

    Raises:
        ValueError, TypeError: a bad argument (named), before the robot moves: e.g. a
            ``contact_force`` at or above the safety monitor's force limit.

    Refuses, before anything moves, a sensor too noisy for ``contact_force``
    (``estimate_too_noisy``, as :func:`grasp_blanket`), and fails with ``"out_of_reach"``
    before it moves across to a line whose start (``hover`` over the limb's top, the cloth
    pointing down) lies above what the lift reaches (a thick limb on a high bed) even at a
    hover of ``min_hover`` (1.5 cm), or beyond the arm's travel (a line far across the bed).

    Repositions cross above the next line's start: at least ``clear_lift`` (1.0 m), else
    that start plus ``clear_margin`` (5 cm), never lower than the lift already is.

    Fails safe: a line that ends on a sensor fault, the force limit, a run-stop, a driver error
    or an exception lifts the cloth 3 cm off the limb without trusting the estimate
    (``metrics["backed_off_m"]``); ``final_position`` says where it left the gripper.

    Success, as the robot's own sensing knows it: every line made contact and ended normally
    (no safety trip), and the cloth travelled at least ``min_wiped`` of each line's length
    (``"not_wiped"`` otherwise). It cannot tell wiping the limb from wiping the air after a
    false contact: measure the cleaned area with :func:`skills.cleaned_fraction` from two
    overhead images (in simulation :func:`robot_io.sim.judge_clean`). Metrics: ``lines`` (per
    wiper run: ``reason``, ``contact_fraction`` per pass, ``force_error_n`` (mean | measure −
    k_F | over its cycles in contact, by its own estimate, N), ``duration_s``,
    ``unconfirmed_touches``), ``wiped_m`` and ``length_m`` per plan line, ``wiped_fraction``.
    How hard the cloth truly pressed is for a ground truth to say from outside, from the
    trace (in simulation :func:`robot_io.sim.judges.judge_clean_lines`).
    """
    safety_cfg = check_common(robot, sensor, safety, gravity)
    contact_force = check_force("contact_force", contact_force, safety_cfg)
    if not isinstance(plan, WipePlan):
        raise TypeError(f"plan must be a WipePlan, got {type(plan).__name__}")
    if config is not None and not isinstance(config, CleaningConfig):
        raise TypeError(f"config must be a CleaningConfig, got {type(config).__name__}")
    settings = config if config is not None else CleaningConfig()
    cfg = dataclasses.replace(settings.wiping, contact_force=contact_force)
    check_force("config.wiping.approach_force", cfg.approach_force_n, safety_cfg)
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

        slack = max(0.0, settings.hover - settings.min_hover)
        to_base = _odom_to_base(robot)  # the base turns no more while wiping
        try:
            for i, line in enumerate(plan.lines):
                target = np.array(line.start)
                target[2] = target[2] + settings.hover + settings.cloth_reach
                d = to_base @ np.array(line.direction)
                line_cfg = _line_config(ctx, settings, cfg, to_base @ np.array(line.normal), line.length)
                ctx.phase = f"reposition {i}"
                _go_above(ctx, settings, target, slack)
                start = _odom_grasp(robot)
                d_odom = _to_odom(robot, d)
                done = 0.0
                for attempt in range(1 + settings.max_retries):
                    ctx.phase = f"wipe {i}"
                    ctx.approach = {"lift": -1.0}  # the cloth presses down on the limb
                    res = wipe(robot, ctx.source.source, d, line_cfg, monitor=ctx.monitor, gravity=gravity)
                    ctx.backed_off += res.backed_off
                    ctx.trace.extend(dataclasses.replace(p, phase=f"{p.phase} {i}") for p in res.trace)
                    lines.append(res)
                    if res.reason not in (WipeEnd.COMPLETED, WipeEnd.DURATION):
                        wiped.append((done, line.length))
                        return ended(res.reason, res.detail)
                    ctx.approach = None  # the run lifted the cloth off
                    # a pass that reversed early (a noisy normal read as the limb's end) is
                    # resumed from where it stopped, so each line covers the marked length
                    here = _odom_grasp(robot)
                    done = float((here - start) @ d_odom)
                    if line.length is None or done >= settings.min_wiped * line.length:
                        break
                    ctx.phase = f"resume {i}"
                    _go_above(ctx, settings, target + (done + 0.01) * d_odom, slack)
                wiped.append((done, line.length))
        except _OutOfReach as exc:
            return ended(SkillReason.OUT_OF_REACH, str(exc))
        ctx.phase = "clear"
        _lift_to(ctx, max(settings.clear_lift, robot.get_status().position("lift")))
        _lines_metrics(metrics, lines, wiped)
        planned = [(w, n) for w, n in wiped if n is not None]
        if planned:
            metrics["wiped_fraction"] = float(sum(min(w, n) for w, n in planned) / sum(n for _, n in planned))
        short = [(i, w, n) for i, (w, n) in enumerate(wiped) if n is not None and w < settings.min_wiped * n]
        if short:
            i, w, n = short[0]
            return ctx.result("clean_limb", False, SkillReason.NOT_WIPED, metrics,
                              f"{len(short)} line(s) short of {100 * settings.min_wiped:.0f} % of their length "
                              f"(line {i}: {100 * w:.1f} of {100 * n:.1f} cm)")
        return ctx.result("clean_limb", True, SkillReason.DONE, metrics)

    return ctx.run("clean_limb", metrics, body)


def plan_from_pose(robot: StretchDriver, start_pose: Mapping[str, float], direction: Sequence[float],
                   lateral_offsets: Sequence[float] = (0.0,), *, hover: float = 0.05,
                   length: float | None = None, limb: str = "limb",
                   cloth_reach: float = CLOTH_RADIUS_M) -> WipePlan:
    """A wipe plan from a pose a user jogged the robot to: ``start_pose`` (joint positions, the
    cloth pointing down ``hover`` m above one end of the limb, its lowest point ``cloth_reach``
    m below the grasp centre) and the wiping ``direction`` (base frame at that pose), with
    parallel lines ``lateral_offsets`` (m) across the limb, alternating direction, each
    ``length`` m long (None: until the limb's end)."""
    hover = check_positive("hover", hover)
    if not (isinstance(cloth_reach, (int, float)) and math.isfinite(cloth_reach) and cloth_reach >= 0):
        raise ValueError(f"cloth_reach must be a finite distance >= 0 (m), got {cloth_reach!r}")
    d = check_vector("direction", direction, nonzero=True)
    for joint, value in start_pose.items():
        robot.spec(joint).check_position(value)
    q = robot.kinematics.configuration(dict(start_pose))
    grasp = robot.kinematics.fk(q, "grasp_center", "odom").translation
    d_odom = _turn(d, float(start_pose.get("base_theta", robot.get_status().position("base_theta"))))
    surface = grasp - np.array([0.0, 0.0, hover + cloth_reach])
    return WipePlan.across(surface, d_odom, lateral_offsets, length=length, limb=limb)


def _line_config(ctx: SkillContext, settings: CleaningConfig, cfg: WipingConfig, normal: np.ndarray,
                 length: float | None) -> WipingConfig:
    """The wiper's settings ``cfg`` for one line: its expected ``normal`` (base frame; regulated
    along with ``along_normal``), the edge rule armed after ``edge_after_fraction`` of a line of
    known ``length`` (m), the tare and the approach's confirmation as long as the noise the
    skill's tare measured needs (at most ``approach_confirm_max``)."""
    changes: dict[str, object] = {}
    if cfg.along_normal:
        changes["normal_prior"] = tuple(float(x) for x in normal)
    if length is not None:
        changes["edge_after"] = max(cfg.edge_after, settings.edge_after_fraction * length)
    if cfg.approach_confirm > 0:
        changes["approach_confirm"] = ctx.averaging_time(cfg.approach_confirm, settings.approach_confirm_max)
    changes["tare_samples"] = ctx.averaging_samples(cfg.tare_samples)
    return dataclasses.replace(cfg, **changes)  # type: ignore[arg-type]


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


def _go_above(ctx: SkillContext, settings: CleaningConfig, target_odom: np.ndarray, slack: float = 0.0) -> None:
    """Raise the cloth clear (``clear_lift``), set the cleaning wrist, move over ``target_odom``,
    then lower to it. A target up to ``slack`` (m) above what the lift reaches is lowered to it
    (a lower hover); one higher, or one the base or the arm cannot reach within its limits
    (give or take ``reach_tolerance``), raises :class:`_OutOfReach` before any horizontal move."""
    robot = ctx.robot
    _lift_to(ctx, max(settings.clear_lift, robot.get_status().position("lift")))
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
        if not spec.lower - settings.reach_tolerance <= target <= spec.upper + settings.reach_tolerance:
            raise _OutOfReach(f"the line's start needs {joint} at {target:.3f} m, outside its limits "
                              f"[{spec.lower:g}, {spec.upper:g}] m")
        # a start just past a limit is wiped from the limit, that much off the line
        horizontal[joint] = min(max(target, spec.lower), spec.upper)
    if dq["lift"] > -settings.clear_margin:  # the target is not well below: cross above it instead
        _lift_to(ctx, min(target_lift + settings.clear_margin, upper))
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
        "duration_s": res.duration,
        "unconfirmed_touches": res.unconfirmed_touches,
    }
