"""Datasets in the authors' on-disk layout: scanning, pairing by timestamp, splits, loading.

Layout (the authors' recorder and released dataset)::

    <root>/<split>/<session>/cam/<stem>.jpg          BGR JPEG (640x480 in the authors' data)
    <root>/<split>/<session>/ft/<stem>.npy           float32 (6,) [Fx, Fy, Fz, Tx, Ty, Tz], N and N·m, sensor frame
    <root>/<split>/<session>/robot_state/<stem>.txt  one JSON line; same stem as the F/T file

A session may sit at any depth below the split folder (the authors walk the tree); a session is a
folder that holds ``cam/`` and ``ft/``. ``robot_state/`` is optional.

Stems are capture times in seconds, in two styles: ``1663012345_123`` (``'{:.3f}'`` with the dot
replaced, the current recorder) and ``1658111180.8431635`` (``repr(time.time())``, older sessions).
Both parse to seconds (:func:`parse_stem`); the authors parsed them to different units.

Unlike the authors' loader, which sorted every file of every session globally and paired them by
rank (one missing file shifted every later pair), this module pairs images and F/T samples *per
session, by timestamp*, and reports every file it could not pair. Models are chosen on a
validation split (:func:`split_by_session`, :func:`split_by_folder`), never on the test split.
"""

from __future__ import annotations

import json
import math
import os
import re
import warnings
from bisect import bisect_left, bisect_right
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from robot_io import EFFORT_NAMES, as_wrench

__all__ = [
    "BAD_STEM",
    "DatasetIndex",
    "EFFORT_NAMES",
    "FTDataset",
    "FT_WITHOUT_IMAGE",
    "FT_WITHOUT_STATE",
    "IMAGE_WITHOUT_FT",
    "MISSING_FOLDER",
    "NO_STATE_FOLDER",
    "PAIRING_RULES",
    "RobotStateWarning",
    "STATE_WITHOUT_FT",
    "Sample",
    "SessionIndex",
    "Splits",
    "UNEXPECTED_FILE",
    "efforts_from_state",
    "first_of_each",
    "format_stem",
    "load_wrench",
    "loss_weight_c",
    "parse_stem",
    "read_robot_state",
    "sample_seed",
    "scan_dataset",
    "scan_session",
    "split_by_folder",
    "split_by_session",
    "wrench_array",
    "write_sample",
]

# ----------------------------------------------------------------------------------------------
# Reasons a file is listed in ``unpaired``.

#: An image with no F/T sample within the tolerance (or whose F/T went to another image).
IMAGE_WITHOUT_FT = "image without F/T"
#: An F/T sample with no image within the tolerance (or whose image took another F/T).
FT_WITHOUT_IMAGE = "F/T without image"
#: A file whose stem is not a timestamp in either style.
BAD_STEM = "unparseable stem"
#: A robot-state file that is attached to no sample.
STATE_WITHOUT_FT = "robot state without paired F/T"
#: A paired F/T whose session has ``robot_state/`` but no state file for it (the sample is kept).
FT_WITHOUT_STATE = "paired F/T without robot state"
#: ``cam/`` or ``ft/`` is missing in a session (the path is the missing folder).
MISSING_FOLDER = "missing folder"
#: The session has no ``robot_state/`` at all (allowed; its samples have ``state_path=None``).
NO_STATE_FOLDER = "no robot_state/ folder (samples have no robot state)"
#: A file in ``cam/``, ``ft/`` or ``robot_state/`` with another extension.
UNEXPECTED_FILE = "unexpected file type"

#: Rules :func:`scan_session` can pair images and F/T samples by.
PAIRING_RULES: tuple[str, ...] = ("nearest", "following")

_NEW_STEM = re.compile(r"^(\d+)_(\d+)$")
_OLD_STEM = re.compile(r"^\d+\.\d+$")
_FOLDERS = {"cam": (".jpg", ".jpeg"), "ft": (".npy",), "robot_state": (".txt",)}


class RobotStateWarning(UserWarning):
    """A robot-state file held a non-finite or non-numeric value (it was read as NaN)."""


# ----------------------------------------------------------------------------------------------
# Stems and single files


