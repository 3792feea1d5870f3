"""The paper's wiping law ("Cleaning a Manikin's Forearm and Leg", Eq. 1), with units.

::

    X_{t+1} = X_t + (||F|| - k_F) F/||F|| + d - proj_F(d)

moves the gripper along the estimated force ``F`` (taken as the surface normal) to hold the
force magnitude at ``k_F``, and tangentially toward the wiping direction ``d``. The paper's
equation has no units on its terms; :func:`wiping_step` gives them: an admittance ``gain``
(m/N) on the normal term, capped at ``max_normal_step`` (m), and a tangential ``step`` (m) of
fixed length. ``F`` is the force the surface applies to the gripper, so it points away from
the surface: pressing harder than ``k_F`` steps away, lighter steps toward it. The integral
term and the smoothed normal the controller adds are arguments here; why it needs them:
:class:`~controllers.wiping_config.WipingConfig` and ``docs/controllers.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_io.util import numeric
from robot_io.util.validation import check_number

from .vectors import check_vector, unit

#: The law's default taper angle (rad).
TAPER_ANGLE = math.radians(10.0)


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
    taper_angle: float = TAPER_ANGLE,
    normal: object | None = None,
    along_normal: bool = False,
    max_force: float | None = None,
) -> WipingStep:
    """The paper's wiping law for one estimate: the Cartesian displacement of the gripper (m).

    ``dX = (clip(gain (||F|| - k_F), ±max_normal_step) + integral) n + step * unit(d - (d.n) n)`` with
    ``n = F / ||F||``. The tangential part has length ``step``, or is zero when ``d`` is
    parallel to ``n``. The controller's values of ``gain``, ``step``, ``min_force`` and the
    others, and why, are in :class:`~controllers.wiping_config.WipingConfig`.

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
    f = check_vector("force", force, (3, 6))
    d = check_vector("direction", direction)
    k = check_number("contact_force", contact_force, positive=True)
    g = check_number("gain", gain, nonneg=True)
    s = check_number("step", step, nonneg=True)
    fmin = check_number("min_force", min_force, nonneg=True)
    cap = check_number("max_normal_step", max_normal_step, positive=True)
    search = cap if search_step is None else check_number("search_step", search_step, nonneg=True)
    integral = check_number("integral", integral)
    taper_angle = check_number("taper_angle", taper_angle, nonneg=True)
    if taper_angle >= math.pi / 2:
        raise ValueError(f"taper_angle must be below pi/2 rad, got {taper_angle}")
    d = unit("direction", d)
    last = None if last_normal is None else unit("last_normal", check_vector("last_normal", last_normal))
    given = None if normal is None else unit("normal", check_vector("normal", normal))
    cap_f = None if max_force is None else check_number("max_force", max_force, positive=True)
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



__all__ = ["TAPER_ANGLE", "WipingStep", "wiping_step"]
