"""Force-regulated wiping: the paper's cleaning law and a controller that wipes a limb with it.

The law (paper, "Cleaning a Manikin's Forearm and Leg", Eq. 1)::

    X_{t+1} = X_t + (||F|| - k_F) F/||F|| + d - proj_F(d)

moves the gripper along the estimated force ``F`` (taken as the surface normal) to hold the
force magnitude at ``k_F``, and tangentially toward the wiping direction ``d``. The paper's
equation has no units on its terms; :func:`wiping_step` gives them: an admittance ``gain``
(m/N) on the normal term, capped at ``max_normal_step`` (m), and a tangential ``step`` (m) of
fixed length. ``F`` is the force the surface applies to the gripper, so it points away from
the surface: pressing harder than ``k_F`` steps away, lighter steps toward it.

:func:`wipe` runs it on a :class:`~robot_io.StretchDriver`: tare in the air, approach straight
down until contact, then one law step per new estimate, converted to ``base_x``, ``lift`` and
``arm`` motion through the grasp centre's Jacobian (the wrist is held), with the paper's
reversals (minimum height, no contact for 3 s) and a few more (end of the limb, pass length,
stall, joint limit), under a :class:`~controllers.safety.SafetyMonitor`. Driver time only.

What the paper's law needed to work on the simulated forearm (each measured, see
:class:`WipingConfig` and ``benchmarks/bench_wiping.py``):

- Kinetic friction (cloth on vinyl, mu ~0.4) tilts ``F`` ~22 deg back from the surface
  normal, so "tangent to F" climbs away from the surface by ~0.4 of each tangential step and
  the proportional law settles ~1.5 N light. An integral term on the force error
  (``integral_gain``) removes that; small steps keep the climb within what the force loop
  corrects through ~70 ms of estimate latency.
- The end of a limb: with the paper's min-height rule alone the cloth rolls over the end cap
  and cannot climb back; the pass reverses instead when the estimated normal leans toward
  the wiping direction (``edge_angle``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from robot_io import JOINTS, RobotStatus, StretchDriver, Tare, WrenchEstimate, WrenchSource
from robot_io import numeric
from robot_io.typed_config import ConfigBase, check_fields
from robot_io.validation import check_number

from .frames import TARE_SAMPLES, CompensatedWrench, GravityCompensation, collect_fresh
from .reversal import ReversalPolicy
from .retreat import DEFAULT_BACKOFF_M, back_off, halt
from .safety import BACKOFF_REASONS, EXCEPTION, NO_ESTIMATE, STALE_ESTIMATE, SafetyMonitor, SafetyTrip, exception_reason

__all__ = [
    "LIMB_SETTINGS",
    "WipingConfig",
    "WipingResult",
    "WipingStep",
    "cartesian_to_joints",
    "wipe",
    "wiping_step",
]

#: Joints the controller moves (the wrist and base rotation are held).
MOVED_JOINTS: tuple[str, ...] = ("base_x", "lift", "arm")

#: The :class:`WipingConfig` settings for wiping along a limb, one pass per line (see the
#: ``normal_filter``, ``along_normal`` and ``approach_confirm`` notes there): a smoothed normal
#: across the path, the force regulated along it, a vertical approach at 0.75 cm/s confirmed
#: at rest for 1 s. Why the slower approach: the force at its stop grows with the skin's stiffness
#: times the travel from the touch to rest (latency, filter, debounce: ~0.25 s); at 1.5 cm/s a
#: stiff limb (3,500-3,800 N/m per contact sphere) was met with 24-28 N, past the force limit
#: (``benchmarks/bench_scenes.py``, seed 1: forearm 18/20 with 2 force-limit endings, 20/20 at
#: 0.75 cm/s).
LIMB_SETTINGS: Mapping[str, object] = {"force_filter": 0.1, "normal_filter": 0.5, "normal_across_path": True,
                                       "approach_vertical": True, "approach_speed": 0.0075, "along_normal": True,
                                       "approach_confirm": 1.0}

#: Result reasons besides the safety monitor's.
COMPLETED = "completed"
DURATION = "duration"
NO_CONTACT = "no_contact"

#: Time (s) skipped after the approach stops before its confirmation averages: the error that
#: tripped it is correlated over ~0.2 s (the simulated VFTS error's AR time constant).
APPROACH_SETTLE = 0.2

#: Phases in the trace.
APPROACH, WIPE, REVERSE, RETRACT = "approach", "wipe", "reverse", "retract"


# --------------------------------------------------------------------------------------- the law
def _vector(name: str, value: object, sizes: tuple[int, ...] = (3,)) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    if v.ndim != 1 or v.shape[0] not in sizes:
        raise ValueError(f"{name} must be a vector of length {' or '.join(map(str, sizes))}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v.tolist()}")
    return v[:3].copy()


def _unit(name: str, v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1, or ValueError naming ``name`` for a (near) zero vector."""
    n = numeric.norm(v)
    if n < 1e-12:
        raise ValueError(f"{name} must be a non-zero vector")
    return v / n


