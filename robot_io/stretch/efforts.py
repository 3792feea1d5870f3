"""The six efforts from a stretch_body status dict, and the lift and arm forces in N the way
stretch_body up to 0.3.4 computed them (the authors' ``lift_effort``/``arm_effort``).

Paths (``s = robot.get_status()``): lift and arm ``s['lift'|'arm']['motor']['effort_pct']`` (%
of the stepper's maximum current) and ``['current']`` (A); wrist yaw, pitch, roll and gripper
``s['end_of_arm'][name]['effort']`` (Dynamixel %). stretch_body 0.3.5 on reports
``s['lift']['force']`` as a constant 0; up to 0.3.4 it was
``force_N_per_A * (current - i_feedforward)``, which :func:`legacy_force_n` recomputes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from ..specs import ARM_FORCE_N_PER_A, LIFT_FORCE_N_PER_A, XL430_TICKS_PER_PCT
from ..types import EFFORT_NAMES

#: stretch_body's end-of-arm joint name behind each effort of :data:`~robot_io.EFFORT_NAMES`.
DYNAMIXEL_EFFORTS: dict[str, str] = {
    "roll_effort": "wrist_roll",
    "pitch_effort": "wrist_pitch",
    "yaw_effort": "wrist_yaw",
    "gripper_effort": "stretch_gripper",
}


@dataclass(frozen=True)
class LegacyForceModel:
    """The constants of stretch_body's legacy pseudo-force of one prismatic joint.

    Attributes:
        force_n_per_a: N per A of motor current (``force_N_per_A``; arm 55.9, lift 75.0).
        i_feedforward_a: the gravity feed-forward current (A) subtracted first (``i_feedforward``:
            lift 1.2 on SE3/RE2, 0.54 on RE1; arm 0).
    """

    force_n_per_a: float
    i_feedforward_a: float

    @classmethod
    def from_params(cls, params: Mapping[str, object], default_n_per_a: float) -> "LegacyForceModel":
        """Read ``force_N_per_A`` and ``i_feedforward`` from a joint's stretch_body params
        (``robot.lift.params``); ``default_n_per_a`` when the params have no ``force_N_per_A``."""
        return cls(float(params.get("force_N_per_A", default_n_per_a)),  # type: ignore[arg-type]
                   float(params.get("i_feedforward", 0.0)))  # type: ignore[arg-type]


def legacy_force_n(current_a: float, model: LegacyForceModel) -> float:
    """stretch_body ≤ 0.3.4's ``status['force']`` (N): ``force_N_per_A * (current - i_feedforward)``,
    from the motor current (A)."""
    return model.force_n_per_a * (float(current_a) - model.i_feedforward_a)


def default_legacy_models() -> dict[str, LegacyForceModel]:
    """SE3/RE2 constants (lift 75.0 N/A with 1.2 A feed-forward, arm 55.9 N/A): for a status
    whose robot's params are not at hand."""
    return {"lift": LegacyForceModel(LIFT_FORCE_N_PER_A, 1.2), "arm": LegacyForceModel(ARM_FORCE_N_PER_A, 0.0)}


def status_efforts(status: Mapping[str, Mapping]) -> dict[str, float]:
    """The six efforts in the library's units (:data:`~robot_io.EFFORT_NAMES` order): lift and arm
    ``effort_pct`` (%), wrist and gripper Dynamixel ``effort`` (%), each clipped to ±100."""
    out = {
        "lift_effort": float(status["lift"]["motor"]["effort_pct"]),
        "arm_effort": float(status["arm"]["motor"]["effort_pct"]),
    }
    eoa = status["end_of_arm"]
    for name, joint in DYNAMIXEL_EFFORTS.items():
        out[name] = float(eoa[joint]["effort"])
    return {k: min(max(out[k], -100.0), 100.0) for k in EFFORT_NAMES}


def legacy_forces(status: Mapping[str, Mapping], models: Mapping[str, LegacyForceModel]) -> dict[str, float]:
    """The lift's and arm's legacy forces (N) from their motor currents: ``{'lift': N, 'arm': N}``."""
    return {j: legacy_force_n(status[j]["motor"]["current"], models[j]) for j in ("lift", "arm")}


def authors_efforts(status: Mapping[str, Mapping], models: Mapping[str, LegacyForceModel]) -> dict[str, float]:
    """The six efforts as the authors' recorder wrote them (``robot_state/*.txt``): lift and arm in
    N (:func:`legacy_force_n`), roll, yaw and gripper the Dynamixel ``effort`` (%), pitch from its
    raw ``effort_ticks`` at the XL430's 10.24 ticks per % that their 2022 stretch_body used."""
    forces = legacy_forces(status, models)
    eoa = status["end_of_arm"]
    return {
        "lift_effort": forces["lift"],
        "arm_effort": forces["arm"],
        "roll_effort": float(eoa["wrist_roll"]["effort"]),
        "pitch_effort": float(eoa["wrist_pitch"]["effort_ticks"]) / XL430_TICKS_PER_PCT,
        "yaw_effort": float(eoa["wrist_yaw"]["effort"]),
        "gripper_effort": float(eoa["stretch_gripper"]["effort"]),
    }
