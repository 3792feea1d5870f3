"""The wipe's force loop (:class:`ForceLoop`): the low-passed force, the surface normal the law
steps along, the gains scaled for the measured delay, the integral term, and one law step
(:func:`~controllers.wiping_law.wiping_step`) per new estimate."""

from __future__ import annotations

import numpy as np

from robot_io import WrenchEstimate
from robot_io.util import numeric

from .delay import delay_gain_scale
from .guarded_speed import DEFAULT_SENSOR_LATENCY
from .low_pass import LowPass
from .safety import SafetyMonitor
from .vectors import unit
from .wiping_config import WipingConfig
from .wiping_law import TAPER_ANGLE, WipingStep, _wiping_step, wiping_step


class ForceLoop:
    """The state of the law between estimates: the force and normal filters, the last normal
    seen in contact and the integral term (m, along the normal)."""

    def __init__(self, cfg: WipingConfig, monitor: SafetyMonitor) -> None:
        self.cfg = cfg
        self.monitor = monitor
        self.f_lp = LowPass(cfg.force_filter)
        self.n_lp = LowPass(cfg.normal_filter) if cfg.normal_filter is not None else None
        self.last_normal: np.ndarray | None = None
        self.integral = 0.0
        self._gain_scale: float | None = None  # set on first use, after the tare measured the delay
        self._numbers: tuple | None = None  # the config's numbers for the law, once checked

    def filter(self, est: WrenchEstimate) -> np.ndarray:
        """First-order low-pass of the estimated force (base frame), time constant
        ``force_filter``; steps the normal's slower filter (``normal_filter``) too. Every new
        estimate goes through it, the approach's included, so the wipe starts on its state."""
        if self.n_lp is not None:
            self.n_lp(est)
        return self.f_lp(est)

    def normal(self, direction: np.ndarray) -> np.ndarray | None:
        """The surface normal the law steps along: None (the filtered force's own direction, the
        paper's law), or the more slowly filtered force (``normal_filter``) plus the weighted
        ``normal_prior``, without its part along the wiping ``direction`` when
        ``normal_across_path`` (the surface is parallel to the path: what F shows along it is
        friction and noise)."""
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
            n = n - float(n @ direction) * direction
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

    def step(self, force: np.ndarray, direction: np.ndarray) -> WipingStep:
        """:func:`~controllers.wiping_law.wiping_step` on the filtered ``force`` (finite: the
        monitor passed its estimate) toward ``direction``, with the loop's last normal and
        integral; the config's numbers are checked on the first call only."""
        cfg = self.cfg
        if self._numbers is None:
            # wiping_step's checks of the config's numbers (it checks them on every call)
            probe = np.array([0.0, 0.0, 1.0])
            wiping_step(probe, cfg.contact_force, probe, gain=cfg.gain, step=cfg.step, min_force=cfg.min_force_n,
                        max_normal_step=cfg.max_normal_step, search_step=cfg.search_step, max_force=cfg.max_force_n)
            cap = float(cfg.max_normal_step)
            self._numbers = (float(cfg.contact_force), float(cfg.gain) * self.gain_scale(), float(cfg.step),
                             float(cfg.min_force_n), cap,
                             cap if cfg.search_step is None else float(cfg.search_step),
                             None if cfg.max_force_n is None else float(cfg.max_force_n))
        k, g, s, fmin, cap, search, cap_f = self._numbers
        normal = self.normal(direction)
        last = self.last_normal
        return _wiping_step(
            force, k, unit("direction", direction), g, s, fmin, cap, search, float(self.integral), TAPER_ANGLE,
            None if last is None else unit("last_normal", last),
            None if normal is None else unit("normal", normal), cfg.along_normal, cap_f,
        )

    def update(self, step: WipingStep, magnitude: float) -> None:
        """After a cycle's ``step`` (the one commanded), whose estimate's force measure was
        ``magnitude`` (N): in contact, keep its normal and add ``integral_gain`` (scaled like
        the gain) times the force error to the integral term, bounded by the tangential
        ``step`` (anti-windup); out of contact both stay frozen."""
        if not step.in_contact:
            return
        cfg = self.cfg
        self.last_normal = step.normal
        self.integral = float(np.clip(self.integral + cfg.integral_gain * self.gain_scale()
                                      * (magnitude - cfg.contact_force), -cfg.step, cfg.step))


__all__ = ["ForceLoop"]
