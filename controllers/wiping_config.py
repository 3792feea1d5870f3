"""The wiping controller's settings: :class:`WipingConfig` (the paper's law by default), and
:class:`LimbWipingConfig`, the same settings with the defaults for one pass along a limb."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.config import ConfigBase, check_fields

from .frames import TARE_SAMPLES
from .retreat import DEFAULT_BACKOFF_M
from .vectors import unit


@dataclass(frozen=True)
class WipingConfig(ConfigBase):
    """Settings of :func:`~controllers.wiping.wipe` (SI units: N, m, s, rad; positions in the base frame).

    Each default's why in a line or two; the measurements behind them (simulated forearm,
    default sensor, 6 seeds, 4 passes, one default changed at a time) are in
    ``docs/controllers.md`` with the benchmark that gives each (mostly
    ``benchmarks/bench_wiping.py``). The force loop's numbers (``step``, ``gain``,
    ``max_normal_step``, ``integral_gain``, ``approach_speed``) were tuned against the simulated
    skin (1,500 N/m per contact sphere, friction 0.4 with the cloth: ``SceneConfig``) and the
    simulated sensor's error and delay: simulator figures, to tune again on a real limb or
    manikin and sensor.

    - ``contact_force`` 5 N: the paper's ``k_F``. ``approach_force`` (None: ``contact_force``)
      ends the approach once the filtered ``||F||`` (or the upward force,
      ``approach_vertical``) exceeds it on ``approach_debounce`` (3) consecutive estimates.
    - ``approach_confirm`` (0: off; 1 s in :class:`LimbWipingConfig`): after the stop, stand still,
      skip 0.2 s and average the pressing force this long; under ``min_force`` the stop was
      noise and the descent goes on (at twice the paper's error stops in the air were common).
    - ``step`` 0.75 mm per estimate (2.25 cm/s at 30 Hz): friction (0.4) lifts the cloth by
      ~0.4 of each tangential step, which the force loop must undo through the latency;
      faster lost contact on the simulated forearm.
    - ``gain`` 0.2 mm/N, ``max_normal_step`` 1 mm: a third of the simulated skin's compliance is
      stable with 2 frames of latency; the cap bounds what one noisy estimate can do.
    - ``integral_gain`` 0.01 mm/N per estimate: removes the proportional law's steady deficit
      from the friction tilt (~1.5 N on the simulated forearm); bounded by ``step``, frozen out
      of contact; 0: the paper's law.
    - ``delay_scaled_gain`` True: with estimates later than the 2 frames the gains were tuned
      at (the delay the tare measured), both gains shrink by
      :func:`~controllers.delay.delay_gain_scale` so the force loop stays as far from
      oscillating (``docs/controllers.md``); False: the gains as given at any delay.
    - ``force_filter`` 0.05 s: first-order low-pass of the force before the law (0: none);
      longer lags, none lets noise read as contact.
    - ``normal_filter`` (None: the force's own direction, the paper's law), ``normal_across_path``,
      ``approach_vertical``: a slower low-pass of ``F`` for the normal, without its part along
      the path, and an approach ended on the upward force; :class:`LimbWipingConfig` uses them
      (one pass per line along a limb); back and forth over a limb's ends they lag, so not the default.
    - ``normal_prior`` (None), ``prior_weight`` 5 N, ``along_normal`` False: the expected normal
      (base frame) added with the weight of a ``prior_weight`` force to the smoothed normal;
      ``along_normal`` regulates and judges contact on ``F . n`` (zero-mean off the surface)
      instead of ``||F||`` (noise alone gives it a positive mean); the approach then ends on ``F . normal_prior``.
    - ``max_force`` (None: 2 ``contact_force``): with ``along_normal``, what ``||F||`` exceeds it
      by is added to ``F . n``, so a surface turning away from the normal cannot reach the force limit.
    - ``edge_after`` 0 m: the ``edge_angle`` rule is armed only after this much travel along
      ``d`` (and ``stall_distance``); :func:`skills.clean_limb` sets 80 % of a planned line.
    - ``min_force`` (None: 0.5 ``contact_force``): below it ``F`` is mostly noise; the law
      searches along the last normal by ``search_step`` (0.5 mm). The result's "in contact" uses 0.5 ``k_F``.
    - ``edge_angle`` 20 deg (None: off): reverse when the estimated normal leans toward ``d``
      by more than this on 2 estimates, or contact is lost while it leaned: the end of the limb.
    - ``min_z`` None: the paper's minimum height as a backstop, the height at first contact
      minus ``max_drop`` (3 cm); give ``min_z`` (base frame, m) to fix it. Never commanded below.
    - ``no_contact_timeout`` 3 s: the paper. ``stall_distance`` 1 cm: a pass that progressed
      less along ``d`` in that time reverses too.
    - ``max_pass_length`` 0.45 m: a backstop behind the other rules, longer than the limbs a
      pass runs along (an adult's forearm, elbow to wrist, is about 0.25 m; the simulated
      thigh is 0.40 m, an adult's about as long), so a limb's end reverses a pass first; set it
      for a longer surface.
    - ``passes`` 4 (two back-and-forths), ``duration`` 120 s, ``period`` 1/30 s: the gripper
      camera's rate (:data:`robot_io.specs.CAMERA_RATE_HZ`), one law step per new estimate.
    - ``approach_speed`` 1.5 cm/s: ~0.2 s from touch to stop (debounce, 2 frames of delay,
      braking); ``approach_travel`` 0.30 m: from a few centimetres above a limb on a bed, the
      bed is reached well before.
    - ``joint_margin`` 1 cm: a pass reverses before ``lift`` or ``arm`` comes this close to a
      soft limit, and they are not commanded closer.
    - ``retract`` 3 cm: lift the cloth off after a run that ended normally (0: stay).
    - ``backoff`` 3 cm: after a sensor fault, the force limit, an exception or a driver error,
      lift the cloth this far without trusting the estimate (:func:`~controllers.retreat.back_off`; 0: stop only).
    - ``wrist``: wrist joint positions to move to before the tare (None: keep); held during the run.
    - ``tare_samples`` 60 (2 s at 30 Hz, :data:`controllers.frames.TARE_SAMPLES`): the tare's
      error stays in every later reading; its wait: :func:`controllers.runtime.tare_timeout`.
    """

    contact_force: float = 5.0
    approach_force: float | None = None
    approach_debounce: int = 3
    approach_confirm: float = 0.0
    gain: float = 0.0002
    step: float = 0.00075
    max_normal_step: float = 0.001
    integral_gain: float = 0.00001
    delay_scaled_gain: bool = True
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
    period: float = 1.0 / CAMERA_RATE_HZ
    approach_speed: float = 0.015
    approach_travel: float = 0.30
    joint_margin: float = 0.01
    retract: float = 0.03
    backoff: float = DEFAULT_BACKOFF_M
    wrist: Mapping[str, float] | None = None
    tare_samples: int = TARE_SAMPLES

    def __post_init__(self) -> None:
        check_fields(self)
        o = type(self).__name__
        positive = ("contact_force", "gain", "max_normal_step", "search_step", "max_drop", "no_contact_timeout",
                    "stall_distance",
                    "duration", "period", "approach_speed", "approach_travel", "max_pass_length")
        nonneg = ("step", "joint_margin", "retract", "backoff", "integral_gain", "force_filter", "prior_weight",
                  "approach_confirm", "edge_after")
        if self.normal_filter is not None and self.normal_filter < 0:
            raise ValueError(f"{o}.normal_filter must be non-negative, got {float(self.normal_filter)}")
        if self.normal_prior is not None:
            prior = np.asarray(self.normal_prior, dtype=np.float64)
            object.__setattr__(self, "normal_prior", tuple(float(x) for x in unit(f"{o}.normal_prior", prior)))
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




@dataclass(frozen=True)
class LimbWipingConfig(WipingConfig):
    """:class:`WipingConfig` with the defaults for wiping along a limb, one pass per line
    (:func:`skills.clean_limb` wipes a limb line by line): a normal smoothed over 0.5 s and
    taken across the path, the force regulated along it (``along_normal``: noise alone reads
    as contact on ``||F||``), a vertical approach at 0.75 cm/s confirmed at rest for 1 s, the
    force low-passed over 0.1 s. The slower approach keeps a stiff limb's stop force under the
    force limit, the confirmation keeps runs of noise from stopping it in the air (figures:
    ``docs/controllers.md``, ``benchmarks/bench_scenes.py``). Any field can still be given; a
    YAML file or mapping takes these defaults for what it leaves out."""

    passes: int = 1
    force_filter: float = 0.1
    normal_filter: float | None = 0.5
    normal_across_path: bool = True
    approach_vertical: bool = True
    approach_speed: float = 0.0075
    along_normal: bool = True
    approach_confirm: float = 1.0


__all__ = ["LimbWipingConfig", "WipingConfig"]
