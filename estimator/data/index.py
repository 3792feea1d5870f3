"""The index of a dataset split: every session below ``<root>/<split>/``, each paired on its own.

Sessions sit at any depth (the authors walk the tree); a session is a folder holding ``cam/``
or ``ft/``. Statistics over an index's samples (their wrenches, their efforts) are here too.
"""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from estimator.data.layout import FOLDER_EXTENSIONS, efforts_from_state, load_wrench, read_robot_state
from estimator.data.pairing import Sample, SessionIndex, scan_session

__all__ = ["DatasetIndex", "as_roots", "effort_array", "samples_of", "scan_dataset", "wrench_array"]


@dataclass
class DatasetIndex:
    """Every session of one split under one or more roots (see :func:`scan_dataset`).

    Attributes:
        roots: the dataset roots scanned.
        split: the split folder name.
        sessions: one :class:`SessionIndex` per session, sorted by name.
        samples: all samples, sorted by (session, image time).
        unpaired: all ``(path, reason)`` entries of all sessions.
    """

    roots: tuple[Path, ...]
    split: str
    sessions: list[SessionIndex]
    samples: list[Sample]
    unpaired: list[tuple[Path, str]]

    @property
    def session_names(self) -> list[str]:
        """The sessions' names, sorted."""
        return [s.session for s in self.sessions]

    def __len__(self) -> int:
        return len(self.samples)

    def report(self, max_paths: int = 10) -> str:
        """A human-readable summary: sessions, samples, the ``t_ft - t_image`` spread, unpaired files by reason.

        Up to ``max_paths`` paths are listed per reason.
        """
        roots = ", ".join(str(r) for r in self.roots)
        lines = [f"split {self.split!r} under {roots}: {len(self.sessions)} sessions, {len(self.samples)} samples"]
        if self.samples:
            dts = np.array([s.dt for s in self.samples]) * 1e3
            lines.append(f"  t_ft - t_image: median {np.median(dts):.1f} ms, min {dts.min():.1f} ms, max {dts.max():.1f} ms")
        for sess in self.sessions:
            lines.append(f"  session {sess.session}: {len(sess.samples)} samples, {len(sess.unpaired)} unpaired")
        counts = Counter(reason for _, reason in self.unpaired)
        if not counts:
            lines.append("unpaired: none")
        else:
            lines.append(f"unpaired: {len(self.unpaired)}")
            for reason in sorted(counts):
                lines.append(f"  {reason}: {counts[reason]}")
                paths = [p for p, r in self.unpaired if r == reason]
                for p in paths[:max_paths]:
                    lines.append(f"    {p}")
                if len(paths) > max_paths:
                    lines.append(f"    ... and {len(paths) - max_paths} more")
        return "\n".join(lines)


def as_roots(roots: str | Path | Sequence[str | Path]) -> tuple[Path, ...]:
    """One dataset root or several as a tuple of paths; raises ValueError for an empty sequence."""
    if isinstance(roots, (str, os.PathLike)):
        return (Path(roots),)
    out = tuple(Path(r) for r in roots)
    if not out:
        raise ValueError("no dataset roots given")
    return out


def _find_sessions(split_dir: Path) -> list[Path]:
    """Folders below ``split_dir`` (any depth, itself included) that hold ``cam/`` or ``ft/``."""
    found: list[Path] = []
    seen: set[str] = set()
    for dirpath, dirnames, _ in os.walk(split_dir, followlinks=True):
        real = os.path.realpath(dirpath)
        if real in seen:  # a symlink loop
            dirnames[:] = []
            continue
        seen.add(real)
        dirnames.sort()
        if "cam" in dirnames or "ft" in dirnames:
            found.append(Path(dirpath))
        dirnames[:] = [d for d in dirnames if d not in FOLDER_EXTENSIONS]
    return found


def check_distinct_roots(roots: Sequence[str | Path]) -> None:
    """Raise ValueError naming a dataset root given twice (the same folder after resolving
    links and ``..``), whose samples would otherwise be counted twice."""
    seen: dict[Path, Path] = {}
    for root in map(Path, roots):
        key = root.resolve()
        if key in seen:
            same = "" if str(seen[key]) == str(root) else f" (as {seen[key]})"
            raise ValueError(f"dataset root {root} is given twice{same}: its samples would count twice; give each "
                             "root once")
        seen[key] = root