def parse_stem(stem: str) -> float:
    """Seconds since the epoch from a file stem in either of the authors' styles.

    ``"1663012345_123"`` (seconds ``_`` fraction, the current recorder) -> ``1663012345.123``;
    ``"1658111180.8431635"`` (``repr(time.time())``, older sessions) -> ``1658111180.8431635``.
    Anything else, including a bare integer (ambiguous between seconds and the milliseconds the
    authors' ``float()`` made of new-style stems), raises ValueError naming the stem.
    """
    s = str(stem)
    m = _NEW_STEM.match(s)
    if m:
        return float(f"{m.group(1)}.{m.group(2)}")
    if _OLD_STEM.match(s):
        return float(s)
    raise ValueError(
        f"file stem {stem!r} is not a timestamp: expected '<seconds>_<fraction>' (e.g. '1663012345_123') "
        "or '<seconds>.<fraction>' (e.g. '1658111180.8431635')"
    )


def format_stem(t: float, stem_style: str = "new") -> str:
    """The stem the authors' recorder gives a capture at time ``t`` (s).

    ``"new"``: ``'{:.3f}'.format(t).replace('.', '_')`` (millisecond resolution);
    ``"old"``: ``repr(t)``. Raises ValueError for a negative or non-finite ``t`` or an unknown style.
    """
    t = float(t)
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"a stem time must be finite and >= 0 s, got {t!r}")
    if stem_style == "new":
        stem = "{:.3f}".format(t).replace(".", "_")
    elif stem_style == "old":
        stem = repr(t)
    else:
        raise ValueError(f"stem_style must be 'new' or 'old', got {stem_style!r}")
    parse_stem(stem)  # e.g. repr(1e-05) has an exponent: refuse what we could not read back
    return stem


