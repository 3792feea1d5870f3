"""The episodes of the synthetic data protocol, run on a recording :class:`~estimator.synthetic.session.Session`.

Episodes (each picked at random, with random targets, while the session lasts):

- ``press_bed``: set a random wrist (pitch, yaw, roll) in free air, lower the lift onto the bed
  until the true force reaches a random target up to ``max_force``, hold, and in contact
  optionally slide (base or arm), twist (yaw, roll) or tilt (pitch) the wrist, or open or close
  the gripper; lift off.
- ``press_limb``: the same on the manikin's forearm or thigh.
- ``pull_blanket``: lower onto the blanket's edge, close, lift, drive the base forward until the
  blanket pulls back with a random target; then, holding it taut as the cover skill does, mostly
  lower it 3-9 cm and sometimes turn the wrist a little (roll or yaw); release.
- ``wipe_limb``: as the cleaning skill does: take a cloth, point it straight down (wrist pitch
  -1.5 to -1.25 rad), press it on the forearm or thigh to a random 2-9 N of contact force and
  make 1-3 strokes of 8-25 cm along the limb at 1-4 cm/s while the lift follows its curve
  (strokes stay within 10-90 % of the limb's length and stop when the cloth catches), then lift
  off and give the cloth back if the session did not start with one.
- ``cover_pull``: the cover skill's pull as its trials begin: the blanket's corner handed to the
  gripper at the start pose a little short of where it goes taut, the base driven forward until
  it pulls back with a random 2-15 N, then held taut, lowered, twisted and let go as above. The
  whole ``pull_blanket`` episode (approach, grasp, 0.6 m of slack) outlasts a short session, so
  without this one a dataset of 18 s sessions holds few taut pulls.

Approaches to a surface run at 5 cm/s and stop on an unexpected touch.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from estimator.synthetic.session import Session, TooHard

__all__ = ["CLEAR_LIFT", "run_episode"]

#: Lift height (m) at which the gripper clears the bed, the blanket and the manikin, for wrist
#: changes and horizontal moves.
CLEAR_LIFT = 1.0


def _clear(s: Session) -> None:
    s.lift_to(max(s.robot.get_status().position("lift"), CLEAR_LIFT))


def _recover(s: Session) -> None:
    """After a press too hard (already backed off): rise to the clear height, then open the
    gripper (a held blanket is let go in free air). Each new near-limit reading backs off again."""
    for _ in range(5):
        try:
            _clear(s)
            s.robot.open_gripper()
            s.until_still(3.0)
            return
        except TooHard:
            continue


def _set_wrist(s: Session, rng: np.random.Generator) -> None:
    _clear(s)
    robot = s.robot
    robot.move_to("wrist_pitch", float(rng.uniform(-1.3, -0.4)))
    robot.move_to("wrist_yaw", float(rng.uniform(-0.4, 0.4)))
    robot.move_to("wrist_roll", float(rng.uniform(-0.4, 0.4)))
    s.until_still()


def _approach(s: Session, surface_z: float, gap: float = 0.03) -> None:
    """Lower the lift at 5 cm/s until the grasp centre is ``gap`` (m) above ``surface_z`` (the
    simulation knows where the surfaces are, as an operator sees them), or until something
    unexpected is touched (the true force rises 2 N)."""
    robot = s.robot
    z = robot.true_grasp_position("odom")[2]
    drop = z - (surface_z + gap + 0.04)  # the grasp centre sits a few cm above the fingertips' lowest point
    if drop <= 0:
        return
    f0 = s.force()
    spec = robot.spec("lift")
    robot.move_to("lift", max(robot.get_status().position("lift") - drop, spec.lower), speed=0.05)
    while not s.over:
        s.step()
        if s.force() > f0 + 2.0:
            robot.stop()
            s.until_still(1.0)
            return
        if not robot.get_status().is_moving():
            return


def _in_contact(s: Session, rng: np.random.Generator) -> None:
    """Slide, twist, tilt or open/close the gripper while pressing, or hold."""
    for _ in range(int(rng.integers(2, 6))):
        kind = rng.choice(["slide_base", "slide_arm", "twist_yaw", "twist_roll", "tilt", "grip", "hold"])
        if kind == "slide_base":
            s.guarded("base_x", float(rng.uniform(-0.04, 0.04)), 0.03)
        elif kind == "slide_arm":
            s.guarded("arm", float(rng.uniform(-0.03, 0.03)), 0.03)
        elif kind == "twist_yaw":
            s.guarded("wrist_yaw", float(rng.uniform(-0.3, 0.3)), 0.5)
        elif kind == "twist_roll":
            s.guarded("wrist_roll", float(rng.uniform(-0.3, 0.3)), 0.5)
        elif kind == "tilt":
            s.guarded("wrist_pitch", float(rng.uniform(-0.15, 0.15)), 0.3)
        elif kind == "grip":  # open or close the fingers on the surface: their tips slide on it
            s.robot.move_to("gripper", float(rng.uniform(-100.0, 100.0)))
            s.until_still(3.0)
        else:
            s.wait(float(rng.uniform(0.2, 0.8)))
        if s.over:
            return


def _press_bed(s: Session, rng: np.random.Generator) -> None:
    _set_wrist(s, rng)
    s.guarded("base_x", float(rng.uniform(-0.05, 0.05)), 0.05)
    scene = s.robot.scene
    _approach(s, scene.bed_height + scene.blanket_thickness)
    if s.press(float(rng.uniform(1.5, s.max_force - 8.0)), float(rng.uniform(0.015, 0.04))):
        _in_contact(s, rng)
    _clear(s)


def _lower_over_limb(s: Session, limb: object, point: np.ndarray) -> None:
    """Move the grasp centre over ``point`` (odom x, y; m) at the clear height (base_x along x,
    the arm along -y), then lower it toward the limb's top."""
    robot = s.robot
    here = robot.true_grasp_position("odom")
    s.guarded("base_x", float(point[0] - here[0]), 0.05)
    s.guarded("arm", float(here[1] - point[1]), 0.05)
    _approach(s, robot.scene.bed_height + 2 * max(limb.radius_start, limb.radius_end))  # type: ignore[attr-defined]