def scan_dataset(
    roots: str | Path | Sequence[str | Path],
    split: str,
    tolerance: float = 0.05,
    *,
    pairing: str = "nearest",
) -> DatasetIndex:
    """Scan every session of ``<root>/<split>/`` for each root, pairing files per session.

    A session is a folder at any depth below the split folder that holds ``cam/`` or ``ft/``
    (one without the other is reported as a missing folder). Its name is its path relative to
    the split folder (``"."`` for the split folder itself); with several roots it is prefixed
    with the root's folder name, or is the full path where that would still collide. Pairing is
    per session (see :func:`scan_session` for the rules, ``tolerance`` and ``pairing``).

    Raises:
        FileNotFoundError: a root or its split folder does not exist (named in the message).
        ValueError: no sample at all was paired (the split folders are named), or a root is
            given twice (after resolving links and ``..``: its samples would count twice).
    """
    root_paths = as_roots(roots)
    check_distinct_roots(root_paths)
    found: list[tuple[Path, Path, str]] = []  # (root, session dir, relative name)
    for root in root_paths:
        if not root.is_dir():
            raise FileNotFoundError(f"dataset root {root} does not exist")
        split_dir = root / split
        if not split_dir.is_dir():
            raise FileNotFoundError(f"split folder {split_dir} does not exist")
        for sdir in _find_sessions(split_dir):
            found.append((root, sdir, sdir.relative_to(split_dir).as_posix()))
    if len(root_paths) > 1:
        names = [f"{root.name}/{rel}" for root, _, rel in found]
        dup = {n for n, c in Counter(names).items() if c > 1}
        names = [str(sdir) if n in dup else n for n, (_, sdir, _) in zip(names, found)]
    else:
        names = [rel for _, _, rel in found]
    sessions = [scan_session(sdir, split, tolerance, name=n, pairing=pairing)
                for n, (_, sdir, _) in zip(names, found)]
    sessions.sort(key=lambda s: s.session)
    samples = sorted((s for sess in sessions for s in sess.samples), key=lambda s: (s.session, s.t_image))
    unpaired = [u for sess in sessions for u in sess.unpaired]
    if not samples:
        where = ", ".join(str(r / split) for r in root_paths)
        raise ValueError(f"no paired image/F/T samples found under {where} "
                         f"({len(sessions)} session folders, {len(unpaired)} unpaired entries)")
    return DatasetIndex(roots=root_paths, split=split, sessions=sessions, samples=samples, unpaired=unpaired)


def samples_of(data: DatasetIndex | Iterable[Sample]) -> list[Sample]:
    """The samples of an index, or of any iterable of samples, as a new list (order kept)."""
    return list(data.samples) if isinstance(data, DatasetIndex) else list(data)


def wrench_array(samples: DatasetIndex | Iterable[Sample]) -> np.ndarray:
    """All F/T samples as a float64 (N, 6) array ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m, sensor frame).

    For the loss weight (:func:`~estimator.training.loss.loss_weight_c`) and target statistics. Raises (naming the file)
    on a missing or bad F/T file rather than skipping it, so statistics are never silently partial.
    """
    rows = [load_wrench(s.ft_path) for s in samples_of(samples)]
    if not rows:
        return np.zeros((0, 6))
    return np.stack(rows)


def effort_array(samples: DatasetIndex | Iterable[Sample]) -> np.ndarray:
    """The six efforts of each sample's robot state as a float64 (N, 6) array, in ``EFFORT_NAMES``
    order (lift and arm in N, wrist and gripper in %); NaN where a state or a value is missing.

    For the Effort Baseline's input standardization. Raises (naming the file) on a malformed
    robot-state file, as :func:`~estimator.data.layout.read_robot_state`.
    """
    rows = [efforts_from_state(read_robot_state(s.state_path) if s.state_path is not None else None)
            for s in samples_of(samples)]
    return np.stack(rows)