def _low_pass(state: np.ndarray | None, x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """One step of a first-order low-pass with time constant ``tau`` (s) over ``dt`` (s); the
    first value (``state`` None) or ``tau`` <= 0 passes ``x`` through."""
    if state is None or tau <= 0:
        return x.copy()
    return state + (1.0 - math.exp(-dt / tau)) * (x - state)


#: The law's default taper angle (rad).
_TAPER_ANGLE = math.radians(10.0)


def _number(name: str, value: object, *, positive: bool = False, nonneg: bool = False) -> float:
    return check_number(name, value, positive=positive, nonneg=nonneg)


@dataclass(frozen=True)
class WipingStep:
    """One step of the wiping law, all in the base frame.

    Attributes:
        displacement: ``normal_part + tangential_part`` (m, shape (3,)).
        normal_part: the force-regulating part along ``normal`` (m).
        tangential_part: the part toward the wiping direction, orthogonal to ``normal`` (m).
        normal: the unit surface normal used (pointing away from the surface).
        in_contact: ``||F|| >= min_force``; False means the no-contact search step was taken.
        force_magnitude: ``||F||`` (N) of the force given, or ``F . n`` with ``along_normal``.
    """

    displacement: np.ndarray
    normal_part: np.ndarray
    tangential_part: np.ndarray
    normal: np.ndarray
    in_contact: bool
    force_magnitude: float


def wiping_step(
    force: object,
    contact_force: float,
    direction: object,
    *,
    gain: float,
    step: float,
    last_normal: object | None = None,
    min_force: float = 0.5,
    max_normal_step: float = 0.001,
    search_step: float | None = None,
    integral: float = 0.0,
    taper_angle: float = _TAPER_ANGLE,
    normal: object | None = None,
    along_normal: bool = False,
    max_force: float | None = None,
) -> WipingStep:
    """The paper's wiping law for one estimate: the Cartesian displacement of the gripper (m).

    ``dX = (clip(gain (||F|| - k_F), ±max_normal_step) + integral) n + step * unit(d - (d.n) n)`` with
    ``n = F / ||F||``. The tangential part has length ``step``, or is zero when ``d`` is
    parallel to ``n``. The controller's values of ``gain``, ``step``, ``min_force`` and the
    others, and why, are in :class:`WipingConfig`.

    Args:
        force: the force the surface applies to the gripper, base frame (N); a 3-vector, or a
            6-vector wrench whose first three entries are used.
        contact_force: the force magnitude to hold, ``k_F`` (N), > 0.
        direction: desired wiping direction ``d`` (base frame; any non-zero length).
        gain: admittance gain (m/N), >= 0.
        step: length of the tangential part (m), >= 0.
        last_normal: the surface normal (away from the surface) last seen in contact; used when
            there is no contact.
        min_force: below this ``||F||`` (N) the gripper is not in contact and ``F`` has no
            usable direction: the step is ``-last_normal * search_step`` (or straight down,
            ``(0, 0, -search_step)``, when no normal is known), with no tangential part and
            no division by ``||F||``.
        max_normal_step: cap on the length of the normal part (m), > 0.
        search_step: length of the no-contact step toward the surface (m); default
            ``max_normal_step``.
        integral: a displacement along the normal (m) added to the capped proportional part:
            the integral term of a PI force controller, kept and bounded by the caller
            (:func:`wipe` sums ``integral_gain (||F|| - k_F)`` over the steps in contact and
            bounds it by ``step``). 0 gives the paper's law.
        taper_angle: when ``d`` is within this angle (rad) of ``±n`` the tangential part
            shrinks linearly with ``|d - (d.n) n|`` to zero at parallel, so that its direction
            does not flip with the noise of a nearly parallel ``F``; 0 disables the taper.
        normal: in contact, the surface normal ``n`` to step along (any non-zero length; away
            from the surface), e.g. a more heavily smoothed direction of ``F``; None takes
            ``F / ||F||`` as the paper does. ``||F||`` is still the magnitude regulated, unless
            ``along_normal``.
        along_normal: with ``normal`` given, regulate (and judge contact on) the force's signed
            component along it, ``F . n``, instead of ``||F||``. Why: ``||F||`` of pure noise is
            positive on average (about 1.6 times the per-axis error), so near ``k_F`` noise
            reads as contact; the component along a normal known beforehand averages to zero
            off the surface.
        max_force: with ``along_normal``, what ``||F||`` exceeds this by (N) is added to the
            regulated ``F . n``, whatever its direction: where the surface turns away from the
            normal (a limb's end) ``F . n`` stays small while ``||F||`` grows, and pressing on
            along ``n`` reached the force limit. None: no such bound.

    Raises:
        ValueError: a non-finite or wrongly sized force, a zero or non-finite direction or
            normal, or an out-of-range parameter.
    """
    f = _vector("force", force, (3, 6))
    d = _vector("direction", direction)
    k = _number("contact_force", contact_force, positive=True)
    g = _number("gain", gain, nonneg=True)
    s = _number("step", step, nonneg=True)
    fmin = _number("min_force", min_force, nonneg=True)
    cap = _number("max_normal_step", max_normal_step, positive=True)
    search = cap if search_step is None else _number("search_step", search_step, nonneg=True)
    integral = _number("integral", integral)
    taper_angle = _number("taper_angle", taper_angle, nonneg=True)
    if taper_angle >= math.pi / 2:
        raise ValueError(f"taper_angle must be below pi/2 rad, got {taper_angle}")
    d = _unit("direction", d)
    last = None if last_normal is None else _unit("last_normal", _vector("last_normal", last_normal))
    given = None if normal is None else _unit("normal", _vector("normal", normal))
    cap_f = None if max_force is None else _number("max_force", max_force, positive=True)
    return _wiping_step(f, k, d, g, s, fmin, cap, search, integral, taper_angle, last, given, along_normal, cap_f)


def _wiping_step(
    f: np.ndarray, k: float, d: np.ndarray, g: float, s: float, fmin: float, cap: float, search: float,
    integral: float, taper_angle: float, last: np.ndarray | None, given: np.ndarray | None, along_normal: bool,
    cap_f: float | None,
) -> WipingStep:
    """:func:`wiping_step` on checked values: ``f`` a finite float64 3-vector, ``d``, ``last``
    and ``given`` unit vectors (or None), the numbers in range (the controller's per-cycle path)."""
    norm_f = numeric.norm(f)
    if along_normal and given is not None:
        # the push beyond max_force counts in full, whatever its direction
        mag = float(f @ given) + (max(0.0, norm_f - cap_f) if cap_f is not None else 0.0)
    else:
        mag = norm_f
    in_contact = mag >= fmin and mag > 1e-9
    if in_contact:
        n = f / mag if given is None else given
        normal_part = (min(max(g * (mag - k), -cap), cap) + integral) * n  # np.clip's value
        t_raw = d - (d @ n) * n
        tn = numeric.norm(t_raw)
        sin_taper = math.sin(taper_angle) if taper_angle > 0 else 0.0
        length = s * min(1.0, tn / sin_taper) if sin_taper > 0 else s
        tangential = (length / tn) * t_raw if tn > 1e-9 else np.zeros(3)
    else:
        # no usable direction in F: search toward the surface, no tangential motion
        n = last if last is not None else np.array([0.0, 0.0, 1.0])
        normal_part = -search * n
        tangential = np.zeros(3)
    return WipingStep(
        displacement=normal_part + tangential,
        normal_part=normal_part,
        tangential_part=tangential,
        normal=n.copy(),
        in_contact=bool(in_contact),
        force_magnitude=mag,
    )


# --------------------------------------------------------------------------------------- config
@dataclass(frozen=True)
class WipingConfig(ConfigBase):
    """Settings of :func:`wipe` (SI units: N, m, s, rad; positions in the base frame).

    Why these defaults. Figures are from the simulated forearm with the default sensor (the
    paper's VFTS error, 2 frames of latency), 6 seeds, 4 passes, changing one default at a
    time; "worst pass" is the lowest per-pass fraction of cycles in true contact. With the
    defaults: mean true contact 0.94, worst pass 0.69, true force error 0.97 N, 72 % of the
    marker cleaned (``benchmarks/bench_wiping.py`` prints the same figures).

    - ``contact_force`` 5 N: the paper's ``k_F``. ``approach_force`` (None: ``contact_force``,
      the paper's 5 N threshold): the approach stops once the filtered ``||F||`` (or the
      upward force: ``approach_vertical``) exceeds it on
      ``approach_debounce`` (3) consecutive estimates, so one noisy estimate does not end it.
      ``approach_confirm`` (0: off; 1 s in :data:`LIMB_SETTINGS`, longer for a noisier estimate
      in :func:`skills.clean_limb`): after the stop the robot stands still, skips 0.2 s and
      averages the pressing force for this long; under ``min_force`` the stop was a run of
      noise and the descent goes on. At twice the paper's error four of nine approaches on the
      forearm (seed 0) had stopped in the air, and the wipe then hovered there.
    - ``step`` 0.75 mm per estimate, 2.25 cm/s at 30 Hz. The paper's 2 cm per step would be
      0.6 m/s at 30 Hz, twice the base's speed limit; the authors' code stepped 5 mm at its
      ~25 Hz loop, ~12 cm/s. Kinetic friction (cloth on vinyl, mu 0.4) tilts ``F`` ~22 deg
      back from the surface normal, so each tangential step also lifts the cloth by ~0.4
      step, which the force loop must undo through the estimate's latency; the faster the
      wipe, the more contact is lost: worst pass 0.63 at 1 mm, mean contact 0.38 at 2.5 mm
      and 0.18 at 4 mm (the authors' speed), against 0.94 at 0.75 mm.
    - ``gain`` 0.2 mm/N, ``max_normal_step`` 1 mm: skin and fingertip in series are
      ~1.5 kN/m, so 1/k (0.67 mm/N) would cancel the whole force error in one step; with 2
      frames of latency, the force filter and the lift's acceleration limit a third of that
      is stable (0.1 and 0.4 mm/N each lost a whole pass in one of the 6 seeds). The cap
      (half the authors' 2 mm normal step) bounds what one noisy estimate can do.
    - ``integral_gain`` 0.01 mm/N per estimate: the friction tilt gives the paper's
      proportional law a steady deficit of ~0.4 ``step`` / ``gain`` (1.5 N here); the
      integral term removes it (force error 0.16 N instead of 1.53 N with latency but no
      noise; with noise and no integral, mean contact 0.68 and one pass lost). It is bounded
      by ``step`` and frozen out of contact. 0 gives the paper's law.
    - ``force_filter`` 0.05 s: first-order low-pass of the estimated force before the law
      (0 = none); its magnitude is what the law regulates. 0.1 s lost a pass in 1 of 6 seeds
      (lag); none lost one in 1 of 10 seeds (noise read as contact).
    - ``normal_filter`` (None: the force's own direction, the paper's law): the law steps
      along the direction of a slower low-pass of the force, since near ``k_F`` the noise
      scatters ``F``'s direction by tens of degrees; ``normal_across_path`` also drops that
      normal's part along the wiping direction (on a surface parallel to the path it is
      friction and noise); ``approach_vertical`` ends the approach on the upward force
      rather than on ``||F||``, whose noise alone averages ~1.7 times the per-axis error.
      :data:`LIMB_SETTINGS` (0.5 s, across the path, vertical approach, a 0.1 s force filter)
      are what :func:`skills.clean_limb` uses: one pass per line along a limb, at the paper's
      error (10 seeds) forearm 88 -> 98 % and thigh 69 -> 90 % cleaned, unchanged at 0.58 of
      it. Back and forth over the forearm's ends (``benchmarks/bench_wiping.py``, 4 passes)
      the slow normal lags where the surface turns: better than the paper's law at the
      paper's error (59 % cleaned against 36 %), worse at 0.58 of it (65 % against 72 %),
      so they are not the default.
    - ``normal_prior`` (None), ``prior_weight`` 5 N, ``along_normal`` False: the surface normal
      expected where the line runs (base frame; :func:`skills.clean_limb` takes it from its
      wipe plan: the limb's cross-section at the line's offset), added with the weight of a
      ``prior_weight`` force to the smoothed estimate of the normal. ``along_normal`` regulates
      the force along the normal, ``F . n``, instead of ``||F||``, and judges contact on it:
      noise alone gives ``||F||`` a mean near 1.6 times the per-axis error (5 N at twice the
      paper's error: it read as contact in the air), while ``F . n`` averages zero there; the
      approach then ends on ``F . normal_prior``. ``||F||`` in contact includes the friction,
      so regulating ``F . n`` at ``k_F`` presses with a slightly larger ``||F||``.
    - ``max_force`` (None: 2 ``contact_force`` = 10 N): with ``along_normal``, what ``||F||``
      exceeds it by is added to the regulated ``F . n``: back and forth over the forearm's
      ends, where the surface turns away from the smoothed normal, ``F . n`` stayed small while
      ``||F||`` rose to the 25 N limit in 4 of 5 noiseless runs (``benchmarks/bench_wiping.py``).
      Switching to the paper's law above it instead made the passes stall at the ends.
    - ``edge_after`` 0 m: the ``edge_angle`` rule is armed only after this much travel along
      ``d`` (and ``stall_distance``); :func:`skills.clean_limb` sets 80 % of a planned line.
    - ``min_force`` (None: 0.5 ``contact_force`` = 2.5 N): below it the filtered ``F`` is
      mostly noise and its direction is not used: the law searches toward the surface along
      the last normal by ``search_step`` (0.5 mm, 1.5 cm/s, like the approach). "In contact"
      in :class:`WipingResult` uses the same 0.5 ``k_F``.
    - ``edge_angle`` 20 deg (None: off): a pass reverses when the estimated normal leans
      toward the wiping direction by more than this on 2 consecutive estimates, or when
      contact is lost while it leaned forward: the surface falls away ahead, the end of the
      limb. Friction leans the estimate ~20 deg the other way while sliding, so noise does
      not trigger it (it is armed once a pass has slid ``stall_distance``). With the paper's
      rules only (None) the cloth rolls over the limb's end cap to ``min_z`` and the climb
      back fails once the cap's normal plus the friction tilt passes 90 deg: 55 % cleaned
      instead of 72 %, and passes lost.
    - ``min_z`` None: the paper's "minimum vertical position", here a backstop: the grasp
      centre's height at first contact minus ``max_drop`` (3 cm; more than the forearm's
      1.6 cm taper, less than the ~6 cm fall from a limb's top to the mattress). Give
      ``min_z`` (base frame, m) to fix it. The cloth is never commanded below it.
    - ``no_contact_timeout`` 3 s: the paper. ``stall_distance`` 1 cm: a pass that made less
      progress along ``d`` in the last ``no_contact_timeout`` s (pushing against a wall)
      reverses too.
    - ``max_pass_length`` 0.45 m: longer than the simulated forearm (25 cm) and thigh
      (40 cm), so a limb's ends, not this limit, end a pass; it bounds a pass on a longer
      surface.
    - ``passes`` 4 (two back-and-forths; ~55 s on the forearm) and ``duration`` 120 s;
      ``period`` 1/30 s: the camera rate, one law step per new estimate.
    - ``approach_speed`` 1.5 cm/s: latency, filter and debounce take ~0.2 s from touch to
      stop, ~3 mm further on skin: the measured peak is 7.6 N (noiseless) to 9.4 N (default
      noise) against the 5 N threshold; ``approach_travel`` 0.30 m.
    - ``joint_margin`` 1 cm: a pass reverses when ``lift`` or ``arm`` would come closer than
      this to a soft limit, and they are not commanded closer.
    - ``retract`` 3 cm: lift the cloth off the limb after a run that ended normally (0: stay).
    - ``backoff`` 3 cm: after a run that ended on a sensor fault, the force limit, an
      exception or a driver error, lift the cloth this far off the limb without trusting the
      estimate (:func:`~controllers.retreat.back_off`; 0: stop only).
    - ``wrist``: wrist joint positions to move to before the tare (None: keep the present
      wrist pose); either way the wrist is held during the run.
    - ``tare_samples`` 60 estimates (2 s at 30 Hz, :data:`controllers.frames.TARE_SAMPLES`, as the
      skills' tare): the tare's own error stays in every later
      reading, and the estimate's error is correlated over 0.2 s; 15 frames left about 1.3 N
      on the normal force at the paper's error. ``examples/run_tasks.py`` at the paper's
      error (seed 0, 10 trials): thigh 93.7 % cleaned with 15, 96.2 % with 60; forearm 98.9
      and 99.6 %. It may take twice its time at ``period`` (dropped frames), at least 2 s.
    """

    contact_force: float = 5.0
    approach_force: float | None = None
    approach_debounce: int = 3
    approach_confirm: float = 0.0
    gain: float = 0.0002
    step: float = 0.00075
    max_normal_step: float = 0.001
    integral_gain: float = 0.00001
    force_filter: float = 0.05
    normal_filter: float | None = None
    normal_across_path: bool = False
    approach_vertical: bool = False
    normal_prior: tuple[float, float, float] | None = None
    prior_weight: float = 5.0
    along_normal: bool = False
    max_force: float | None = None
    edge_after: float = 0.0
    search_step: float = 0.0005
    min_force: float | None = None
    edge_angle: float | None = math.radians(20.0)
    min_z: float | None = None
    max_drop: float = 0.03
    no_contact_timeout: float = 3.0
    stall_distance: float = 0.01
    max_pass_length: float = 0.45
    passes: int = 4
    duration: float = 120.0
    period: float = 1.0 / 30.0
    approach_speed: float = 0.015
    approach_travel: float = 0.30
    joint_margin: float = 0.01
    retract: float = 0.03
    backoff: float = DEFAULT_BACKOFF_M
    wrist: Mapping[str, float] | None = None
    tare_samples: int = TARE_SAMPLES

    def __post_init__(self) -> None:
        check_fields(self)
        o = "WipingConfig"
        positive = ("contact_force", "gain", "max_normal_step", "search_step", "max_drop", "no_contact_timeout",
                    "stall_distance",
                    "duration", "period", "approach_speed", "approach_travel", "max_pass_length")
        nonneg = ("step", "joint_margin", "retract", "backoff", "integral_gain", "force_filter", "prior_weight",
                  "approach_confirm", "edge_after")
        if self.normal_filter is not None and self.normal_filter < 0:
            raise ValueError(f"{o}.normal_filter must be non-negative, got {float(self.normal_filter)}")
        if self.normal_prior is not None:
            prior = np.asarray(self.normal_prior, dtype=np.float64)
            object.__setattr__(self, "normal_prior", tuple(float(x) for x in _unit(f"{o}.normal_prior", prior)))
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{o}.{name} must be positive, got {float(getattr(self, name))}")
        for name in nonneg:
            if getattr(self, name) < 0:
                raise ValueError(f"{o}.{name} must be non-negative, got {float(getattr(self, name))}")
        for name in ("approach_force", "min_force", "max_force"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise ValueError(f"{o}.{name} must be positive, got {float(v)}")
        for name in ("passes", "approach_debounce", "tare_samples"):
            v = getattr(self, name)
            if v < 1:
                raise ValueError(f"{o}.{name} must be a positive integer, got {v!r}")
        if self.edge_angle is not None:
            if not self.edge_angle > 0:
                raise ValueError(f"{o}.edge_angle must be positive, got {float(self.edge_angle)}")
            if self.edge_angle >= math.pi / 2:
                raise ValueError(f"{o}.edge_angle must be below pi/2 rad, got {self.edge_angle}")
        if self.min_force_n >= self.contact_force:
            raise ValueError(
                f"{o}.min_force must be below contact_force ({self.contact_force} N), got {self.min_force_n}"
            )
        if self.max_force_n <= self.contact_force:
            raise ValueError(
                f"{o}.max_force must be above contact_force ({self.contact_force} N), got {self.max_force_n}"
            )
        if self.wrist is not None:
            for joint in self.wrist:
                if joint not in ("wrist_yaw", "wrist_pitch", "wrist_roll"):
                    raise ValueError(f"{o}.wrist: {joint!r} is not a wrist joint (wrist_yaw, wrist_pitch, wrist_roll)")
            object.__setattr__(self, "wrist", dict(self.wrist))

    @property
    def approach_force_n(self) -> float:
        """The approach's stop threshold (N)."""
        return self.contact_force if self.approach_force is None else float(self.approach_force)

    @property
    def max_force_n(self) -> float:
        """With ``along_normal``, the ``||F||`` (N) whose excess the law adds to ``F . n``."""
        return 2.0 * self.contact_force if self.max_force is None else float(self.max_force)

    @property
    def min_force_n(self) -> float:
        """The no-contact threshold of the law (N)."""
        return 0.5 * self.contact_force if self.min_force is None else float(self.min_force)

    @property
    def contact_threshold(self) -> float:
        """``||F||`` (N) at or above which a cycle counts as in contact in the result: 0.5 k_F."""
        return 0.5 * self.contact_force


# --------------------------------------------------------------------------------------- result
@dataclass
class WipingResult:
    """What :func:`wipe` did.

    Attributes:
        success: the run made contact and ended normally: ``passes`` passes done or
            ``duration`` reached. This is the controller's own view: it cannot tell a false
            contact (noise above the approach threshold) from a real one; the contact and
            force figures below, and with a ``truth`` the true ones, tell how well it wiped.
        reason: ``"completed"``, ``"duration"``, ``"no_contact"`` (the approach found nothing),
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


# --------------------------------------------------------------------------------------- kinematics
def cartesian_to_joints(robot: StretchDriver, status: RobotStatus, displacement: object) -> dict[str, float]:
    """Joint displacements of ``base_x``, ``lift``, ``arm`` that move the grasp centre by ``displacement``.

    ``displacement`` is in the base frame (m). Uses the pseudo-inverse of the grasp centre's
    linear Jacobian (columns base_x, lift, arm, rotated into the base frame); the wrist and the
    base rotation are held. At base_theta 0 and any wrist pose this is x -> base_x,
    z -> lift, -y -> arm.
    """
    dx = _vector("displacement", displacement)
    pose, jac = robot.kinematics.fk_and_jacobian(status, "grasp_center")
    cols = [JOINTS.index(j) for j in MOVED_JOINTS]
    j_base = pose.rotation @ jac[:3, cols]
    dq = np.linalg.pinv(j_base) @ dx
    return {j: float(v) for j, v in zip(MOVED_JOINTS, dq)}


class _BaseTared:
    """A base-frame source with a base-frame tare applied."""

    def __init__(self, source: WrenchSource, tare: Tare) -> None:
        self.source = source
        self.tare_state = tare

    def read(self) -> WrenchEstimate | None:
        est = self.source.read()
        return None if est is None else self.tare_state.apply(est)


class _Abort(Exception):
    """Internal: end the run with a result."""

    def __init__(self, reason: str, detail: str = "") -> None:
        super().__init__(detail)
        self.reason = reason
        self.detail = detail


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
        self.f_filt: np.ndarray | None = None
        self.f_filt_t = 0.0
        self.n_filt: np.ndarray | None = None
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
            raise _Abort(trip.reason, trip.detail)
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
        cfg, robot = self.cfg, self.robot
        self._sensor = sensor
        if cfg.wrist:
            for joint, value in cfg.wrist.items():
                robot.move_to(joint, value)
        self.wait_still(sensor, 10.0)  # the tare needs the robot at rest
        if isinstance(sensor, CompensatedWrench):
            if sensor.frame != "base":
                raise ValueError(f"a CompensatedWrench source must give frame 'base', got {sensor.frame!r}")
            if tare:
                self.tare(lambda n: sensor.tare(n, timeout=self.tare_timeout(n)))
            self.source = sensor
            return
        first = self.wait_first(sensor)
        if first.frame == "sensor":
            src = CompensatedWrench(sensor, robot, "base", gravity or GravityCompensation(robot.kinematics))
            if tare:
                self.tare(lambda n: src.tare(n, timeout=self.tare_timeout(n)))
            self.source = src
        elif first.frame == "base":
            if tare:
                samples: list[WrenchEstimate] = []
                self.tare(lambda n: samples.extend(collect_fresh(sensor, robot, n, self.tare_timeout(n))))
                self.source = _BaseTared(sensor, Tare.from_estimates(samples))
            else:
                self.source = sensor
        else:
            raise ValueError(f"the wrench source gives frame {first.frame!r}; expected 'sensor' or 'base'")

    def wait_still(self, sensor: WrenchSource, timeout: float) -> None:
        """Wait until the robot is at rest (before the tare), under the monitor (raw estimates)."""
        end = self.robot.now() + timeout
        while self.robot.get_status().is_moving():
            if self.robot.now() >= end:
                raise _Abort(EXCEPTION, f"the robot did not come to rest within {timeout} s")
            self.robot.sleep(self.cfg.period)
            trip = self.monitor.check(sensor.read())
            if trip is not None:
                raise _Abort(trip.reason, trip.detail)

    def wait_first(self, sensor: WrenchSource) -> WrenchEstimate:
        end = self.robot.now() + self.monitor.config.stale_timeout
        while True:
            est = sensor.read()
            if est is not None:
                return est
            if self.robot.now() >= end:
                raise _Abort(NO_ESTIMATE, "no estimate arrived before the start")
            self.robot.sleep(self.cfg.period / 4)

    def tare_timeout(self, n: int) -> float:
        """How long (s) a tare of ``n`` estimates may take: twice their time at the control rate
        (dropped frames), at least 2 s."""
        return max(2.0, 2.0 * n * self.cfg.period)

    def tare(self, fn: Callable[[int], object]) -> None:
        try:
            fn(self.cfg.tare_samples)
        except TimeoutError as exc:
            self.robot.stop()
            seen = self.monitor.received or self._sensor is not None and self._sensor.read() is not None
            raise _Abort(STALE_ESTIMATE if seen else NO_ESTIMATE, f"tare: {exc}") from None
        self.monitor.reset()
        self.next_tick = self.robot.now()

    def approach(self) -> tuple[float, np.ndarray]:
        """Move straight down until contact; return the contact height and the last normal.

        With ``approach_confirm``, a trip is confirmed at rest: the mean pressing force over
        that time must reach ``min_force``, else the descent goes on (a run of noise, not a
        touch)."""
        cfg, robot = self.cfg, self.robot
        status = robot.get_status()
        down = np.array([0.0, 0.0, -cfg.approach_travel])
        dq = cartesian_to_joints(robot, status, down)
        norm = float(np.linalg.norm(down))
        moves = []
        for joint, delta in dq.items():
            if abs(delta) < 1e-9:
                continue
            spec = robot.spec(joint)
            cur = status.position(joint)
            target = min(max(cur + delta, spec.lower), spec.upper)
            moves.append((joint, target, min(cfg.approach_speed * abs(delta) / norm, spec.max_speed)))
        for move in moves:
            robot.move_to(*move)
        start_z = self.grasp_position(status)[2]
        deadline = robot.now() + 1.5 * cfg.approach_travel / cfg.approach_speed + 1.0
        hits = 0
        while True:
            self.tick()
            est, status, is_new = self.read()
            pos = self.grasp_position(status)
            self.record(APPROACH, est, status, pos)
            if is_new and est is not None:
                f = self.filter(est)
                if self.pressing(f) > cfg.approach_force_n:
                    hits += 1
                    if hits >= cfg.approach_debounce:
                        robot.stop()
                        if cfg.approach_confirm <= 0 or self.confirm_contact():
                            return float(pos[2]), f / float(np.linalg.norm(f))
                        self.unconfirmed += 1
                        hits = 0
                        deadline += cfg.approach_confirm + 0.5
                        for move in moves:
                            robot.move_to(*move)
                else:
                    hits = 0
            travelled = start_z - pos[2]
            if travelled >= cfg.approach_travel - 1e-4 or robot.now() > deadline or (
                not status.is_moving() and travelled > 1e-3
            ):
                robot.stop()
                raise _Abort(NO_CONTACT, f"no contact above {cfg.approach_force_n} N within "
                                         f"{travelled:.3f} m of descent")

    def pressing(self, f: np.ndarray) -> float:
        """How hard the cloth presses in the approach (N): the force along the expected normal
        (``along_normal`` with a ``normal_prior``), the upward force (``approach_vertical``),
        else ``||F||``."""
        cfg = self.cfg
        if cfg.along_normal and cfg.normal_prior is not None:
            return float(f @ np.asarray(cfg.normal_prior))
        return float(f[2]) if cfg.approach_vertical else float(np.linalg.norm(f))

    def confirm_contact(self) -> bool:
        """At rest for ``approach_confirm`` s: does the mean pressing force of the new raw
        estimates reach ``min_force``? Frames right after the stop are skipped (the error that
        tripped the approach is correlated over ~0.2 s)."""
        cfg, robot = self.cfg, self.robot
        start = robot.now() + APPROACH_SETTLE
        end = start + cfg.approach_confirm
        values = []
        while robot.now() < end:
            self.tick()
            est, status, is_new = self.read()
            self.record(APPROACH, est, status, self.grasp_position(status))
            if is_new and est is not None:
                self.filter(est)
                if est.t >= start:
                    values.append(self.pressing(est.force))
        return bool(values) and float(np.mean(values)) >= cfg.min_force_n

    def filter(self, est: WrenchEstimate) -> np.ndarray:
        """First-order low-pass of the estimated force (base frame), time constant ``force_filter``."""
        f = est.force
        dt = max(est.t - self.f_filt_t, 0.0)
        self.f_filt = _low_pass(self.f_filt, f, dt, self.cfg.force_filter)
        if self.cfg.normal_filter is not None:
            self.n_filt = _low_pass(self.n_filt, f, dt, self.cfg.normal_filter)
        self.f_filt_t = est.t
        return self.f_filt.copy()

    def normal(self) -> np.ndarray | None:
        """The surface normal the law steps along: None (the filtered force's own direction, the
        paper's law), or the more slowly filtered force (``normal_filter``), without its part
        along the wiping direction when ``normal_across_path`` (the surface is parallel to the
        path: what F shows along it is friction and noise)."""
        cfg = self.cfg
        if cfg.normal_filter is None and not cfg.normal_across_path:
            return None
        n = (self.n_filt if cfg.normal_filter is not None else self.f_filt)
        if n is None:
            return None
        n = n.copy()
        if cfg.normal_prior is not None:
            n = n + cfg.prior_weight * np.asarray(cfg.normal_prior)
        if cfg.normal_across_path:
            n = n - float(n @ self.direction) * self.direction
        return n if numeric.norm(n) > 1e-6 else None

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
            self.law_numbers = (float(cfg.contact_force), float(cfg.gain), float(cfg.step), float(cfg.min_force_n), cap,
                                cap if cfg.search_step is None else float(cfg.search_step),
                                None if cfg.max_force_n is None else float(cfg.max_force_n))
        k, g, s, fmin, cap, search, cap_f = self.law_numbers
        normal = self.normal()
        return _wiping_step(
            force, k, _unit("direction", self.direction), g, s, fmin, cap, search, float(integral), _TAPER_ANGLE,
            None if last_normal is None else _unit("last_normal", last_normal),
            None if normal is None else _unit("normal", normal), cfg.along_normal, cap_f,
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
                integral = float(np.clip(integral + cfg.integral_gain * (mag - cfg.contact_force), -cfg.step, cfg.step))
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
       a base-frame tare. ``tare=False`` skips it. No fresh estimate for the tare: ``stale_estimate``.
    2. Approach: straight down at ``approach_speed`` until ``||F||`` > ``approach_force`` on
       ``approach_debounce`` consecutive estimates; none within ``approach_travel``: the result
       has ``success=False``, reason ``"no_contact"``.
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
    d = _vector("direction", direction)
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
    except _Abort as stop:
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
