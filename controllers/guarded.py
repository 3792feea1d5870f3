"""Force-guarded moves: drive the gripper along a joint or a Cartesian direction until it feels contact.

:func:`guarded_move` is the building block of every contact-rich skill (lower onto the bed,
reach until touching a limb). It moves the gripper with a jerk-limited velocity profile
(ruckig, velocity interface, run online at the controller period), judges a
:class:`StopCondition` on each new wrench estimate in the robot's base frame (and, if asked, on
a motor effort), brakes to rest when the condition has held on ``debounce`` consecutive new
estimates, optionally retracts, and returns a :class:`GuardedMoveResult` that says what
happened, with one :class:`TracePoint` per control cycle. Every motion runs under a
:class:`~controllers.safety.SafetyMonitor` and is bounded in travel and time.

Typical use (lower the lift until the bed pushes up with more than 3 N)::

    from controllers.guarded import StopCondition, guarded_move

    result = guarded_move(robot, robot.wrench_sensor, joint="lift", speed=-0.03,
                          stop=StopCondition(force_axis="z", force_threshold=3.0),
                          max_travel=0.2, timeout=10.0, tare=True, retract=0.01)
    if result.contact:
        ...

Only driver time is used (:meth:`StretchDriver.now` / :meth:`StretchDriver.sleep`), so the same
code runs faster than real time on :class:`robot_io.MockStretch` and is reproducible.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field
from enum import Enum
from typing import Sequence

import numpy as np
from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, Trajectory

from robot_io import EFFORT_NAMES, JOINTS, VELOCITY_JOINTS, RobotStatus, StretchDriver, WrenchEstimate, WrenchSource
from robot_io.typed_config import ConfigBase, check_fields
from robot_io.validation import check_number

from .frames import CompensatedWrench, GravityCompensation
from .retreat import DEFAULT_BACKOFF_M, BackOffResult, back_off
from .safety import BACKOFF_REASONS, EXCEPTION, SafetyMonitor, SafetyTrip, exception_reason

#: Default number of consecutive NEW estimates that must satisfy a stop condition.
#:
#: Why 5: with the simulated sensor at 0.58 of the paper's error (1/sqrt(3), its default when
#: this was measured: a Euclidean RMSE_F of 1.69 N) the tared base-frame vertical force at a -45° wrist pitch errs with a std of about 1.27 N, half of
#: its variance correlated over 0.2 s, so neighbouring frames err alike and each extra frame of
#: debounce only about halves the false trips. Reading a tared sensor in free air for 5 s
#: (2000 seeds; ``python benchmarks/bench_guarded_move.py --study`` repeats it), a 3 N vertical
#: threshold was exceeded on at least 1 / 2 / 3 / 4 / 5 / 6 consecutive estimates in 44 / 9.6 /
#: 3.2 / 1.3 / 0.65 / 0.25 % of the runs. 5 keeps a false stop below 1 % for a 5-second
#: approach; each frame of debounce costs one period of travel (33 ms, 1 mm at 3 cm/s, about
#: 1.6 N more on the mattress) in stopping distance. At the paper's error (the default now)
#: false stops are more frequent; :func:`skills.grasp_blanket` confirms each stop at rest.
DEFAULT_DEBOUNCE = 5

#: Default delay (s) between a capture and the moment its estimate is readable: two frames at
#: 30 Hz, the simulated sensor's default (the paper's network ran at 25 fps on the robot's CPU).
DEFAULT_SENSOR_LATENCY = 0.067

class MoveEnd(str, Enum):
    """How a guarded move ended when the safety monitor did not stop it (its reasons are
    :class:`~controllers.safety.StopReason`). A ``str`` enum: each member equals its value."""

    #: The stop condition held: a contact was felt.
    CONTACT = "contact"
    #: The move came to rest within ``max_travel`` without a contact.
    MAX_TRAVEL = "max_travel"
    #: ``timeout`` passed without a contact.
    TIMEOUT = "timeout"
    #: The joint's travel ends ahead (its soft limit): the move stopped before it. Not the
    #: monitor's ``joint_limit``, which stops a joint found outside its limits.
    TRAVEL_END = "travel_end"

    def __str__(self) -> str:
        return self.value


CONTACT, MAX_TRAVEL, TIMEOUT, TRAVEL_END = MoveEnd.CONTACT, MoveEnd.MAX_TRAVEL, MoveEnd.TIMEOUT, MoveEnd.TRAVEL_END

_AXES = {"x": 0, "y": 1, "z": 2}
_CARTESIAN_JOINTS = ("base_x", "lift", "arm")
_EFFORT_REFERENCE_SAMPLES = 5
_REST_TIMEOUT = 3.0  # s of driver time allowed for the robot to come to rest after a stop


# --------------------------------------------------------------------------------------------
# stop condition
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StopCondition(ConfigBase):
    """When a guarded move stops. Any condition that is set can trip it; at least one must be set.

    Forces are the force the world applies to the gripper, in the robot's base frame
    (x forward, y left, z up), in N.

    Attributes:
        force_axis: ``"x"``, ``"y"`` or ``"z"``: trip on that base-frame force component.
        force_threshold: with ``force_axis``: trip when ``force_sign * F[axis] > force_threshold``
            (N, > 0). Example: the bed pushing the gripper up with more than 3 N is
            ``force_axis="z", force_threshold=3.0, force_sign=+1``.
        force_sign: +1 or -1, the sign of the component that counts (see above).
        magnitude_threshold: trip when ``‖F‖ > magnitude_threshold`` (N, > 0).
        effort: ``(name, threshold)``: trip when ``|effort - effort at the start| > threshold``
            (%, > 0) for an effort of :data:`robot_io.EFFORT_NAMES`, as stretch_body's guarded
            contacts threshold motor effort. The reference is the mean of a few readings at rest
            just before the motion.
        debounce: how many consecutive NEW estimates (distinct ``seq``) must satisfy a force
            condition, or consecutive control cycles (each brings a new status) an effort
            condition, before the move stops (an int >= 1). Default
            :data:`DEFAULT_DEBOUNCE` (5): see its comment for why.

    Raises:
        ValueError: no condition set, or a bad value (named in the message).
    """

    force_axis: str | None = None
    force_threshold: float | None = None
    force_sign: int = 1
    magnitude_threshold: float | None = None
    effort: tuple[str, float] | None = None
    debounce: int = DEFAULT_DEBOUNCE

    def __post_init__(self) -> None:
        check_fields(self)
        if (self.force_axis is None) != (self.force_threshold is None):
            raise ValueError("StopCondition: force_axis and force_threshold must be given together")
        if self.force_axis is not None and self.force_axis not in _AXES:
            raise ValueError(f"StopCondition.force_axis must be 'x', 'y' or 'z', got {self.force_axis!r}")
        if self.force_threshold is not None:
            object.__setattr__(self, "force_threshold", _positive("force_threshold", self.force_threshold))
        if self.force_sign not in (1, -1):
            raise ValueError(f"StopCondition.force_sign must be +1 or -1, got {self.force_sign!r}")
        if self.magnitude_threshold is not None:
            object.__setattr__(self, "magnitude_threshold", _positive("magnitude_threshold", self.magnitude_threshold))
        if self.effort is not None:
            name, threshold = self.effort
            if name not in EFFORT_NAMES:
                raise ValueError(f"StopCondition.effort: unknown effort {name!r}; expected one of {', '.join(EFFORT_NAMES)}")
            object.__setattr__(self, "effort", (name, _positive("effort threshold", threshold)))
        if self.debounce < 1:
            raise ValueError(f"StopCondition.debounce must be an int >= 1, got {self.debounce!r}")
        if self.force_axis is None and self.magnitude_threshold is None and self.effort is None:
            raise ValueError("StopCondition needs at least one condition: force_axis/force_threshold, "
                             "magnitude_threshold or effort")

    @property
    def uses_force(self) -> bool:
        """Whether a force condition (axis or magnitude) is set."""
        return self.force_axis is not None or self.magnitude_threshold is not None

    def force_condition(self, wrench: np.ndarray) -> str | None:
        """The name of the force condition that ``wrench`` (base frame) satisfies, or None.

        Names: ``"force_x"``, ``"force_y"``, ``"force_z"``, ``"magnitude"``.
        """
        f = wrench[:3]
        if self.force_axis is not None and self.force_sign * f[_AXES[self.force_axis]] > self.force_threshold:
            return f"force_{self.force_axis}"
        if self.magnitude_threshold is not None and float(np.linalg.norm(f)) > self.magnitude_threshold:
            return "magnitude"
        return None

    def effort_condition(self, efforts: dict[str, float] | None, reference: float | None) -> bool:
        """Whether the effort condition holds for ``efforts`` against the start ``reference`` (%)."""
        if self.effort is None or efforts is None or reference is None:
            return False
        name, threshold = self.effort
        return abs(float(efforts[name]) - reference) > threshold


@dataclass(frozen=True)
class SlowDown(ConfigBase):
    """Approach fast while far, slowly once the estimate starts to rise.

    Once the stop condition's force measure (its axis component, or ``||F||``) exceeds
    ``threshold`` (N, below the stop's threshold) on ``debounce`` consecutive new estimates,
    the move slows to ``speed`` (at the braking acceleration) and stays slow. Noise that
    crosses the lower threshold in free air costs time only, never a false stop. The touch
    itself usually triggers it, so the robot is still decelerating when the stop trips: on the
    simulated mattress at 3 cm/s, slowing to 0.5 cm/s at 1 N cuts the peak contact force from
    12.5 to 3.8 N (800 N/m), 22.9 to 8.7 N (2000 N/m) and 37.1 to 17.0 N (4000 N/m), noiseless
    (``tests/test_guarded.py``); a bound for the stiffest surfaces also needs a lower speed.

    Attributes:
        threshold: force that slows the move (N, > 0).
        speed: the slow speed (same units as ``guarded_move``'s ``speed``, > 0, below it).
        debounce: consecutive new estimates over ``threshold`` (int >= 1).
    """

    threshold: float
    speed: float
    debounce: int = 2

    def __post_init__(self) -> None:
        check_fields(self)
        object.__setattr__(self, "threshold", check_number("SlowDown.threshold", self.threshold, positive=True))
        object.__setattr__(self, "speed", check_number("SlowDown.speed", self.speed, positive=True))
        if self.debounce < 1:
            raise ValueError(f"SlowDown.debounce must be an int >= 1, got {self.debounce!r}")

    def condition_for(self, stop: StopCondition) -> StopCondition:
        """The stop condition's force measure at this lower threshold."""
        if not stop.uses_force:
            raise ValueError("SlowDown needs a stop condition with a force condition (axis or magnitude)")
        return StopCondition(force_axis=stop.force_axis,
                             force_threshold=self.threshold if stop.force_axis is not None else None,
                             force_sign=stop.force_sign,
                             magnitude_threshold=self.threshold if stop.magnitude_threshold is not None else None)


def _positive(name: str, value: float) -> float:
    """``value`` (type-checked by :func:`check_fields`) as a float, or ValueError unless > 0."""
    if not value > 0:
        raise ValueError(f"StopCondition.{name} must be positive, got {float(value)}")
    return float(value)


# --------------------------------------------------------------------------------------------
# result
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TracePoint:
    """One control cycle of a guarded move.

    Attributes:
        t: driver time of the cycle (s).
        travel: travel along the motion so far (m, or rad for a rotary joint), positive forward.
        velocity_command: the commanded rate of travel sent this cycle (m/s, >= 0 while
            approaching, falling to 0 while braking).
        wrench: the newest estimate's wrench in the base frame (list of 6, N and N·m), None
            before the first.
        condition_met: whether a stop condition held this cycle (on the newest estimate or the
            present effort), before debouncing.
    """

    t: float
    travel: float
    velocity_command: float
    wrench: list[float] | None
    condition_met: bool

    def to_dict(self) -> dict[str, object]:
        """JSON-serializable form."""
        return asdict(self)


@dataclass(frozen=True)
class GuardedMoveResult:
    """What a guarded move did. Times in s (driver clock), distances in m (rad for a rotary joint).

    Attributes:
        contact: True when the stop condition tripped (a contact was felt).
        stop_reason: what ended the motion: ``"contact"``, ``"max_travel"``, ``"timeout"``,
            ``"travel_end"`` (:class:`MoveEnd`), a
            safety monitor reason (``"force_limit"``, ``"stale_estimate"``, ``"invalid_estimate"``,
            ``"joint_limit"``, ``"runstop"``) or ``"exception"``. A safety trip after a contact
            (while braking or retracting) keeps ``contact=True`` and gives the safety reason.
        condition: the stop condition that tripped (``"force_z"``, ``"magnitude"``, ``"effort"``,
            ...), None when none did.
        start_time: when the motion began (after the tare), None if it never began.
        trip_time: when the stop was decided (condition, bound or safety trip).
        end_time: when the robot was at rest after the stop (before any retract).
        duration: ``end_time - start_time``.
        travel_at_trip: travel when the stop was decided.
        travel: travel at rest after braking, before retract.
        overshoot: ``travel - travel_at_trip``: how far the robot went after deciding to stop.
        expected_stopping_distance: the stated bound on the distance moved between the
            condition becoming true in the world and rest (see :func:`guarded_move`).
        trip_wrench: the base-frame wrench (list of 6) of the estimate that tripped the stop
            (the newest estimate for other stops), None if there was none.
        rest_positions: joint positions at rest after braking, before retract.
        final_positions: joint positions at the end (after retract, if any).
        retracted: distance actually moved back by the retract (m), 0 without one.
        backed_off: distance moved back after a failure (m, see ``backoff`` of
            :func:`guarded_move`), 0 when none was needed.
        backoff_detail: why the back-off fell short ("" when it completed or none was needed).
        error: the exception's type and message for ``stop_reason="exception"``, else None.
        trace: one :class:`TracePoint` per control cycle of the approach and the braking.
        joint, direction, speed: what was asked (``direction`` normalized).
        slowed_at: travel when a :class:`SlowDown` slowed the move, None if it did not.
    """

    contact: bool
    stop_reason: str
    condition: str | None
    start_time: float | None
    trip_time: float | None
    end_time: float | None
    duration: float | None
    travel_at_trip: float | None
    travel: float
    overshoot: float | None
    expected_stopping_distance: float
    trip_wrench: list[float] | None
    rest_positions: dict[str, float]
    final_positions: dict[str, float]
    retracted: float
    error: str | None
    trace: list[TracePoint] = field(default_factory=list)
    backed_off: float = 0.0
    backoff_detail: str = ""
    joint: str | None = None
    direction: list[float] | None = None
    speed: float = 0.0
    slowed_at: float | None = None

    def to_dict(self) -> dict[str, object]:
        """A JSON-serializable dict (the trace as a list of dicts)."""
        d = asdict(self)
        d["trace"] = [p.to_dict() for p in self.trace]
        return d


# --------------------------------------------------------------------------------------------
# ruckig helpers
# --------------------------------------------------------------------------------------------
def braking_distance(velocity: float, max_accel: float, max_jerk: float, accel: float = 0.0) -> float:
    """Distance (travel units) a jerk-limited stop from ``velocity`` (>= 0) covers, from ruckig offline.

    ``accel`` is the present acceleration along the motion (units/s², within ±``max_accel``).
    """
    if velocity <= 0.0 and accel <= 0.0:
        return 0.0
    return _braking_distance(float(velocity), float(max_accel), float(max_jerk), float(accel))


@functools.lru_cache(maxsize=1024)
def _braking_distance(velocity: float, max_accel: float, max_jerk: float, accel: float) -> float:
    """:func:`braking_distance` by ruckig, remembered: a cruise at constant speed asks the same
    question every control cycle, and ruckig's answer depends on nothing else."""
    inp = InputParameter(1)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position = [0.0]
    inp.current_velocity = [float(velocity)]
    inp.current_acceleration = [float(max(-max_accel, min(max_accel, accel)))]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_acceleration = [float(max_accel)]
    inp.max_jerk = [float(max_jerk)]
    traj = Trajectory(1)
    result = Ruckig(1).calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise RuntimeError(f"ruckig could not plan a stop from {velocity} m/s: {result}")
    pos, _, _ = traj.at_time(traj.duration)
    return float(pos[0])


class _Profile:
    """A 1-DOF ruckig velocity-interface generator for the rate of travel, stepped every period."""

    def __init__(self, period: float, speed: float, accel_up: float, accel_brake: float, jerk: float) -> None:
        self.otg = Ruckig(1, period)
        self.inp = InputParameter(1)
        self.out = OutputParameter(1)
        self.inp.control_interface = ControlInterface.Velocity
        self.inp.current_position = [0.0]
        self.inp.current_velocity = [0.0]
        self.inp.current_acceleration = [0.0]
        self.inp.target_velocity = [speed]
        self.inp.target_acceleration = [0.0]
        self.inp.max_acceleration = [accel_up]
        self.inp.max_jerk = [jerk]
        self.accel_brake = accel_brake
        self.jerk = jerk
        self.finished = False

    @property
    def velocity(self) -> float:
        return float(self.inp.current_velocity[0])

    @property
    def acceleration(self) -> float:
        return float(self.inp.current_acceleration[0])

    def slow_to(self, speed: float) -> None:
        """Switch the target to a lower ``speed``, decelerating at the braking acceleration."""
        self.inp.target_velocity = [speed]
        self.inp.max_acceleration = [self.accel_brake]
        self.finished = False

    def brake(self) -> None:
        """Switch the target to rest, at the braking acceleration."""
        self.inp.target_velocity = [0.0]
        self.inp.max_acceleration = [self.accel_brake]
        self.finished = False

    def braking_distance(self, accel: float | None = None) -> float:
        """Distance to rest from the present state, braking at ``accel`` (default: the braking one)."""
        a = self.accel_brake if accel is None else accel
        return braking_distance(self.velocity, a, self.jerk, self.acceleration)

    def step(self) -> float:
        """The velocity for the next cycle."""
        result = self.otg.update(self.inp, self.out)
        if result not in (Result.Working, Result.Finished):
            raise RuntimeError(f"ruckig failed: {result}")
        self.out.pass_to_input(self.inp)
        self.finished = result == Result.Finished
        v = float(self.out.new_velocity[0])
        if self.finished and abs(self.inp.target_velocity[0]) == 0.0:
            v = 0.0
        return v


# --------------------------------------------------------------------------------------------
# the motion axis: one joint, or a Cartesian direction through base_x, lift and arm
# --------------------------------------------------------------------------------------------
class _Axis:
    """Maps the rate of travel onto joint velocities and joint positions onto travel."""

    def __init__(self, robot: StretchDriver, status: RobotStatus, joint: str | None, direction: np.ndarray | None,
                 sign: float) -> None:
        self.start = status.positions()
        if joint is not None:
            self.rates = {joint: sign}  # joint rate per unit rate of travel
            self.jacobian = None
        else:
            kin = robot.kinematics
            pose, jac = kin.fk_and_jacobian(status, "grasp_center")
            cols = [JOINTS.index(j) for j in _CARTESIAN_JOINTS]
            # linear rows of the local grasp-frame Jacobian, rotated into the base frame. base_x,
            # lift and arm are prismatic and the wrist and base_theta are held, so this 3x3 block
            # is constant during the move: one evaluation maps the whole straight line.
            b = pose.rotation @ jac[:3][:, cols]
            u = np.linalg.pinv(b) @ direction
            if np.linalg.norm(b @ u - direction) > 1e-6:
                raise ValueError(f"direction {direction.tolist()} is not reachable with base_x, lift and arm")
            self.jacobian = b
            self.rates = {j: float(x) for j, x in zip(_CARTESIAN_JOINTS, u) if abs(x) > 1e-9}
            self.direction = direction
        self.joints = tuple(self.rates)

    def limits(self, robot: StretchDriver) -> tuple[float, float, float]:
        """Largest rate of travel, ramp-up and braking acceleration that every joint allows."""
        vmax = amax_up = amax = math.inf
        for j, r in self.rates.items():
            s = robot.spec(j)
            vmax = min(vmax, s.max_speed / abs(r))
            amax_up = min(amax_up, s.default_accel / abs(r))
            amax = min(amax, s.max_accel / abs(r))
        return vmax, amax_up, amax

    def travel(self, status: RobotStatus) -> float:
        """Travel along the motion at ``status``."""
        return self.travel_of(status.positions())

    def travel_of(self, positions: dict[str, float]) -> float:
        """Travel along the motion at joint ``positions``: exact, since the joints are prismatic."""
        if self.jacobian is None:
            (j, r), = self.rates.items()
            return r * (positions[j] - self.start[j])
        dq = np.array([positions[j] - self.start[j] for j in _CARTESIAN_JOINTS])
        return float(self.direction @ (self.jacobian @ dq))

    def command(self, robot: StretchDriver, rate: float, accel: float) -> None:
        """Command each joint's share of ``rate``, reached with its share of ``accel``."""
        for j, r in self.rates.items():
            robot.set_velocity(j, r * rate, accel=min(abs(r) * accel, robot.spec(j).max_accel))

    def room(self, robot: StretchDriver, status: RobotStatus) -> float:
        """Travel left before a commanded joint reaches its soft limit."""
        room = math.inf
        for j, r in self.rates.items():
            s = robot.spec(j)
            p = status.position(j)
            left = (s.upper - p) if r > 0 else (p - s.lower)
            room = min(room, left / abs(r))
        return room


# --------------------------------------------------------------------------------------------
# guarded move
# --------------------------------------------------------------------------------------------
def guarded_move(
    robot: StretchDriver,
    sensor: WrenchSource,
    *,
    joint: str | None = None,
    direction: Sequence[float] | None = None,
    speed: float,
    stop: StopCondition,
    max_travel: float,
    timeout: float,
    tare: bool = False,
    retract: float | None = None,
    monitor: SafetyMonitor | None = None,
    gravity: GravityCompensation | None = None,
    period: float = 1 / 30,
    max_jerk: float | None = None,
    sensor_latency: float = DEFAULT_SENSOR_LATENCY,
    backoff: float | None = DEFAULT_BACKOFF_M,
    slow_down: SlowDown | None = None,
) -> GuardedMoveResult:
    """Move the gripper along one joint or a base-frame direction until ``stop`` holds, then stop.

    Motion: give ``joint`` (any velocity-controlled joint; the sign of ``speed`` is the
    direction, e.g. ``joint="lift", speed=-0.03`` lowers the lift at 3 cm/s) or ``direction``
    (a base-frame 3-vector, normalized here; ``speed`` > 0 in m/s): ``(0, 0, -1)`` is straight
    down, ``(1, 0, 0)`` base forward, ``(0, -1, 0)`` extends the arm. A Cartesian move uses only
    ``base_x`` (base x), ``lift`` (z) and ``arm`` (toward base -y at ``base_theta`` 0): the joint
    velocities are the pseudo-inverse of the 3x3 linear block of the grasp centre's Jacobian
    (rotated into the base frame) times the Cartesian velocity; the wrist and base rotation are
    held. ``travel`` is measured along the joint or the direction, in m (rad for a rotary joint).

    Profile: ruckig's velocity interface, stepped online once per ``period`` (s): the rate of
    travel ramps to ``|speed|`` with the joints' ``default_accel`` and a jerk limit
    ``max_jerk`` (default ``max_accel / 0.1 s``), and every cycle ``robot.set_velocity`` gets the
    velocity for the next cycle, then the loop sleeps (driver time) until the next tick. On a
    trip it brakes to rest with ruckig at the joints' ``max_accel``; a safety trip stops the
    robot at once (``robot.stop()``).

    Wrench: ``sensor`` is any source with ``read() -> WrenchEstimate | None``. A sensor-frame
    source (``estimate.frame == "sensor"``) is wrapped in
    :class:`~controllers.frames.CompensatedWrench` (with ``gravity``, if given) so the stop
    condition is judged in the base frame; a ``"base"``-frame source is used as it is.
    ``tare=True`` zeroes the reading at the start pose (``.tare()`` on that wrapper, or on a
    base-frame source that has one) with the gripper at rest and out of contact. Without a tare
    or gravity compensation the change of the gripper's weight away from the pose where the
    sensor was biased is read as a force. The simulated sensor, like the authors' ATI, is biased
    with the wrist level; at a wrist pitch of -45° on an SE3 the change reads about 3.4 N
    horizontally (base -y) and 1.4 N down (3.7 N in all): the downward part delays a vertical
    trip, the horizontal part can trip an ``x``/``y`` or magnitude condition by itself.

    Stopping distance: ``expected_stopping_distance`` is the distance the robot moves between
    the moment the condition becomes true in the world and rest, for a noiseless sensor::

        |speed| * (sensor_latency + debounce * period + period) + d_brake(|speed|)

    The condition becomes true between two captures: up to one period until the next capture,
    ``sensor_latency`` until that estimate is readable, ``debounce - 1`` more periods until the
    last of the ``debounce`` estimates has been captured, and up to one control period until
    the loop reads it; meanwhile the robot moves at ``|speed|``. ``d_brake`` is the braking
    distance of the jerk-limited profile from ``|speed|`` to rest (ruckig offline with
    ``max_accel`` and ``max_jerk``). A noisy estimate can cross the threshold later (or
    earlier), each dropped frame in the debounce window adds a period (``MockStretch`` drops 2 %
    of frames), and a driver that cannot brake at ``max_accel`` through ``set_velocity`` brakes
    longer: the figure is a nominal bound, not a guarantee.

    Bounds: the motion brakes so as to come to rest within ``max_travel`` (> 0; the look-ahead
    assumes braking at the slower ramp-up acceleration, so it holds also for a driver whose
    ``set_velocity`` cannot brake at ``max_accel``), and stops when
    ``timeout`` (s of driver time from the start of the motion) has passed, or before a joint's
    soft limit; these return ``contact=False`` with ``stop_reason`` ``"max_travel"``,
    ``"timeout"`` or ``"travel_end"``, not an exception.

    Safety: ``monitor`` (default ``SafetyMonitor(robot)``) checks the base-frame estimate and the
    status every cycle (force limit, stale or invalid estimate, joint limits, run-stop); a trip
    stops the robot and is returned as ``stop_reason=trip.reason``. A monitor that has already
    tripped is not reset: the move returns its reason without moving. Any ``Exception`` inside
    (a sensor's ``read()`` raising, a refused command) stops the robot and returns
    ``stop_reason="exception"`` with ``error``; a ``KeyboardInterrupt`` stops the robot and
    propagates.

    Retract: ``retract`` (m, > 0) moves back by that distance opposite the motion after a
    contact (position moves at ``|speed|``, waiting until stopped, still monitored).

    Back-off: a move that ends on a sensor fault (no, lost, stale, invalid, frozen or
    effort-contradicted estimate), the force limit, an exception or a driver error may be
    pressing on something without knowing it; it backs off by ``backoff`` (m, default 3 cm)
    opposite the motion with :func:`~controllers.retreat.back_off` (no estimate trusted, soft
    limits kept, refused while run-stopped) and reports it in ``backed_off``. ``None``: stop
    only. ``final_positions`` say where it left the joints.

    Args:
        robot: the driver.
        sensor: the wrench source.
        joint: the joint to move (exclusive with ``direction``).
        direction: base-frame direction (exclusive with ``joint``).
        speed: joint velocity (signed, joint units/s) or Cartesian speed (m/s, > 0).
        stop: the stop condition.
        max_travel: largest travel (m or rad, > 0).
        timeout: longest motion time (s, > 0).
        tare: zero the wrench at the start pose first.
        retract: distance to move back after a contact (m), None for none.
        monitor: the safety monitor.
        gravity: gravity compensation for a sensor-frame source.
        period: control period (s, > 0); 1/30 matches a 30 Hz camera.
        max_jerk: jerk limit (units/s³); default ``max_accel / 0.1``.
        sensor_latency: capture-to-readable delay for ``expected_stopping_distance`` (s, >= 0).
        backoff: distance to back off after a failure (m, > 0), None for none.
        slow_down: slow to a lower speed once the force starts to rise (:class:`SlowDown`;
            decelerating at ``max_accel``). ``expected_stopping_distance`` stays the full
            speed's: a touch can come before the slow-down.

    Returns:
        A :class:`GuardedMoveResult`.

    Raises:
        ValueError, TypeError: bad arguments (before anything moves).
    """
    # ---------------------------------------------------------------- arguments
    if not isinstance(stop, StopCondition):
        raise TypeError(f"stop must be a StopCondition, got {type(stop).__name__}")
    if (joint is None) == (direction is None):
        raise ValueError("give exactly one of joint= or direction=")
    v = _finite("speed", speed)
    if v == 0.0:
        raise ValueError("speed must not be 0")
    d_unit: np.ndarray | None = None
    if joint is not None:
        if joint not in VELOCITY_JOINTS:
            raise ValueError(f"joint must be one of {', '.join(VELOCITY_JOINTS)}, got {joint!r}")
    else:
        d = np.asarray(direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-9:
            raise ValueError(f"direction must be a finite, non-zero 3-vector, got {direction!r}")
        if v < 0:
            raise ValueError("with direction=, speed must be > 0 (flip the direction to reverse)")
        d_unit = d / np.linalg.norm(d)
    max_travel = _finite("max_travel", max_travel, positive=True)
    timeout = _finite("timeout", timeout, positive=True)
    period = _finite("period", period, positive=True)
    sensor_latency = _finite("sensor_latency", sensor_latency)
    if sensor_latency < 0:
        raise ValueError(f"sensor_latency must be >= 0 s, got {sensor_latency}")
    if retract is not None:
        retract = _finite("retract", retract, positive=True)
    if max_jerk is not None:
        max_jerk = _finite("max_jerk", max_jerk, positive=True)
    if backoff is not None:
        backoff = _finite("backoff", backoff, positive=True)
    if not callable(getattr(sensor, "read", None)):
        raise TypeError(f"sensor must have a read() method, got {type(sensor).__name__}")

    status = robot.get_status()
    axis = _Axis(robot, status, joint, d_unit, math.copysign(1.0, v))
    speed_abs = abs(v)
    vmax, accel_up, accel_max = axis.limits(robot)
    if speed_abs > vmax * (1 + 1e-9):
        raise ValueError(f"speed {speed_abs} exceeds the largest speed the joints allow along this motion ({vmax:.4g})")
    monitor = monitor or SafetyMonitor(robot)
    limit = monitor.config.force_limit
    for name, value in (("force_threshold", stop.force_threshold), ("magnitude_threshold", stop.magnitude_threshold)):
        if value is not None and value >= limit:
            raise ValueError(f"StopCondition.{name} = {value:g} N is at or above the safety monitor's force limit "
                             f"({limit:g} N): the monitor would stop the robot before the condition could hold")
    if slow_down is not None:
        if not isinstance(slow_down, SlowDown):
            raise TypeError(f"slow_down must be a SlowDown, got {type(slow_down).__name__}")
        slow_down.condition_for(stop)  # ValueError without a force condition
        top = stop.force_threshold if stop.force_threshold is not None else stop.magnitude_threshold
        if slow_down.threshold >= float(top):  # type: ignore[arg-type]
            raise ValueError(f"SlowDown.threshold ({slow_down.threshold:g} N) must be below the stop's ({top:g} N)")
        if slow_down.speed >= speed_abs:
            raise ValueError(f"SlowDown.speed ({slow_down.speed:g}) must be below the move's speed ({speed_abs:g})")
    jerk = max_jerk if max_jerk is not None else accel_max / 0.1
    expected = speed_abs * (sensor_latency + stop.debounce * period + period) + braking_distance(speed_abs, accel_max, jerk)

    run = _Run(robot, sensor, axis, stop, monitor, gravity, tare, retract,
               period, speed_abs, accel_up, accel_max, jerk, max_travel, timeout, slow_down)
    try:
        with run.monitor.guard():
            run.execute()
    except Exception as exc:  # noqa: BLE001 - reported in the result; BaseException propagates
        run.stop_reason = exception_reason(exc)
        run.error = f"{type(exc).__name__}: {exc}"
        run.settle(monitored=False)
    backed: BackOffResult | None = None
    if backoff is not None and run.start_time is not None and run.stop_reason in BACKOFF_REASONS:
        backed = back_off(robot, axis.rates, backoff, period=period)
    return run.result(expected, joint, d_unit, v, backed)


def _finite(name: str, value: object, positive: bool = False) -> float:
    return check_number(name, value, positive=positive)


class _Run:
    """State of one guarded move, filled in as it goes, so an exception still reports what happened."""

    def __init__(self, robot, sensor, axis, stop, monitor, gravity, tare, retract, period, speed, accel_up,
                 accel_max, jerk, max_travel, timeout, slow_down=None) -> None:  # type: ignore[no-untyped-def]
        self.slow_down: SlowDown | None = slow_down
        self.slowed_at: float | None = None
        self.robot: StretchDriver = robot
        self.sensor = sensor
        self.axis: _Axis = axis
        self.stop = stop
        self.monitor: SafetyMonitor = monitor
        self.gravity = gravity
        self.do_tare = tare
        self.retract = retract
        self.period = period
        self.speed = speed
        self.accel_up = accel_up
        self.accel_max = accel_max
        self.jerk = jerk
        self.max_travel = max_travel
        self.timeout = timeout
        # results
        self.contact = False
        self.stop_reason: str | None = None
        self.condition: str | None = None
        self.start_time: float | None = None
        self.trip_time: float | None = None
        self.end_time: float | None = None
        self.travel_at_trip: float | None = None
        self.trip_wrench: list[float] | None = None
        self.rest_positions: dict[str, float] | None = None
        self.retracted = 0.0
        self.error: str | None = None
        self.trace: list[TracePoint] = []
        self.source: WrenchSource = sensor
        self.last: WrenchEstimate | None = None

    # ---------------------------------------------------------------- phases
    def execute(self) -> None:
        robot, monitor = self.robot, self.monitor
        if monitor.trip is not None:  # a tripped monitor must be reset by its owner
            self._safety(monitor.trip)
            return
        monitor.reset()  # restart the freshness clock for this motion
        first = self._first_estimate()
        if first is None:
            return
        if first.frame == "sensor":
            self.source = CompensatedWrench(self.sensor, robot, gravity=self.gravity)
        elif first.frame == "base":
            if self.gravity is not None:
                raise ValueError("gravity compensation applies to a sensor-frame source; this one is in 'base'")
        else:
            raise ValueError(f"sensor estimates must be in frame 'sensor' or 'base', got {first.frame!r}")
        if self.do_tare:
            tare = getattr(self.source, "tare", None)
            if not callable(tare):
                raise ValueError("tare=True needs a sensor-frame source or a base-frame source with tare()")
            tare()
        effort_ref = self._effort_reference()
        if self.stop_reason is not None:
            return
        self._approach(effort_ref)
        if self.contact and self.retract is not None and self.stop_reason == CONTACT:
            self._retract()

    def _first_estimate(self) -> WrenchEstimate | None:
        """Wait (monitored, at rest) for the source's first estimate."""
        while True:
            est = self.sensor.read()
            if est is not None:
                return est
            trip = self.monitor.check(None, self.robot.get_status())
            if trip is not None:
                self._safety(trip)
                return None
            self.robot.sleep(self.period)

    def _effort_reference(self) -> float | None:
        """Mean of a few efforts at rest (one per control cycle), when an effort condition is set."""
        if self.stop.effort is None:
            return None
        name = self.stop.effort[0]
        values = []
        for _ in range(_EFFORT_REFERENCE_SAMPLES):
            status = self.robot.get_status()
            trip = self.monitor.check(self._read(), status)
            if trip is not None:
                self._safety(trip)
                return None
            values.append(float(status.efforts[name]))
            self.robot.sleep(self.period)
        return float(np.mean(values))

    def _read(self) -> WrenchEstimate | None:
        est = self.source.read()
        if est is not None:
            self.last = est
        return est

    def _approach(self, effort_ref: float | None) -> None:
        robot, axis, stop = self.robot, self.axis, self.stop
        profile = _Profile(self.period, self.speed, self.accel_up, self.accel_max, self.jerk)
        t0 = self.start_time = robot.now()
        tick = t0
        last_seq: int | None = None
        force_count = effort_count = slow_count = 0
        braking = False
        slow_cond = self.slow_down.condition_for(stop) if self.slow_down is not None else None
        while True:
            status = robot.get_status()
            now = robot.now()
            est = self._read()
            trip = self.monitor.check(est, status)
            travel = axis.travel(status)
            if trip is not None:
                self._record(now, travel, 0.0, est, False)
                self._safety(trip)
                return
            # ---- stop condition, debounced on new estimates (force) or cycles (effort)
            met_name = stop.force_condition(est.wrench) if (est is not None and stop.uses_force) else None
            if est is not None and est.seq != last_seq:
                last_seq = est.seq
                force_count = force_count + 1 if met_name else 0
                if slow_cond is not None and self.slowed_at is None:
                    slow_count = slow_count + 1 if slow_cond.force_condition(est.wrench) else 0
                    if slow_count >= self.slow_down.debounce and not braking:  # type: ignore[union-attr]
                        self.slowed_at = travel
                        profile.slow_to(self.slow_down.speed)  # type: ignore[union-attr]
            effort_met = stop.effort_condition(status.efforts, effort_ref)
            effort_count = effort_count + 1 if effort_met else 0
            if not braking:
                reason = None
                if met_name and force_count >= stop.debounce:
                    reason, self.condition = CONTACT, met_name
                elif effort_met and effort_count >= stop.debounce:
                    reason, self.condition = CONTACT, "effort"
                elif now - t0 >= self.timeout - 1e-9:
                    reason = TIMEOUT
                else:
                    ahead = profile.braking_distance() + profile.velocity * self.period
                    if travel + ahead >= self.max_travel:
                        reason = MAX_TRAVEL
                    elif axis.room(robot, status) <= ahead + 1e-3:
                        reason = TRAVEL_END
                if reason is not None:
                    braking = True
                    self.contact = reason == CONTACT
                    self.stop_reason = reason
                    self.trip_time, self.travel_at_trip = now, travel
                    self.trip_wrench = est.wrench.tolist() if est is not None else None
                    profile.brake()
            # ---- profile: the velocity for the next cycle
            rate = profile.step()
            axis.command(robot, rate, float(profile.inp.max_acceleration[0]))
            self._record(now, travel, rate, est, bool(met_name) or effort_met)
            if braking and profile.finished and rate == 0.0:
                break
            tick += self.period
            wait = tick - robot.now()
            if wait > 1e-9:
                robot.sleep(wait)
        self.settle(monitored=True)

    def _retract(self) -> None:
        robot, axis = self.robot, self.axis
        status = robot.get_status()
        before = axis.travel(status)
        duration = self.retract / self.speed
        for j, r in axis.rates.items():
            delta = -r * self.retract
            s = robot.spec(j)
            robot.move_by(j, delta, speed=min(s.max_speed, max(abs(delta) / duration, 1e-4)))
        deadline = robot.now() + duration + _REST_TIMEOUT
        while True:
            robot.sleep(self.period)
            status = robot.get_status()
            trip = self.monitor.check(self._read(), status)
            if trip is not None:
                self._safety(trip)
                break
            if not any(status.is_moving(j) for j in axis.joints) or robot.now() >= deadline:
                break
        self.retracted = before - axis.travel(robot.get_status())

    # ---------------------------------------------------------------- endings
    def _safety(self, trip: SafetyTrip) -> None:
        """The monitor stopped the robot: record why and wait until it is at rest."""
        self.stop_reason = trip.reason
        if self.trip_time is None:
            self.trip_time = trip.t
            self.travel_at_trip = self.axis.travel(self.robot.get_status()) if self.start_time is not None else None
            self.trip_wrench = self.last.wrench.tolist() if self.last is not None else None
        self.settle(monitored=False)

    def settle(self, monitored: bool) -> None:
        """Wait until the moved joints are at rest; record the rest pose (once)."""
        robot = self.robot
        try:
            deadline = robot.now() + _REST_TIMEOUT
            while any(robot.get_status().is_moving(j) for j in self.axis.joints):
                if robot.now() >= deadline:
                    robot.stop()
                    break
                robot.sleep(self.period)
                if monitored:
                    trip = self.monitor.check(self._read(), robot.get_status())
                    if trip is not None:
                        self.stop_reason = trip.reason
                        monitored = False
            if self.end_time is None:
                self.end_time = robot.now()
            if self.rest_positions is None:
                self.rest_positions = robot.get_status().positions()
        except Exception:  # noqa: BLE001 - the driver itself failed; report what we have
            pass

    def _record(self, t: float, travel: float, rate: float, est: WrenchEstimate | None, met: bool) -> None:
        w = est.wrench.tolist() if est is not None else None
        self.trace.append(TracePoint(t, travel, rate, w, met))

    def result(self, expected: float, joint: str | None, direction: np.ndarray | None, speed: float,
               backed: BackOffResult | None = None) -> GuardedMoveResult:
        try:
            status = self.robot.get_status()
            final = status.positions()
            travel_now = self.axis.travel(status)
        except Exception:  # noqa: BLE001
            final, travel_now = dict(self.axis.start), 0.0
        rest = self.rest_positions if self.rest_positions is not None else final
        travel = self.axis.travel_of(rest) if self.rest_positions is not None else travel_now
        overshoot = travel - self.travel_at_trip if self.travel_at_trip is not None else None
        duration = (self.end_time - self.start_time) if (self.end_time is not None and self.start_time is not None) else None
        return GuardedMoveResult(
            contact=self.contact,
            stop_reason=self.stop_reason or EXCEPTION,
            condition=self.condition,
            start_time=self.start_time,
            trip_time=self.trip_time,
            end_time=self.end_time,
            duration=duration,
            travel_at_trip=self.travel_at_trip,
            travel=travel,
            overshoot=overshoot,
            expected_stopping_distance=expected,
            trip_wrench=self.trip_wrench,
            rest_positions=dict(rest),
            final_positions=dict(final),
            retracted=self.retracted,
            error=self.error,
            trace=list(self.trace),
            joint=joint,
            slowed_at=self.slowed_at,
            direction=direction.tolist() if direction is not None else None,
            speed=speed,
            backed_off=backed.distance if backed is not None else 0.0,
            backoff_detail=backed.detail if backed is not None else "",
        )


__all__ = [
    "CONTACT",
    "DEFAULT_DEBOUNCE",
    "DEFAULT_SENSOR_LATENCY",
    "GuardedMoveResult",
    "MAX_TRAVEL",
    "MoveEnd",
    "StopCondition",
    "TIMEOUT",
    "TRAVEL_END",
    "TracePoint",
    "braking_distance",
    "guarded_move",
]
