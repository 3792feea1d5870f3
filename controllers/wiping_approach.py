"""The wipe's approach (:class:`Approach`): straight down until contact, a
:func:`~controllers.guarded.guarded_move` judged on the low-passed force
(:func:`approach_condition`), each stop confirmed at rest when ``approach_confirm`` asks."""

from __future__ import annotations

import math

import numpy as np

from robot_io import WrenchEstimate

from .guarded import guarded_move
from .guarded_config import GuardedMoveConfig
from .guarded_result import MoveEnd
from .hold_still import hold_still
from .runtime import ControlAbort
from .safety import SafetyTrip
from .stop_condition import StopCondition
from .wiping_config import WipingConfig
from .wiping_cycle import WipeCycle
from .wiping_force import ForceLoop
from .wiping_result import APPROACH, NO_CONTACT

#: Time (s) skipped after the approach stops before its confirmation averages: the estimate's
#: error that tripped it is correlated over about this long. 0.2 s is the simulated sensor's
#: ``correlation_time`` (:class:`robot_io.sim.SimSensorConfig`); for a real sensor measure the
#: correlation time of its error at rest.
APPROACH_SETTLE = 0.2


def approach_condition(cfg: WipingConfig) -> StopCondition:
    """The approach's stop condition: the force along the expected normal (``along_normal``
    with a ``normal_prior``), the upward force (``approach_vertical``), else ``||F||``, over
    ``approach_force`` (N) on ``approach_debounce`` consecutive new estimates."""
    n, debounce = cfg.approach_force_n, cfg.approach_debounce
    if cfg.along_normal and cfg.normal_prior is not None:
        return StopCondition(force_direction=cfg.normal_prior, force_threshold=n, debounce=debounce)
    if cfg.approach_vertical:
        return StopCondition(force_axis="z", force_threshold=n, debounce=debounce)
    return StopCondition(magnitude_threshold=n, debounce=debounce)


class Approach:
    """The descent of one wipe, on its cycle and force loop (whose filter state the wipe
    carries on). :attr:`unconfirmed` counts the stops the mean at rest did not confirm."""

    def __init__(self, cycle: WipeCycle, force: ForceLoop) -> None:
        self.cycle = cycle
        self.force = force
        self.cfg = cycle.cfg
        self.stop = approach_condition(cycle.cfg)
        self.unconfirmed = 0

    def run(self) -> tuple[float, np.ndarray]:
        """Move straight down until contact; return the contact height (m, base z of the grasp
        centre at the trip) and the normal (the filtered force's direction at the trip).

        The descent is a :func:`~controllers.guarded.guarded_move` along base -z at
        ``approach_speed`` under the wipe's monitor, its stop condition
        (:func:`approach_condition`) judged on the low-passed force. With ``approach_confirm``,
        a trip is confirmed at rest: the mean pressing force over that time must reach
        ``min_force``, else the descent goes on (a run of noise, not a touch) with the travel
        and time it has left. Raises :class:`~controllers.runtime.ControlAbort` with
        ``"no_contact"`` when none is found within ``approach_travel``."""
        cfg, cycle = self.cfg, self.cycle
        robot = cycle.robot
        start_z = float(cycle.grasp_position(robot.get_status())[2])
        deadline = robot.now() + 1.5 * cfg.approach_travel / cfg.approach_speed + 1.0
        while True:
            seg_z = float(cycle.grasp_position(robot.get_status())[2])
            travelled = start_z - seg_z
            left, time_left = cfg.approach_travel - travelled, deadline - robot.now()
            if left <= 1e-4 or time_left <= 0:
                raise ControlAbort(NO_CONTACT, f"no contact above {cfg.approach_force_n} N within "
                                               f"{travelled:.3f} m of descent")
            descent = GuardedMoveConfig(speed=cfg.approach_speed, stop=self.stop, period=cfg.period, backoff=None)
            res = guarded_move(robot, cycle.source, descent, direction=(0.0, 0.0, -1.0), max_travel=left,
                               timeout=time_left, monitor=cycle.monitor, force_filter=self.force.filter,
                               reset_monitor=False,
                               on_cycle=lambda status, est: cycle.record(APPROACH, est, cycle.grasp_position(status)))
            cycle.restart_ticks()
            if not res.contact:
                self._failed(res.stop_reason, res.error, start_z)
            trip_f = np.asarray(res.trip_force, dtype=float)
            if cfg.approach_confirm <= 0 or self._confirmed():
                return seg_z - float(res.travel_at_trip or 0.0), trip_f / float(np.linalg.norm(trip_f))
            self.unconfirmed += 1
            deadline += cfg.approach_confirm + 0.5

    def _failed(self, reason: str, error: str | None, start_z: float) -> None:
        """End the wipe for an approach that stopped without a contact (raises ControlAbort)."""
        cycle = self.cycle
        if reason in (MoveEnd.MAX_TRAVEL, MoveEnd.TIMEOUT, MoveEnd.TRAVEL_END):
            travelled = start_z - float(cycle.grasp_position(cycle.robot.get_status())[2])
            raise ControlAbort(NO_CONTACT, f"no contact above {self.cfg.approach_force_n} N within "
                                           f"{travelled:.3f} m of descent ({reason})")
        trip = cycle.monitor.trip
        detail = error if error is not None else (trip.detail if trip is not None else "")
        if trip is None:
            cycle.monitor.trip = SafetyTrip(reason, detail, math.nan)
        raise ControlAbort(reason, detail)

    def _confirmed(self) -> bool:
        """At rest for ``approach_confirm`` s (:func:`~controllers.hold_still.hold_still`): does
        the mean pressing force (the stop condition's measure,
        :meth:`StopCondition.force_measure`) of the new raw estimates reach ``min_force``?
        Frames of the first :data:`APPROACH_SETTLE` s are skipped; none at all: not confirmed."""
        cfg, cycle = self.cfg, self.cycle

        def one_cycle() -> tuple[WrenchEstimate | None, bool]:
            cycle.tick()
            est, status, is_new = cycle.read()
            cycle.record(APPROACH, est, cycle.grasp_position(status))
            if is_new and est is not None:
                self.force.filter(est)  # the filter sees every new estimate, the settle's too
            return est, is_new

        held = hold_still(cycle.robot, one_cycle, lambda est: self.stop.force_measure(est.force),
                          settle=APPROACH_SETTLE, duration=cfg.approach_confirm, minimum=cfg.min_force_n)
        return held.confirmed


__all__ = ["APPROACH_SETTLE", "Approach", "approach_condition"]