def _press_limb(s: Session, rng: np.random.Generator) -> None:
    robot = s.robot
    limb = robot.scene.limbs[int(rng.integers(len(robot.scene.limbs)))]
    a, b = np.array(limb.start), np.array(limb.end)
    point = a + rng.uniform(0.25, 0.75) * (b - a)
    _set_wrist(s, rng)
    _lower_over_limb(s, limb, point)
    if s.press(float(rng.uniform(1.5, min(15.0, s.max_force - 8.0))), float(rng.uniform(0.01, 0.03))):
        _in_contact(s, rng)
    _clear(s)


def _wipe_limb(s: Session, rng: np.random.Generator) -> None:
    robot = s.robot
    had_cloth = robot.holding_cloth
    robot.grasp_cloth()
    robot.close_gripper()
    limb = robot.scene.limbs[int(rng.integers(len(robot.scene.limbs)))]
    a, b = np.array(limb.start), np.array(limb.end)
    u = float(rng.uniform(0.2, 0.5))
    point = a + u * (b - a)
    _clear(s)
    robot.move_to("wrist_pitch", float(rng.uniform(-1.5, -1.25)))
    robot.move_to("wrist_yaw", float(rng.uniform(-0.15, 0.15)))
    robot.move_to("wrist_roll", float(rng.uniform(-0.15, 0.15)))
    s.until_still()
    _lower_over_limb(s, limb, point)
    try:
        _wipe_strokes(s, rng, a, b)
    finally:
        if not had_cloth:
            robot.grasp_cloth(False)


def _wipe_strokes(s: Session, rng: np.random.Generator, a: np.ndarray, b: np.ndarray) -> None:
    target = float(rng.uniform(2.0, 9.0))
    if s.press(target, float(rng.uniform(0.01, 0.025))):
        length = float(np.linalg.norm(b - a))
        along = (b - a) / max(length, 1e-9)
        # base_x moves along odom x, the arm along odom -y
        joint, sign = ("base_x", float(np.sign(along[0]) or 1.0)) if abs(along[0]) >= abs(along[1]) else \
            ("arm", -float(np.sign(along[1]) or 1.0))
        for _ in range(int(rng.integers(1, 4))):
            # stay on the limb, 10-90 % of its length: its ends are steps a cloth catches on
            u = float(np.dot(s.robot.true_grasp_position("odom")[:2] - a, along)) / max(length, 1e-9)
            dist = float(rng.uniform(0.08, 0.25)) / max(length, 1e-9)
            du = float(np.clip(dist if rng.random() < 0.5 else -dist, 0.1 - u, 0.9 - u))
            s.slide(joint, sign * du * length, float(rng.uniform(0.01, 0.04)), target)
            if s.over:
                break
    _clear(s)


def _pull_blanket(s: Session, rng: np.random.Generator, start: Mapping[str, float]) -> None:
    robot = s.robot
    _clear(s)
    for joint in ("wrist_pitch", "wrist_yaw", "wrist_roll", "arm", "base_x"):
        robot.move_to(joint, start[joint], speed=min(0.05, robot.spec(joint).max_speed))
    robot.open_gripper()
    s.until_still()
    scene = robot.scene
    _approach(s, scene.bed_height + scene.blanket_thickness)
    if not s.press(4.0, 0.03):
        _clear(s)
        return
    robot.close_gripper()
    s.until_still(3.0)
    s.lift_to(robot.get_status().position("lift") + 0.08)
    x0 = _pull_and_let_go(s, rng, (0.03, 0.05), 0.6)
    robot.move_to("base_x", x0, speed=0.05)
    s.until_still()


