"""The authors' dataset layout on disk: file names (stems), single files, and the writer.

No torch here, so a recorder on the robot can write datasets without it; the layout itself is
described in ``docs/training.md``.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import warnings
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import cv2
import numpy as np

from robot_io import EFFORT_NAMES, RobotStatus, as_wrench
from robot_io.specs import (EFFORT_OF_JOINT, PITCH_TICKS_PER_PCT, XL430_TICKS_PER_PCT, EffortConstants,
                            effort_to_motor_force)

__all__ = [
    "EFFORT_NAMES",
    "FOLDER_EXTENSIONS",
    "RobotStateWarning",
    "efforts_from_state",
    "format_stem",
    "load_wrench",
    "parse_stem",
    "read_robot_state",
    "state_record",
    "write_atomic",
    "write_sample",
]

#: The folders of a session and the file extensions each holds (lower case).
FOLDER_EXTENSIONS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {"cam": (".jpg", ".jpeg"), "ft": (".npy",), "robot_state": (".txt",)}
)

_NEW_STEM = re.compile(r"^(\d+)_(\d+)$")
_OLD_STEM = re.compile(r"^\d+\.\d+$")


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
    ok, jpeg = cv2.imencode(".jpg", img)
    if not ok:
        raise OSError(f"cv2.imencode could not encode the image for {paths[0]}")
    # each file appears whole or not at all (written beside, then renamed), the image last: a
    # recording killed at any moment leaves no torn file, and an F/T file without its image is
    # a sample the reader never pairs
    buf = io.BytesIO()
    np.save(buf, w)
    if write_state:
        write_atomic(paths[2], line.encode("utf-8"))  # type: ignore[union-attr]
    write_atomic(paths[1], buf.getvalue())
    write_atomic(paths[0], jpeg.tobytes())
    return paths[0], paths[1], (paths[2] if write_state else None)


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file beside it and a rename."""
    tmp = path.with_name(f".{path.name}.partial")  # hidden: the dataset reader skips dot files
    tmp.write_bytes(data)
    os.replace(tmp, path)


def state_record(status: RobotStatus, constants: EffortConstants | None = None) -> dict[str, float]:
    """The robot-state dict the authors' recorder writes for one status, keys in its order: the
    six efforts, then odometry ``x`` (m), ``theta`` (rad), lift ``z`` (m), arm ``y`` (m), wrist
    ``roll``, ``pitch``, ``yaw`` (rad) and ``gripper``.

    The efforts are the driver's ``status.extra["authors_efforts"]`` when it gives them (the
    stretch_body driver, from the motor currents and raw ticks), else computed from
    ``status.efforts`` (the simulated Stretch) the same way: lift and arm in N as stretch_body up
    to 0.3.4 reported them (:func:`robot_io.specs.effort_to_motor_force` with the robot's
    ``constants``, default the SE3's: negative on the lift while the gripper presses down, positive
    on the arm while it is pushed in), the wrist pitch at the 2022 scale (the servo's ticks at
    10.24 per %, twice today's current-based %), roll, yaw and gripper in % as reported. Both
    recorders thus write the same numbers for the same motor state (docs/conventions.md)."""
    e = status.efforts
    authors = status.extra.get("authors_efforts")
    if isinstance(authors, Mapping):
        efforts = {k: float(authors[k]) for k in EFFORT_NAMES}
    else:
        efforts = {
            "lift_effort": effort_to_motor_force("lift", e["lift_effort"], constants),
            "arm_effort": effort_to_motor_force("arm", e["arm_effort"], constants),
            "roll_effort": e[EFFORT_OF_JOINT["wrist_roll"]],
            "pitch_effort": e[EFFORT_OF_JOINT["wrist_pitch"]] * PITCH_TICKS_PER_PCT / XL430_TICKS_PER_PCT,
            "yaw_effort": e[EFFORT_OF_JOINT["wrist_yaw"]],
            "gripper_effort": e["gripper_effort"],
        }
    out = {
        "lift_effort": efforts["lift_effort"],
        "arm_effort": efforts["arm_effort"],
        "roll_effort": efforts["roll_effort"],
        "pitch_effort": efforts["pitch_effort"],
        "yaw_effort": efforts["yaw_effort"],
        "gripper_effort": efforts["gripper_effort"],
        "x": float(status.extra.get("odom_x", status.position("base_x"))),  # type: ignore[arg-type]
        "theta": status.position("base_theta"),
        "z": status.position("lift"),
        "y": status.position("arm"),
        "roll": status.position("wrist_roll"),
        "pitch": status.position("wrist_pitch"),
        "yaw": status.position("wrist_yaw"),
        "gripper": status.position("gripper"),
    }
    return {k: float(v) for k, v in out.items()}
