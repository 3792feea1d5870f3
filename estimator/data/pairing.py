"""Pairing one session's images with its F/T files (and robot states) by timestamp.

Per session and by time, not by global rank as the authors' loader (one missing file there
shifted every later pair); every file left unpaired is reported with its reason.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field
from pathlib import Path

from estimator.data.layout import FOLDER_EXTENSIONS, parse_stem

__all__ = [
    "BAD_STEM",
    "FT_WITHOUT_IMAGE",
    "FT_WITHOUT_STATE",
    "IMAGE_WITHOUT_FT",
    "MISSING_FOLDER",
    "NO_STATE_FOLDER",
    "PAIRING_RULES",
    "STATE_WITHOUT_FT",
    "Sample",
    "SessionIndex",
    "UNEXPECTED_FILE",
    "scan_session",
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


def _list_files(folder: Path, kind: str, unpaired: list[tuple[Path, str]]) -> list[tuple[float, Path]]:
    """``(time, path)`` of the files of one kind in ``folder``, sorted by time; bad ones go to ``unpaired``."""
    out: list[tuple[float, Path]] = []
    for p in sorted(folder.iterdir()):
        if p.name.startswith(".") or not p.is_file():
            continue
        if p.suffix.lower() not in FOLDER_EXTENSIONS[kind]:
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
