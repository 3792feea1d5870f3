"""The wiper's reversal rules on numbers alone, without a robot or a simulator."""

from __future__ import annotations

import math

import numpy as np

from controllers.reversal import Reversal, ReversalPolicy

D = np.array([1.0, 0.0, 0.0])  # the pass runs along +x
UP = np.array([0.0, 0.0, 1.0])


def _policy(**kw) -> ReversalPolicy:  # type: ignore[no-untyped-def]
    args = dict(edge_angle=math.radians(20.0), edge_after=0.0, min_z=0.5, no_contact_timeout=3.0,
                stall_distance=0.01, max_pass_length=0.45, now=0.0, start=np.zeros(3), normal=UP)
    args.update(kw)
    return ReversalPolicy(**args)  # type: ignore[arg-type]


def _run(p: ReversalPolicy, xs, forces, contact=True, z=0.8, dt=1 / 30):  # type: ignore[no-untyped-def]
    """Feed one cycle per x; the first reversal and the cycle it came on, or (None, None)."""
    for i, (x, f) in enumerate(zip(xs, forces)):
        r = p.check(i * dt, np.array([x, 0.0, 0.0]), z, np.asarray(f, float), contact, D)
        r = p.check_joints(r, False)
        p.end_cycle(contact)
        if r is not None:
            return r, i
    return None, None


def test_a_normal_leaning_past_the_edge_angle_twice_is_the_limbs_end() -> None:
    lean = [5 * math.sin(0.5), 0.0, 5 * math.cos(0.5)]  # 29 deg toward +x: past 20 deg
    xs = [0.001 * i for i in range(40)]
    r, i = _run(_policy(), xs, [[0.0, 0.0, 5.0]] * 20 + [lean] * 20)
    assert r == Reversal.EDGE and i == 21  # the second leaning cycle
    # before stall_distance (1 cm) of travel the rule is not armed: friction leans F forward
    r, _ = _run(_policy(), [0.0001 * i for i in range(40)], [lean] * 40)
    assert r is None
    # nor before edge_after
    r, i = _run(_policy(edge_after=0.03), xs, [lean] * 40)
    assert r == Reversal.EDGE and xs[i] >= 0.03


def test_contact_lost_then_the_timeout_and_the_stall() -> None:
    xs = [0.002 * i for i in range(200)]
    p = _policy()
    r, i = _run(p, xs, [[0.0, 0.0, 0.1]] * 200, contact=False)
    assert r == Reversal.CONTACT_LOST and i * (1 / 30) > 3.0
    # in contact but not moving: stalled after the 3 s window
    r, i = _run(_policy(), [0.0] * 200, [[0.0, 0.0, 5.0]] * 200)
    assert r == Reversal.STALLED and 3.0 <= i / 30 < 3.1


def test_min_z_pass_length_and_the_joint_margin() -> None:
    r, _ = _run(_policy(), [0.0], [[0.0, 0.0, 5.0]], z=0.5)
    assert r == Reversal.MIN_Z
    r, i = _run(_policy(max_pass_length=0.1), [0.01 * i for i in range(20)], [[0.0, 0.0, 5.0]] * 20)
    assert r == Reversal.PASS_LENGTH and i == 10
    p = _policy()
    assert p.check_joints(None, True) == Reversal.JOINT_MARGIN
    p.reversed(Reversal.JOINT_MARGIN, 1.0, np.zeros(3))
    assert p.check_joints(None, True) is None  # still at the limit after turning: not again
    assert p.check_joints(None, False) is None and p.check_joints(None, True) == Reversal.JOINT_MARGIN
    assert p.check_joints(Reversal.EDGE, True) == Reversal.EDGE  # another rule's reason stands


def test_min_z_rearms_only_after_rising_and_a_new_pass_starts_its_own_travel() -> None:
    p = _policy()
    assert p.check(0.0, np.zeros(3), 0.5, UP * 5, True, D) == Reversal.MIN_Z
    p.reversed(Reversal.MIN_Z, 0.0, np.zeros(3))
    assert p.check(0.1, np.zeros(3), 0.5, UP * 5, True, -D) is None  # disarmed at the bottom
    assert p.check(0.2, np.zeros(3), 0.51, UP * 5, True, -D) is None  # rose 1 cm: armed again
    assert p.check(0.3, np.zeros(3), 0.5, UP * 5, True, -D) == Reversal.MIN_Z
    assert str(Reversal.CONTACT_LOST) == "contact_lost"
