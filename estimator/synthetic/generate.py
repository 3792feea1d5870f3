"""Synthetic VFTS datasets: the simulated Stretch driven through the paper's data protocol.

The authors recorded their data by teleoperating the Stretch: pressing the gripper down on the
bed and on objects, sliding it, grasping and pulling a blanket, twisting and tilting the wrist
in contact, while an ATI sensor under the gripper gave the ground truth. :func:`generate_dataset`
does the same on :class:`~robot_io.sim.MockStretch`: scripted episodes with seeded random targets
(:mod:`estimator.synthetic.episodes`), every camera frame (:data:`robot_io.specs.CAMERA_RATE_HZ`)
written with the true sensor-frame wrench and the robot state through
:func:`estimator.data.layout.write_sample` (:mod:`estimator.synthetic.session`), in the authors'
layout::

    <root>/train/<environment>_<gripper>_<k>/{cam,ft,robot_state}/<stem>.{jpg,npy,txt}
    <root>/test/<held-out environment>_<gripper>_<k>/...

so the same reader, trainer and evaluator serve synthetic and real data. Whole camera
environments (backgrounds) are held out for the test split, as the paper held out tasks
(:class:`~estimator.synthetic.config.SynthConfig` says which; :class:`~estimator.synthetic.report.SplitReport`
sums up what each split holds).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from robot_io.sim import MockConfig, MockStretch, SceneConfig, SimCameraConfig
from robot_io.specs import CAMERA_RATE_HZ
from robot_io.util.validation import check_output_dir

from estimator.synthetic.config import SynthConfig
from estimator.synthetic.episodes import run_episode
from estimator.synthetic.report import SplitReport
from estimator.synthetic.session import Session

__all__ = ["generate_dataset", "record_session", "session_jobs"]

#: Epoch (s) of the first session's clock: stems look like a recorder's (``1700000000_000``).
EPOCH0 = 1_700_000_000.0


def record_session(out: Path, environment: str, config: SynthConfig, index: int, seed: int,
                   report: SplitReport, tick: Callable[[], None] | None = None, variant: int | None = None) -> int:
    """Record one session into ``out`` (its folder); return the number of samples written.

    ``index`` numbers the session (it seeds the scene and the episodes); ``variant`` is its first
    room (:attr:`~robot_io.sim.camera.SimCameraConfig.variant`): None takes
    ``index * config.rooms_per_session + 1`` when ``config.vary_rooms``, else 0. With
    ``vary_rooms``, the ``j``-th of ``config.rooms_per_session`` equal spans of the session sees
    room ``variant + j``.
    """
    rng = np.random.default_rng([seed, index, 11])
    scene = SceneConfig.randomized(np.random.default_rng([seed, index, 12]))
    rooms = config.rooms_per_session if config.vary_rooms else 1
    first_room = (index * rooms + 1 if config.vary_rooms else 0) if variant is None else int(variant)
    camera = SimCameraConfig(gripper=config.gripper, environment=environment, variant=first_room)
    robot = MockStretch(seed=int(np.random.SeedSequence([seed, index]).generate_state(1)[0] % (2**31)), scene=scene,
                        config=MockConfig(camera=camera, holding_cloth=bool(rng.random() < 0.3),
                                          effort_play=config.effort_play, effort_drift=config.effort_drift))
    start = robot.get_status().positions()
    s = Session(out, robot, EPOCH0 + 1000.0 * index, config.session_seconds, config.max_force, config.jpeg_quality,
                 report, tick)
    s.rooms = [replace(camera, variant=first_room + j) for j in range(rooms)]
    names = list(config.episode_weights)
    p = np.array([config.episode_weights[n] for n in names], float)
    p /= p.sum()
    s.wait(0.5)  # a still start, in free air
    while not s.over:
        run_episode(s, str(rng.choice(names, p=p)), rng, start)
    report.sessions += 1
    return s.samples


def session_jobs(config: SynthConfig) -> list[tuple[str, str, int, int]]:
    """The sessions :func:`generate_dataset` records, in order: ``(split, environment, k, index)``,
    where ``index`` seeds the session; its folder is ``<split>/<environment>_<gripper>_<k>``."""
    jobs = [("train", e, k) for e in config.train_environments for k in range(config.sessions_per_environment)]  # type: ignore[union-attr]
    jobs += [("test", e, k) for e in config.test_environments for k in range(config.test_sessions)]  # type: ignore[union-attr,arg-type]
    return [(split, env, k, i) for i, (split, env, k) in enumerate(jobs)]


def generate_dataset(root: str | Path, config: SynthConfig = SynthConfig(),
                     progress: Callable[[int, int, str], None] | None = None) -> dict[str, SplitReport]:
    """Write a synthetic dataset under ``root`` (``train/`` and ``test/``); return per-split reports.

    ``progress(done_samples, expected_samples, label)`` is called after every sample.

    Raises:
        FileExistsError: ``root`` already holds a ``train/`` or ``test/`` folder (nothing is overwritten).
        ValueError: ``root`` is a file, or cannot be created or written (named).
    """
    root = Path(root)
    for split in ("train", "test"):
        if (root / split).exists():
            raise FileExistsError(f"{root / split} exists already; choose a new root (nothing is overwritten)")
    check_output_dir(root, "dataset root")
    jobs = session_jobs(config)
    expected = int(len(jobs) * config.session_seconds * CAMERA_RATE_HZ)
    reports = {"train": SplitReport("train"), "test": SplitReport("test")}
    done = [0]
    for split, env, k, i in jobs:
        label = f"{split}/{env}_{config.gripper}_{k}"

        def tick(label: str = label) -> None:
            done[0] += 1
            if progress is not None:
                progress(done[0], expected, label)

        record_session(root / split / f"{env}_{config.gripper}_{k}", env, config, i, config.seed, reports[split], tick)
    return reports
