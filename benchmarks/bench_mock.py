"""How much faster than real time the simulated Stretch runs (goal: at least 100x).

Three skill-like runs of 60 s simulated time each, with the default scene and sensor:
  - free: arm and lift moving in the air (no contact),
  - press: the gripper pressed into the mattress while the arm slides (fingertip contacts),
  - wipe: a cloth in the gripper pressed on the forearm and swept along it (contacts + marker cleaning).
Prints simulated seconds per wall second for each, and the wall time per physics step.

Run: python benchmarks/bench_mock.py [--sim-seconds 60] [--physics-dt 0.01]
"""

from __future__ import annotations

import time

from robot_io.sim import MockConfig, MockStretch
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.cli import OneLineParser, positive_float, run_script


def _back_and_forth(robot: MockStretch, joint: str, a: float, b: float, sim_seconds: float, speed: float) -> None:
    target = b
    end = robot.now() + sim_seconds
    while robot.now() < end:
        robot.move_to(joint, target, speed=speed)
        while robot.get_status().is_moving(joint) and robot.now() < end:
            robot.sleep(1 / CAMERA_RATE_HZ)  # a controller reading the sensor at camera rate
            robot.wrench_sensor.read()
        target = a if target == b else b


def _press(robot: MockStretch, depth: float) -> None:
    robot.set_velocity("lift", -0.05)
    while robot.true_wrench("base")[2] < 0.5 and robot.now() < 30:
        robot.sleep(0.01)
    robot.stop()
    robot.move_by("lift", -depth, speed=0.02)
    robot.wait_until_stopped()


def run(name: str, sim_seconds: float, physics_dt: float = MockConfig().physics_dt) -> tuple[float, float]:
    if name == "free":
        robot = MockStretch(seed=0, config=MockConfig(physics_dt=physics_dt), lift=0.95)
        t0, s0 = time.perf_counter(), robot.now()
        _back_and_forth(robot, "arm", 0.1, 0.45, sim_seconds, 0.1)
    elif name == "press":
        robot = MockStretch(seed=0, config=MockConfig(physics_dt=physics_dt), wrist_pitch=-0.6)
        _press(robot, 0.004)
        t0, s0 = time.perf_counter(), robot.now()
        _back_and_forth(robot, "base_x", robot.get_status().position("base_x"),
                        robot.get_status().position("base_x") + 0.15, sim_seconds, 0.05)
    else:
        robot = MockStretch(seed=0, config=MockConfig(holding_cloth=True, physics_dt=physics_dt),
                            base_x=0.45, lift=0.9, arm=0.33, wrist_pitch=-1.4)
        _press(robot, 0.004)
        t0, s0 = time.perf_counter(), robot.now()
        x = robot.get_status().position("base_x")
        _back_and_forth(robot, "base_x", x - 0.08, x + 0.08, sim_seconds, 0.03)
    wall = time.perf_counter() - t0
    sim = robot.now() - s0
    return sim / wall, wall / (sim / robot.config.physics_dt) * 1e6


def main() -> None:
    parser = OneLineParser(prog="bench_mock", description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=positive_float, default=60.0, help="simulated seconds per run (s)")
    parser.add_argument("--physics-dt", type=positive_float, default=MockConfig().physics_dt, help="physics step (s)")
    args = parser.parse_args()
    for name in ("free", "press", "wipe"):
        speedup, per_step = run(name, args.sim_seconds, args.physics_dt)
        print(f"{name:6s}: {speedup:6.0f}x real time  ({per_step:5.1f} us per physics step)  goal >= 100x")


if __name__ == "__main__":
    raise SystemExit(run_script("bench_mock", main))