def read_robot_state(path: str | Path) -> dict[str, float] | None:
    """One robot-state ``.txt`` file (a JSON line) as a dict of floats, or None.

    ``null`` (no status packet arrived during capture) and ``{"no_robot_state": null}`` (recorded
    without robot state) give None. Values keep the recorder's units (efforts in N for lift and
    arm, % for the wrist and gripper; positions in m, rad and %; as the authors' recorder writes them). Values
    that are not finite numbers (NaN, inf, null, strings, booleans) become NaN and are reported
    with a :class:`RobotStateWarning` naming the file and keys; unlike the authors' loader, large
    or non-finite values are not silently replaced by 0. Malformed JSON, or JSON that is neither
    null nor an object, raises ValueError naming the file.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"robot state file {path} is not valid JSON: {exc}") from exc
    if data is None:
        return None
    if not isinstance(data, dict):
        raise ValueError(f"robot state file {path} must hold a JSON object or null, got {type(data).__name__}")
    if data == {"no_robot_state": None}:
        return None
    out: dict[str, float] = {}
    bad: list[str] = []
    for key, value in data.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            out[str(key)] = float(value)
        else:
            out[str(key)] = math.nan
            bad.append(f"{key}={value!r}")
    if bad:
        warnings.warn(f"robot state file {path}: non-finite or non-numeric values read as NaN: {', '.join(bad)}",
                      RobotStateWarning, stacklevel=2)
    return out


def efforts_from_state(state: Mapping[str, float] | None) -> np.ndarray:
    """The six efforts of a robot state, float64 (6,), in :data:`EFFORT_NAMES` order.

    Order: ``lift_effort, arm_effort, roll_effort, pitch_effort, yaw_effort, gripper_effort``
    (lift and arm in N, wrist and gripper in %). A missing key, or a state of None, gives NaN in
    that place: nothing is replaced by 0, so a consumer must decide how to treat missing efforts.
    """
    if state is None:
        return np.full(6, np.nan)
    return np.array([float(state.get(name, math.nan)) for name in EFFORT_NAMES], dtype=np.float64)


def load_wrench(path: str | Path) -> np.ndarray:
    """One F/T ``.npy`` file as a float64 (6,) wrench ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m, sensor frame).

    Raises FileNotFoundError if it is missing and ValueError naming the file if it does not hold
    6 finite numbers.
    """
    path = Path(path)
    try:
        raw = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise FileNotFoundError(f"F/T file {path} does not exist") from None
    except (OSError, ValueError, EOFError) as exc:
        raise ValueError(f"F/T file {path} is not a readable .npy array: {exc}") from exc
    return as_wrench(raw, f"F/T file {path}")  # InvalidWrenchError is a ValueError


# ----------------------------------------------------------------------------------------------
# Index


@dataclass(frozen=True)
class Sample:
    """One image paired with one F/T sample (and maybe a robot state) of one session.

    Attributes:
        session: the session's name (its folder relative to the split folder).
        split: the split folder it was found in (``"train"``, ``"val"``, ``"test"``, ...).
        image_path: the ``cam/*.jpg`` file.
        ft_path: the ``ft/*.npy`` file.
        state_path: the ``robot_state/*.txt`` file, or None when there is none.
        t_image: capture time of the image (s, from its stem).
        t_ft: capture time of the F/T sample (s, from its stem).
    """

    session: str
    split: str
    image_path: Path
    ft_path: Path
    state_path: Path | None
    t_image: float
    t_ft: float

    @property
    def dt(self) -> float:
        """``t_ft - t_image`` (s); positive when the F/T was read after the image, as the authors recorded."""
        return self.t_ft - self.t_image


@dataclass
class SessionIndex:
    """What :func:`scan_session` found in one session folder.

    Attributes:
        path: the session folder.
        session: its name.
        split: the split it belongs to.
        samples: the paired samples, sorted by image time.
        unpaired: ``(path, reason)`` for every file found but not used in a sample, and for
            missing folders; reasons are the module constants (``IMAGE_WITHOUT_FT``, ...).
        has_robot_state: whether the session has a ``robot_state/`` folder.
    """

    path: Path
    session: str
    split: str
    samples: list[Sample] = field(default_factory=list)
    unpaired: list[tuple[Path, str]] = field(default_factory=list)
    has_robot_state: bool = False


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


def _list_files(folder: Path, kind: str, unpaired: list[tuple[Path, str]]) -> list[tuple[float, Path]]:
    """``(time, path)`` of the files of one kind in ``folder``, sorted by time; bad ones go to ``unpaired``."""
    out: list[tuple[float, Path]] = []
    for p in sorted(folder.iterdir()):
        if p.name.startswith(".") or not p.is_file():
            continue
        if p.suffix.lower() not in _FOLDERS[kind]:
            unpaired.append((p, UNEXPECTED_FILE))
            continue
        try:
            out.append((parse_stem(p.stem), p))
        except ValueError:
            unpaired.append((p, BAD_STEM))
    out.sort(key=lambda tp: (tp[0], tp[1].name))
    return out


def _us(x: float) -> int:
    """A time difference in whole microseconds (stems are ms or µs-resolved; avoids float ties)."""
    return int(round(x * 1e6))


def _pair_nearest(t_a: list[float], t_b: list[float], tol: float) -> dict[int, int]:
    """One-to-one pairs ``a -> b`` with ``|t_b - t_a| <= tol``, closest pairs first; ties -> later ``b``."""
    tol_us = _us(tol)
    cands: list[tuple[int, int, int, int]] = []
    for i, ta in enumerate(t_a):
        lo = bisect_left(t_b, ta - tol - 1e-6)
        hi = bisect_right(t_b, ta + tol + 1e-6)
        for j in range(lo, hi):
            d = _us(t_b[j] - ta)
            if abs(d) <= tol_us:
                cands.append((abs(d), 0 if d >= 0 else 1, i, j))
    cands.sort()
    pairs: dict[int, int] = {}
    used_b: set[int] = set()
    for _, _, i, j in cands:
        if i not in pairs and j not in used_b:
            pairs[i] = j
            used_b.add(j)
    return pairs


def _pair_following(t_a: list[float], t_b: list[float], tol: float) -> dict[int, int]:
    """Each ``a`` with the first ``b`` at or after it, before the next ``a``, and within ``tol``."""
    tol_us = _us(tol)
    pairs: dict[int, int] = {}
    for i, ta in enumerate(t_a):
        j = bisect_left(t_b, ta - 1e-7)
        if j >= len(t_b):
            continue
        d = _us(t_b[j] - ta)
        nxt = t_a[i + 1] if i + 1 < len(t_a) else math.inf
        if 0 <= d <= tol_us and (nxt == math.inf or _us(t_b[j] - nxt) < 0):
            pairs[i] = j
    return pairs


def scan_session(
    session_dir: str | Path,
    split: str,
    tolerance: float = 0.05,
    *,
    name: str | None = None,
    pairing: str = "nearest",
) -> SessionIndex:
    """Pair the images and F/T samples of ONE session by timestamp.

    Pairing rules (``pairing``), both one-to-one (an F/T sample is used at most once):

    - ``"nearest"`` (default): candidate pairs are every image and F/T within ``tolerance`` s of
      each other; they are taken closest first (to the microsecond), an image or F/T already taken
      is skipped, and equal distances go to the F/T *after* the image (the authors read the F/T
      just after each frame). This needs the F/T delay to be shorter than the time from that
      F/T to the next frame; the report shows the ``t_ft - t_image`` spread to check it.
    - ``"following"``: each image takes the first F/T at or after it that comes before the next
      image and within ``tolerance`` s. This is exact for the authors' recorder (image, then F/T,
      then the next image) whatever the delay, but wrong for data whose F/T may precede the image.

    The robot state of a sample is the ``robot_state/*.txt`` with the same stem as its F/T file
    (the authors' recorder names it so); failing that, the nearest state in time to the F/T within
    ``tolerance`` among the states named after no F/T file (a state named after another F/T is
    that F/T's, even when that F/T has no image); failing that, None.

    Args:
        session_dir: the session folder (holding ``cam/``, ``ft/`` and maybe ``robot_state/``).
        split: the split name stored in each sample.
        tolerance: largest ``|t_ft - t_image|`` (s) of a pair, and of an F/T to a robot state.
        name: the session name stored in each sample (default: the folder's name).
        pairing: ``"nearest"`` or ``"following"``.

    Returns:
        a :class:`SessionIndex` in which every file found is either in a sample or in ``unpaired``.

    Raises:
        FileNotFoundError: ``session_dir`` does not exist.
        ValueError: a bad ``tolerance`` or ``pairing``.
    """
    session_dir = Path(session_dir)
    if not session_dir.is_dir():
        raise FileNotFoundError(f"session folder {session_dir} does not exist")
    if not (math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be a finite number of seconds >= 0, got {tolerance!r}")
    if pairing not in PAIRING_RULES:
        raise ValueError(f"pairing must be one of {PAIRING_RULES}, got {pairing!r}")
    name = session_dir.name if name is None else name
    index = SessionIndex(path=session_dir, session=name, split=split)
    unpaired = index.unpaired

    lists: dict[str, list[tuple[float, Path]]] = {}
    for kind in ("cam", "ft", "robot_state"):
        folder = session_dir / kind
        if folder.is_dir():
            lists[kind] = _list_files(folder, kind, unpaired)
        else:
            lists[kind] = []
            unpaired.append((folder, NO_STATE_FOLDER if kind == "robot_state" else MISSING_FOLDER))
    index.has_robot_state = (session_dir / "robot_state").is_dir()

    imgs, fts, states = lists["cam"], lists["ft"], lists["robot_state"]
    t_img = [t for t, _ in imgs]
    t_ft = [t for t, _ in fts]
    rule = _pair_nearest if pairing == "nearest" else _pair_following
    pairs = rule(t_img, t_ft, tolerance)

    # Robot states: same stem as the F/T file first, then nearest unused within the tolerance.
    state_by_stem = {p.stem: k for k, (_, p) in enumerate(states)}
    state_of: dict[int, int] = {}
    used_states: set[int] = set()
    for j in sorted(pairs.values()):
        k = state_by_stem.get(fts[j][1].stem)
        if k is not None and k not in used_states:
            state_of[j] = k
            used_states.add(k)
    # Only states named after no F/T file may be matched by time: the others belong to their F/T.
    ft_stems = {p.stem for _, p in fts}
    rest_ft = [j for j in sorted(pairs.values()) if j not in state_of]
    rest_states = [k for k, (_, p) in enumerate(states) if k not in used_states and p.stem not in ft_stems]
    if rest_ft and rest_states:
        near = _pair_nearest([fts[j][0] for j in rest_ft], [states[k][0] for k in rest_states], tolerance)
        for a, b in near.items():
            state_of[rest_ft[a]] = rest_states[b]
            used_states.add(rest_states[b])

    for i, (ti, ip) in enumerate(imgs):
        j = pairs.get(i)
        if j is None:
            unpaired.append((ip, IMAGE_WITHOUT_FT))
            continue
        tf, fp = fts[j]
        k = state_of.get(j)
        if k is None and index.has_robot_state:
            unpaired.append((fp, FT_WITHOUT_STATE))
        index.samples.append(Sample(session=name, split=split, image_path=ip, ft_path=fp,
                                    state_path=None if k is None else states[k][1], t_image=ti, t_ft=tf))
    paired_ft = set(pairs.values())
    unpaired.extend((p, FT_WITHOUT_IMAGE) for j, (_, p) in enumerate(fts) if j not in paired_ft)
    unpaired.extend((p, STATE_WITHOUT_FT) for k, (_, p) in enumerate(states) if k not in used_states)
    return index


def _as_roots(roots: str | Path | Sequence[str | Path]) -> tuple[Path, ...]:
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
        dirnames[:] = [d for d in dirnames if d not in _FOLDERS]
    return found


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
        ValueError: no sample at all was paired (the split folders are named).
    """
    root_paths = _as_roots(roots)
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


# ----------------------------------------------------------------------------------------------
# Splits


def _samples_of(data: DatasetIndex | Iterable[Sample]) -> list[Sample]:
    return list(data.samples) if isinstance(data, DatasetIndex) else list(data)


def split_by_session(
    index: DatasetIndex | Sequence[Sample], val_fraction: float = 0.15, seed: int = 0
) -> tuple[list[Sample], list[Sample]]:
    """Split into (train, val) keeping whole sessions apart.

    The sessions (sorted by name) are shuffled with ``numpy.random.default_rng(seed)``; sessions
    go to val in that order until val holds at least ``val_fraction`` of the samples, with at
    least one session in each part when there are two or more. ``val_fraction=0`` gives an empty
    val. The result depends only on the sessions, their sample counts and ``seed``; samples keep
    their order.

    Raises:
        ValueError: ``val_fraction`` outside [0, 1), no samples, or a single session with ``val_fraction > 0``.
    """
    samples = _samples_of(index)
    if not (0.0 <= val_fraction < 1.0):
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction!r}")
    if not samples:
        raise ValueError("no samples to split")
    counts = Counter(s.session for s in samples)
    names = sorted(counts)
    if val_fraction == 0:
        return samples, []
    if len(names) < 2:
        raise ValueError(f"cannot split one session ({names[0]!r}) into train and val by session; "
                         "record more sessions, add a 'val' folder, or use val_fraction=0")
    order = [names[k] for k in np.random.default_rng(seed).permutation(len(names))]
    target = val_fraction * len(samples)
    val_names: set[str] = set()
    n_val = 0
    for n in order[:-1]:  # the last one always stays in train
        if val_names and n_val >= target:
            break
        val_names.add(n)
        n_val += counts[n]
    train = [s for s in samples if s.session not in val_names]
    val = [s for s in samples if s.session in val_names]
    return train, val


@dataclass
class Splits:
    """Train, validation and test samples (see :func:`split_by_folder`).

    Attributes:
        train: samples to fit on.
        val: samples to choose models, epochs and hyper-parameters on.
        test: samples to report on once at the end; never used for any choice.
        val_source: ``"folder"`` (a ``val/`` split folder) or ``"sessions"`` (held-out train sessions).
        indexes: the :class:`DatasetIndex` of each split folder scanned, by split name.
    """

    train: list[Sample]
    val: list[Sample]
    test: list[Sample]
    val_source: str
    indexes: dict[str, DatasetIndex]


def split_by_folder(
    roots: str | Path | Sequence[str | Path],
    val_fraction: float = 0.15,
    seed: int = 0,
    tolerance: float = 0.05,
    *,
    pairing: str = "nearest",
) -> Splits:
    """Train / val / test from the split folders.

    train = ``scan_dataset(roots, "train")``; val = ``scan_dataset`` of the roots that have a
    ``val/`` folder if any has one, else :func:`split_by_session` of train (``val_fraction``,
    ``seed``); test = ``scan_dataset`` of the roots that have ``test/`` (empty if none has).

    The test split is kept apart and must never be used for model selection. The authors chose
    their checkpoint on the test folder (their validation set *was* the test set);
    this library chooses on val and touches test only for the final report.

    Raises:
        FileNotFoundError: a root or its ``train/`` folder is missing.
        ValueError: as :func:`scan_dataset` and :func:`split_by_session`, or when a file appears in two splits.
    """
    root_paths = _as_roots(roots)
    indexes: dict[str, DatasetIndex] = {"train": scan_dataset(root_paths, "train", tolerance, pairing=pairing)}
    val_roots = [r for r in root_paths if (r / "val").is_dir()]
    if val_roots:
        indexes["val"] = scan_dataset(val_roots, "val", tolerance, pairing=pairing)
        train, val, source = list(indexes["train"].samples), list(indexes["val"].samples), "folder"
    else:
        train, val = split_by_session(indexes["train"], val_fraction, seed)
        source = "sessions"
    test_roots = [r for r in root_paths if (r / "test").is_dir()]
    test: list[Sample] = []
    if test_roots:
        indexes["test"] = scan_dataset(test_roots, "test", tolerance, pairing=pairing)
        test = list(indexes["test"].samples)
    parts = {"train": train, "val": val, "test": test}
    seen: dict[Path, str] = {}
    for part, samples in parts.items():
        for s in samples:
            key = s.image_path.resolve()
            if key in seen and seen[key] != part:
                raise ValueError(f"{s.image_path} is in both the {seen[key]} and the {part} split")
            seen[key] = part
    return Splits(train=train, val=val, test=test, val_source=source, indexes=indexes)


# ----------------------------------------------------------------------------------------------
# Statistics


def wrench_array(samples: DatasetIndex | Iterable[Sample]) -> np.ndarray:
    """All F/T samples as a float64 (N, 6) array ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m, sensor frame).

    For the loss weight (:func:`loss_weight_c`) and target statistics. Raises (naming the file)
    on a missing or bad F/T file rather than skipping it, so statistics are never silently partial.
    """
    rows = [load_wrench(s.ft_path) for s in _samples_of(samples)]
    if not rows:
        return np.zeros((0, 6))
    return np.stack(rows)


def loss_weight_c(wrenches: np.ndarray) -> float:
    """The authors' force/torque loss weight c = std(|F|) / std(|T|) (dimensionless ratio, N per N·m).

    Exactly as their ``compute_loss_ratio``: take absolute values, pool the three
    force components of all samples into one set and the three torque components into another,
    and divide the (population, ``ddof=0``) standard deviations. It is a ratio of standard
    deviations of *absolute values*, not of variances nor of signed values. The authors' value
    is 5.600968717041305 for their hard-gripper training set.

    Raises:
        ValueError: not an (N, 6) array with N >= 1, a non-finite value, or zero torque spread.
    """
    w = np.asarray(wrenches, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 6 or w.shape[0] < 1:
        raise ValueError(f"wrenches must have shape (N, 6) with N >= 1, got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("wrenches hold non-finite values")
    a = np.abs(w)
    std_f = float(np.std(a[:, :3]))
    std_t = float(np.std(a[:, 3:]))
    if std_t == 0.0:
        raise ValueError("the absolute torques have zero standard deviation: c is undefined")
    return std_f / std_t


# ----------------------------------------------------------------------------------------------
# Dataset


def sample_seed(seed: int, epoch: int, index: int) -> int:
    """The seed of sample ``index``'s augmentation generator in ``epoch`` (a 63-bit int).

    Derived with ``numpy.random.SeedSequence([seed, epoch, index])``, so it depends on nothing
    else (not on the worker process, nor on the order samples are drawn).
    """
    for name, v in (("seed", seed), ("epoch", epoch), ("index", index)):
        if int(v) < 0:
            raise ValueError(f"{name} must be >= 0, got {v}")
    state = np.random.SeedSequence([int(seed), int(epoch), int(index)]).generate_state(1, dtype=np.uint64)[0]
    return int(state) >> 1


def _default_transform(image: np.ndarray) -> torch.Tensor:
    """BGR uint8 (H, W, 3) -> float32 (3, H, W) in [0, 1], BGR kept."""
    return torch.from_numpy(np.ascontiguousarray(image.transpose(2, 0, 1))).float().div_(255.0)


class FTDataset(Dataset):
    """Samples as tensors for training and evaluation.

    ``dataset[i]`` is a dict:

    - ``"image"``: ``transform(cv2.imread(path))`` (the image is BGR uint8 (H, W, 3)); the
      default transform gives float32 (3, H, W) in [0, 1] with BGR kept. For the released model
      pass ``lambda im: estimator.preprocess.preprocess(im, cfg)``.
    - ``"wrench"``: float32 (6,) ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m, sensor frame).
      Without ``with_images`` (a model that reads no image, the Effort Baseline) no image file
      is read and ``transform`` receives an empty (0, 0, 3) array.
    - ``"efforts"`` (only with ``with_efforts``): float32 (6,) in ``EFFORT_NAMES`` order, NaN
      where the robot state lacks a value or the sample has none (see :func:`efforts_from_state`).
    - ``"index"``: ``i``; ``"sample_index"``: the index of the sample actually returned (equal
      to ``i`` unless sample ``i`` was unreadable). Evaluation code should use ``sample_index``
      and keep each sample once (:func:`first_of_each`), so an unreadable sample is left out,
      never counted as its neighbour.
    - ``"skipped"``: the files found unreadable while fetching this item, ``";"``-joined ("" when
      none), so that a training loop sees them even from DataLoader worker processes.

    Unreadable samples (a corrupt or missing image, a missing or bad F/T file, a malformed state
    file when efforts are asked for) do not stop an epoch: sample ``i+1``, ``i+2``, ... (wrapping)
    is returned instead and the bad file is added to :attr:`skipped` (with the reason in
    :attr:`skip_reasons`). Known-bad samples are not retried. Only when no sample is readable is
    RuntimeError raised. Note that with a DataLoader each worker process has its own copy, so
    :attr:`skipped` of the main-process object only sees what that process loaded.

    Augmentation: ``augment(image, wrench, generator)`` -> ``(image, wrench)`` receives a
    ``torch.Generator`` seeded from ``(seed, epoch, i)`` (:func:`sample_seed`), so a run is
    reproducible and DataLoader workers never share random streams (the authors' numpy RNG was
    copied into every forked worker). Call :meth:`set_epoch` before each epoch; with
    ``persistent_workers=True`` the workers keep the epoch they were started with, so use
    non-persistent workers (the default) to get new augmentations each epoch.
    """

    def __init__(
        self,
        samples: DatasetIndex | Sequence[Sample],
        transform: Callable[[np.ndarray], torch.Tensor] | None = None,
        augment: Callable[[torch.Tensor, torch.Tensor, torch.Generator], tuple[torch.Tensor, torch.Tensor]] | None = None,
        seed: int = 0,
        with_efforts: bool = False,
        with_images: bool = True,
    ) -> None:
        self.samples: list[Sample] = _samples_of(samples)
        if not self.samples:
            raise ValueError("FTDataset needs at least one sample")
        if int(seed) < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        self.transform = transform if transform is not None else _default_transform
        self.augment = augment
        self.seed = int(seed)
        self.with_efforts = bool(with_efforts)
        self.with_images = bool(with_images)
        self.epoch = 0
        #: Paths of files found unreadable in this process (image, F/T or state files).
        self.skipped: set[Path] = set()
        #: Why each skipped path was skipped.
        self.skip_reasons: dict[Path, str] = {}
        self._bad: set[int] = set()
        self._bad_paths: dict[int, Path] = {}

    def __len__(self) -> int:
        return len(self.samples)

    def set_epoch(self, epoch: int) -> None:
        """Use ``epoch`` (>= 0) in the augmentation seeds from now on."""
        if int(epoch) < 0:
            raise ValueError(f"epoch must be >= 0, got {epoch}")
        self.epoch = int(epoch)

    def _skip(self, j: int, path: Path, reason: str) -> None:
        self._bad.add(j)
        self._bad_paths[j] = path
        self.skipped.add(path)
        self.skip_reasons[path] = reason


    def _load(self, j: int) -> dict[str, Any] | None:
        s = self.samples[j]
        if self.with_images:
            image = cv2.imread(str(s.image_path), cv2.IMREAD_COLOR)
            if image is None or image.ndim != 3 or image.shape[2] != 3 or image.size == 0:
                reason = "image missing" if not s.image_path.exists() else "image unreadable"
                self._skip(j, s.image_path, reason)
                return None
        else:
            image = np.zeros((0, 0, 3), np.uint8)
        try:
            wrench = load_wrench(s.ft_path)
        except (FileNotFoundError, ValueError) as exc:
            self._skip(j, s.ft_path, str(exc))
            return None
        out: dict[str, Any] = {"image": image, "wrench": wrench}
        if self.with_efforts:
            try:
                state = read_robot_state(s.state_path) if s.state_path is not None else None
            except (OSError, ValueError) as exc:
                self._skip(j, s.state_path, str(exc))  # type: ignore[arg-type]
                return None
            out["efforts"] = efforts_from_state(state)
        return out

    def __getitem__(self, i: int) -> dict[str, Any]:
        n = len(self.samples)
        if not -n <= i < n:
            raise IndexError(f"index {i} out of range for {n} samples")
        i = i % n
        newly: list[str] = []
        for k in range(n):
            j = (i + k) % n
            if j in self._bad:
                continue
            loaded = self._load(j)
            if loaded is not None:
                break
            path = self._bad_paths[j]  # found unreadable just now (known-bad ones are passed over above)
            newly.append(f"{path} ({self.skip_reasons[path]})")
        else:
            raise RuntimeError(f"none of the {n} samples is readable; e.g. {sorted(map(str, self.skipped))[:3]}")
        image = self.transform(loaded["image"])
        if not isinstance(image, torch.Tensor):
            raise TypeError(f"transform must return a torch.Tensor, got {type(image).__name__}")
        wrench = torch.from_numpy(loaded["wrench"].astype(np.float32))
        if self.augment is not None:
            gen = torch.Generator()
            gen.manual_seed(sample_seed(self.seed, self.epoch, i))
            image, wrench = self.augment(image, wrench, gen)
            wrench = torch.as_tensor(wrench, dtype=torch.float32)
            if wrench.shape != (6,):
                raise ValueError(f"augment must return a (6,) wrench, got shape {tuple(wrench.shape)}")
        item: dict[str, Any] = {"image": image, "wrench": wrench, "index": i, "sample_index": j,
                                "skipped": ";".join(newly)}
        if self.with_efforts:
            item["efforts"] = torch.from_numpy(loaded["efforts"].astype(np.float32))
        return item


def first_of_each(sample_indices: Sequence[int] | np.ndarray) -> np.ndarray:
    """Positions (sorted) of the first occurrence of each sample index in a pass over an
    :class:`FTDataset`: where an unreadable sample was replaced by its neighbour, the neighbour
    then counts once and the unreadable one is left out."""
    _, first = np.unique(np.asarray(sample_indices), return_index=True)
    first.sort()
    return first


# ----------------------------------------------------------------------------------------------
# Writing


def write_sample(
    session_dir: str | Path,
    t_image: float,
    image: np.ndarray,
    t_ft: float,
    wrench: object,
    state: Mapping[str, object] | None = None,
    stem_style: str = "new",
    *,
    write_state: bool = True,
) -> tuple[Path, Path, Path | None]:
    """Write one sample in the authors' layout under ``session_dir`` (created as needed).

    - ``cam/<stem(t_image)>.jpg``: ``image`` (BGR uint8 (H, W, 3)) by ``cv2.imwrite`` (quality 95).
    - ``ft/<stem(t_ft)>.npy``: ``wrench`` as float32 (6,) ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (N, N·m).
    - ``robot_state/<stem(t_ft)>.txt``: ``json.dumps(state)`` on one line (``null`` for None,
      as the recorder writes when no status arrived; pass ``{"no_robot_state": None}`` for the
      recorder's "no robot" form). With ``write_state=False`` no state file is written.

    ``stem_style`` is ``"new"`` (``1663012345_123``) or ``"old"`` (``repr(t)``), see :func:`format_stem`.

    Returns:
        ``(image_path, ft_path, state_path or None)``.

    Raises:
        FileExistsError: a file of that stem exists already (e.g. two captures in one millisecond).
        ValueError: a bad time, stem style, image or wrench. OSError: the JPEG could not be written.
    """
    session_dir = Path(session_dir)
    img = np.asarray(image)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3 or img.size == 0:
        raise ValueError(f"image must be BGR uint8 of shape (H, W, 3), got {img.dtype} {img.shape}")
    w = as_wrench(wrench).astype(np.float32)
    img_stem, ft_stem = format_stem(t_image, stem_style), format_stem(t_ft, stem_style)
    line = json.dumps(None if state is None else dict(state)) if write_state else None
    paths = [session_dir / "cam" / f"{img_stem}.jpg", session_dir / "ft" / f"{ft_stem}.npy"]
    if write_state:
        paths.append(session_dir / "robot_state" / f"{ft_stem}.txt")
    for p in paths:
        if p.exists():
            raise FileExistsError(f"{p} exists already")
    for p in paths:
        p.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(paths[0]), img):
        raise OSError(f"cv2.imwrite could not write {paths[0]}")
    np.save(paths[1], w)
    if write_state:
        paths[2].write_text(line, encoding="utf-8")  # type: ignore[operator]
        return paths[0], paths[1], paths[2]
    return paths[0], paths[1], None