def _pull_and_let_go(s: Session, rng: np.random.Generator, speeds: tuple[float, float], max_travel: float) -> float:
    """With the blanket in the gripper: drive the base forward at a random speed in ``speeds``
    (m/s) until the pull reaches a random 2-15 N (or ``max_travel`` m), hold it taut
    (:func:`_hold_taut`), open and clear. Returns the base x (m) where the drive began."""
    robot = s.robot
    target = float(rng.uniform(2.0, min(15.0, s.max_force - 8.0)))
    robot.set_velocity("base_x", float(rng.uniform(*speeds)))
    x0 = robot.get_status().position("base_x")
    while not s.over and robot.get_status().position("base_x") - x0 < max_travel:
        s.step()
        if s.contact_force() >= target or s.force() >= s.guard:
            break
    robot.stop()
    s.until_still(2.0)
    _hold_taut(s, rng)
    s.wait(float(rng.uniform(0.2, 0.6)))
    robot.open_gripper()
    s.until_still(3.0)
    _clear(s)
    return x0


def _cover_pull(s: Session, rng: np.random.Generator, start: Mapping[str, float]) -> None:
    """The cover skill's pull, as its trials begin: the blanket's corner handed to the gripper at
    the start pose, the base driven at its top speed to a random 2-10 cm short of where the
    blanket goes taut (the slack part is the hanging blanket the other pull records), then at
    3-6 cm/s until the pull reaches a random 2-15 N, held taut (:func:`_hold_taut`) and let go."""
    robot = s.robot
    world = robot.world
    world.reset()  # the operator lays the blanket back out
    robot.open_gripper()
    for joint in ("lift", "wrist_pitch", "wrist_yaw", "wrist_roll", "arm"):  # the start pose clears the bed
        robot.move_to(joint, start[joint], speed=min(0.5, robot.spec(joint).max_speed))
    s.until_still()
    if s.over:
        return
    robot.hand_blanket()
    # drive through the slack at the base's top speed, to where the anchor-to-grasp distance
    # is a few cm short of the tether length
    scene = robot.scene
    g = robot.true_grasp_position("odom")
    dz = float(g[2] - (scene.bed_height + scene.blanket_thickness))
    taut_x = scene.blanket_foot_x + math.sqrt(max(world.tether_length ** 2 - dz ** 2, 0.0))
    s.guarded("base_x", taut_x - float(g[0]) - float(rng.uniform(0.02, 0.1)), 0.12)
    if s.over or not world.blanket_state().grasped:
        return
    _pull_and_let_go(s, rng, (0.03, 0.06), 0.4)


def _hold_taut(s: Session, rng: np.random.Generator) -> None:
    """With the pulled blanket still in the gripper, do what the cover skill does before it lets
    go: mostly lower it onto the mattress (5 cm/s to 1.5 cm above it, then 1-2 cm/s until the
    force has risen a random 3-9 N, as the skill's 8 cm drop from the start pose does), and
    sometimes turn the wrist a little (roll or yaw, up to 0.2 rad) against the pull. The caller
    then opens the gripper where it is: fingertips that spread on the mattress twist the wrist,
    which the cover skill's release does and no other episode showed."""
    robot = s.robot
    if s.over or not robot.world.blanket_state().grasped:
        return
    if rng.random() < 0.8:
        scene = robot.scene
        # pitched down as the skill holds it, the fingertips reach the mattress about when
        # the grasp centre does: 5 cm/s to 1.5 cm above it
        drop = float(robot.true_grasp_position("odom")[2]) - (scene.bed_height + scene.blanket_thickness + 0.015)
        if drop > 0:
            spec = robot.spec("lift")
            robot.move_to("lift", max(spec.lower, robot.get_status().position("lift") - drop), speed=0.05)
            s.until_still(4.0)
        # then slowly onto the mattress: the press adds to the pull, and a stiff contact overshoots
        limit = min(s.force() + float(rng.uniform(3.0, 9.0)), s.guard - 2.0)
        robot.set_velocity("lift", -float(rng.uniform(0.01, 0.02)))
        end = robot.now() + 4.0
        while not s.over and robot.now() < end and s.force() <= limit:
            s.step()
        robot.stop()
        s.until_still(2.0)
    if rng.random() < 0.5:
        s.guarded(str(rng.choice(["wrist_roll", "wrist_yaw"])), float(rng.uniform(-0.2, 0.2)), 0.3)


def run_episode(s: Session, episode: str, rng: np.random.Generator, start: Mapping[str, float]) -> None:
    """Record one episode of :data:`~estimator.synthetic.config.EPISODES` by name, drawing its
    targets from ``rng``; ``start`` is the robot's start pose (joint positions, m and rad),
    which the blanket pulls begin from. An episode cut short by a press too hard
    (:class:`~estimator.synthetic.session.TooHard`: backed off already) ends at the clear height.
    """
    try:
        if episode == "press_bed":
            _press_bed(s, rng)
        elif episode == "press_limb":
            _press_limb(s, rng)
        elif episode == "wipe_limb":
            _wipe_limb(s, rng)
        elif episode == "cover_pull":
            _cover_pull(s, rng, start)
        else:
            _pull_blanket(s, rng, start)
    except TooHard:  # backed off already; start the next episode from the clear height
        _recover(s)
