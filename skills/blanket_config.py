"""The fabric skills' settings: :class:`GraspConfig` for :func:`skills.grasp_blanket`,
:class:`CoverConfig` for :func:`skills.cover_manikin`.

Each setting's why in short; the measurements behind them are in ``docs/controllers.md``. The
force thresholds (the paper's 3 N and 2.5 N) are the skills' own arguments, not settings here.
"""

from __future__ import annotations

from dataclasses import dataclass

from controllers import GuardedMoveConfig, SlowDown, StopCondition
from controllers.stop_condition import DEFAULT_DEBOUNCE
from robot_io.util.config import ConfigBase, check_fields


def _check(owner: object, positive: tuple[str, ...] = (), nonneg: tuple[str, ...] = (),
           counts: dict[str, int] | None = None) -> None:
    """ValueError naming the field unless each of ``positive`` is > 0, each of ``nonneg`` >= 0
    and each of ``counts`` at least its minimum."""
    o = type(owner).__name__
    for name in positive:
        if not getattr(owner, name) > 0:
            raise ValueError(f"{o}.{name} must be positive, got {getattr(owner, name)!r}")
    for name in nonneg:
        if getattr(owner, name) < 0:
            raise ValueError(f"{o}.{name} must be non-negative, got {getattr(owner, name)!r}")
    for name, least in (counts or {}).items():
        if getattr(owner, name) < least:
            raise ValueError(f"{o}.{name} must be an int >= {least}, got {getattr(owner, name)!r}")


@dataclass(frozen=True)
class GraspConfig(ConfigBase):
    """Settings of :func:`skills.grasp_blanket` (SI units: m, s, N).

    Attributes:
        speed: descent speed of the lift (m/s, > 0; the skill moves down) until the force
            starts to rise. 2 cm/s: the force at rest is the surface's stiffness times the
            travel past the touch, which the speed at the touch sets; with :attr:`slow_down`
            the peak true force stays under the 25 N limit from 200 to 4,000 N/m per contact
            sphere.
        slow_down: the descent slows to 0.75 cm/s once the vertical force passes 2 N on two
            new estimates (a ``speed`` at or below its speed descends at ``speed`` all the way).
        max_travel: longest descent (m); no contact within it fails with ``"no_contact"``.
        timeout: longest descent time (s): noise that trips the slow-down in free air makes
            the descent from 12 cm above the blanket about 21 s long at the paper's error.
        lift_height: how far to lift the blanket after closing (m); the lift must have that
            much room above its start height.
        relieve: how far the lift backs off after the confirmed contact, before closing (m).
            The descent comes to rest past the first touch (estimate latency, debounce and
            braking), pressing the fingertips in with more than the threshold; backing off 6 mm
            leaves them on or just above the blanket, as a person would ease off before pinching.
        debounce: consecutive new estimates over the threshold that stop the descent.
        empty_closed_aperture_m: the aperture (m) the closed gripper reports when empty; a
            larger one after closing means the blanket is between the fingers.
        confirm_s: how long (s) the gripper stands still after the descent stops, to confirm
            the contact (:func:`controllers.hold_still.hold_still`): the mean vertical force of
            the estimates meanwhile must reach :attr:`confirm_fraction` of the threshold, else
            the stop was noise and the descent resumes at the slow speed (at most
            :attr:`max_false_trips` times; ``metrics["false_trips"]``). 0: no confirmation, the
            first stop counts. None: :attr:`confirm_base_s` at the paper's error, longer for a
            noisier estimate, as the noise the tare measured needs (at most
            :attr:`confirm_max_s`; :meth:`~skills.common.SkillContext.averaging_time`, about
            3.5 s at twice the error; ``metrics["confirm_s"]``).
        confirm_base_s: the confirmation's time at the paper's error (s): 1 s, scaled by the
            noise to 3.5 s at twice that error, grasps 10 of 10 there, where 0.5 s scaled
            (1.7-1.9 s) reads 3.0-4.3 N in the air and closes on nothing in 3 of 10
            (``vfts-robustness``, seed 0).
        confirm_max_s: the longest confirmation for a noisy estimate (s).
        confirm_settle_s: time skipped before the confirmation's average (s): the error that
            tripped the stop is correlated over 0.2 s.
        confirm_fraction: the share of the threshold the mean at rest must reach (1: the
            threshold itself; at rest on the blanket the fingertips press with more).
        max_false_trips: unconfirmed stops after which the grasp gives up
            (``unconfirmed_contact``): at twice the paper's error up to 8 occur on the way down.

    Raises:
        ValueError, TypeError: a bad value or type, naming the field.
    """

    speed: float = 0.02
    slow_down: SlowDown = SlowDown(threshold=2.0, speed=0.0075, debounce=2)
    max_travel: float = 0.30
    timeout: float = 45.0
    lift_height: float = 0.10
    relieve: float = 0.006
    debounce: int = DEFAULT_DEBOUNCE
    empty_closed_aperture_m: float = 0.0
    confirm_s: float | None = None
    confirm_base_s: float = 1.0
    confirm_max_s: float = 5.0
    confirm_settle_s: float = 0.3
    confirm_fraction: float = 1.0
    max_false_trips: int = 12

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.speed > 0:
            raise ValueError(f"GraspConfig.speed must be > 0 m/s (the skill chooses the direction), got {self.speed:g}")
        _check(self, positive=("max_travel", "timeout", "lift_height", "confirm_base_s", "confirm_fraction"),
               nonneg=("relieve", "empty_closed_aperture_m", "confirm_settle_s"),
               counts={"debounce": 1, "max_false_trips": 0})
        if self.confirm_s is not None and self.confirm_s < 0:
            raise ValueError(f"GraspConfig.confirm_s must be non-negative (or None), got {self.confirm_s!r}")
        if self.confirm_max_s < self.confirm_base_s:
            raise ValueError(f"GraspConfig.confirm_max_s ({self.confirm_max_s:g} s) must be at least "
                             f"confirm_base_s ({self.confirm_base_s:g} s)")


