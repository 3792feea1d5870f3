"""The cleaning skill's settings, in one typed config: :class:`CleaningConfig`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from controllers import WipingConfig
from controllers.wiping_config import LimbWipingConfig
from robot_io.util.config import ConfigBase, ConfigError, check_fields

from .wipe_plan import CLOTH_RADIUS_M


@dataclass(frozen=True)
class CleaningConfig(ConfigBase):
    """Settings of :func:`skills.clean_limb` (SI units: m, s), loadable from YAML
    (:meth:`from_yaml`; ``wiping`` as a mapping takes :class:`LimbWipingConfig`'s defaults for
    what it leaves out). The measurements behind the tuned ones are in ``docs/controllers.md``.

    Attributes:
        wiping: the wiper's settings for each line (default :class:`LimbWipingConfig`: one pass
            per line, a smoothed normal across the path, the force regulated along it). The
            skill's ``contact_force`` argument replaces its ``contact_force``; per line the skill
            sets ``normal_prior`` (the line's normal, with ``along_normal``), ``edge_after``
            (``edge_after_fraction`` of a line of known length) and scales ``approach_confirm``
            and ``tare_samples`` with the noise its tare measured.
        hover: height (m) of the cloth's lowest point above each line's start before it is
            lowered onto the limb.
        min_hover: the lowest hover (m) where the lift cannot reach ``hover``; lower still, the
            line is ``"out_of_reach"`` before the cloth moves across to it.
        max_retries: how often a line that reversed before covering ``min_wiped`` of its length
            is resumed from where it stopped.
        min_wiped: the fraction of each line's length (lines of known length) the cloth must
            have travelled along it for the run to succeed, in [0, 1].
        edge_after_fraction: a line's pass may reverse at the limb's end (the wiper's
            ``edge_angle`` rule) only after this fraction of its planned length, in [0, 1]: the
            noise leans the estimate past the rule early.
        approach_confirm_max: the longest (s) a line's approach confirmation at rest is made for
            a noisy estimate: ``wiping.approach_confirm`` times ``(noise / 3 N)²``
            (:meth:`~skills.common.SkillContext.averaging_time`; about 3.5 s at twice the
            paper's error).
        clear_lift: the lowest lift height (m) while repositioning between lines. The default
            clears the bed, the blanket and the limbs of the simulated default scene: a
            simulator figure, to set for the bed and the limb at hand; a line start higher
            than it raises it to that start plus ``clear_margin``.
        clear_margin: height (m) over the next line's start at which the cloth crosses to it.
        reach_tolerance: how far (m) past the arm's or the base's limit a line's start may lie
            and still be wiped, from the limit (that much off the line); farther,
            ``"out_of_reach"``.
        cloth_reach: how far the cloth reaches below the grasp centre (m): a plan's lines lie on
            the limb's surface, and the cloth's lowest point hovers ``hover`` above them. The
            default is a folded cloth in the Stretch's fingertips
            (:data:`~skills.wipe_plan.CLOTH_RADIUS_M`); measure the cloth at hand.
    """

    wiping: WipingConfig = field(default_factory=LimbWipingConfig)
    hover: float = 0.05
    min_hover: float = 0.015
    max_retries: int = 2
    min_wiped: float = 0.8
    edge_after_fraction: float = 0.8
    approach_confirm_max: float = 5.0
    clear_lift: float = 1.0
    clear_margin: float = 0.05
    reach_tolerance: float = 0.01
    cloth_reach: float = CLOTH_RADIUS_M

    def __post_init__(self) -> None:
        if isinstance(self.wiping, Mapping):  # the limb's defaults for what a file leaves out
            try:
                object.__setattr__(self, "wiping", LimbWipingConfig.from_dict(self.wiping))
            except ConfigError as exc:
                raise ConfigError(f"CleaningConfig.wiping: {exc}") from None
        check_fields(self)
        o = "CleaningConfig"
        for name in ("hover", "min_hover", "approach_confirm_max", "clear_lift"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{o}.{name} must be positive (m or s), got {getattr(self, name)!r}")
        for name in ("clear_margin", "reach_tolerance", "cloth_reach"):
            if getattr(self, name) < 0:
                raise ValueError(f"{o}.{name} must be non-negative (m), got {getattr(self, name)!r}")
        if self.max_retries < 0:
            raise ValueError(f"{o}.max_retries must be >= 0, got {self.max_retries}")
        for name in ("min_wiped", "edge_after_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{o}.{name} must be a fraction in [0, 1], got {getattr(self, name):g}")


__all__ = ["CleaningConfig"]