@dataclass(frozen=True)
class CoverConfig(ConfigBase):
    """Settings of :func:`skills.cover_manikin` (SI units: m, s, N).

    Attributes:
        speed: base speed (m/s, > 0; the base drives forward).
        max_travel: longest drive (m); reaching it fails with ``"no_contact"`` (never taut).
        timeout: longest drive time (s).
        lower_by: how far at most the lift lowers the blanket before opening (m); the lowering
            is guarded and stops earlier when the fingertips meet the mattress or the manikin.
        debounce: consecutive new estimates over the threshold that stop the pull: 8, since the
            pull builds slowly as the blanket tautens (10 of 10 covers at the paper's error
            where the guarded move's 5 stopped one pull early on noise).
        empty_closed_aperture_m: as in :class:`GraspConfig`: a gripper that is not closed on
            something at the start fails with ``"not_holding_blanket"`` before anything moves.
        probe_travel: the first part of the drive (m) that measures the blanket's sliding drag
            (the lower mean of its last two quarters); the pull then stops at the threshold
            over that drag, since a heavy or grippy blanket drags with more than the paper's
            2.5 N (2 kg at a friction of 0.7: about 4 N).
        probe_pull: the pull (N) that stops the probe: a blanket already taut (or the
            threshold, if higher).
        pull_slow_margin: the pull slows within this much (N) of its stop, on
            :attr:`pull_slow_debounce` new estimates, to :attr:`pull_slow_speed` (m/s): a heavy
            blanket is a stiff tether (300 N/m per kg in the simulator), and at 5 cm/s a 2.2 kg
            blanket reaches the 25 N limit in the debounce and latency (0.33 s).
        pull_slow_speed: see :attr:`pull_slow_margin` (m/s, > 0).
        pull_slow_debounce: see :attr:`pull_slow_margin` (int >= 1).
        lower_speed: the lowering before the release (m/s, > 0): 1 cm/s, at which a 0.70 m bed
            of 3,000 N/m is met with 16 N noiseless (28 N at 2 cm/s); an early stop only
            releases a little higher.
        lower_timeout: longest lowering (s).
        lower_slow_down: the lowering slows to 0.4 cm/s once the force passes 2 N up.
        lower_stop: the lowering stops at 4 N up (base +z) on 2 new estimates.

    Raises:
        ValueError, TypeError: a bad value or type, naming the field.
    """

    speed: float = 0.05
    max_travel: float = 1.2
    timeout: float = 60.0
    lower_by: float = 0.08
    debounce: int = 8
    empty_closed_aperture_m: float = 0.0
    probe_travel: float = 0.06
    probe_pull: float = 8.0
    pull_slow_margin: float = 1.0
    pull_slow_speed: float = 0.02
    pull_slow_debounce: int = 3
    lower_speed: float = 0.01
    lower_timeout: float = 9.0
    lower_slow_down: SlowDown | None = SlowDown(threshold=2.0, speed=0.004, debounce=2)
    lower_stop: StopCondition = StopCondition(force_axis="z", force_sign=1, force_threshold=4.0, debounce=2)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.speed > 0:
            raise ValueError(f"CoverConfig.speed must be > 0 m/s (the skill chooses the direction), got {self.speed:g}")
        _check(self, positive=("max_travel", "timeout", "lower_by", "probe_travel", "probe_pull", "pull_slow_margin",
                               "pull_slow_speed", "lower_speed", "lower_timeout"),
               nonneg=("empty_closed_aperture_m",), counts={"debounce": 1, "pull_slow_debounce": 1})
        try:
            self.lowering()
        except ValueError as exc:
            raise ValueError(f"CoverConfig.lower_slow_down: {exc}") from None

    def lowering(self, backoff: float | None = None) -> GuardedMoveConfig:
        """The lowering's guarded move (down at :attr:`lower_speed`), backing off by ``backoff``
        (m; None: not at all) after a failure."""
        return GuardedMoveConfig(speed=-self.lower_speed, stop=self.lower_stop, slow_down=self.lower_slow_down,
                                 backoff=backoff)


__all__ = ["CoverConfig", "GraspConfig"]
