"""The checks shared by every config, controller argument and command-line tool: numbers, seeds,
config keys, output folders."""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import fields
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

#: The most characters of a value's repr a message shows (:func:`short_repr`).
REPR_LIMIT = 80


def short_repr(value: object, limit: int = REPR_LIMIT) -> str:
    """``repr(value)``, cut to ``limit`` characters with its full length said (a message names
    a value; a config's million-item list must not make it megabytes). Containers are cut
    before their repr is built, so a huge one costs no more than a small one."""
    if isinstance(value, (list, tuple, dict, set, frozenset)) and len(value) > limit:
        kind = type(value).__name__
        head = list(value.items())[:8] if isinstance(value, dict) else list(value)[:8]
        text = repr(head)[:limit]
        return f"{text}... (a {kind} of {len(value)} items)"
    if isinstance(value, np.ndarray) and value.size > limit:
        return f"array of shape {value.shape}"
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


def check_number(name: str, value: object, *, positive: bool = False, nonneg: bool = False) -> float:
    """Return ``value`` as a finite float, or raise ValueError naming ``name``.

    ``positive`` requires > 0, ``nonneg`` >= 0. Booleans are refused (``True`` is not a length).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number, got {short_repr(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    if positive and not v > 0:
        raise ValueError(f"{name} must be positive, got {v}")
    if nonneg and v < 0:
        raise ValueError(f"{name} must be non-negative, got {v}")
    return v


def check_vector(name: str, value: object, sizes: tuple[int, ...] = (3,), *, nonzero: bool = False) -> np.ndarray:
    """``value`` as a finite float64 vector of one of ``sizes`` entries, its first three entries
    copied (a 6-vector wrench gives its force), or ValueError naming ``name``; ``nonzero``
    also refuses a (near) zero vector (a direction)."""
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a vector of numbers, got {short_repr(value)}") from None
    if v.ndim != 1 or v.shape[0] not in sizes:
        raise ValueError(f"{name} must be a vector of length {' or '.join(map(str, sizes))}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v.tolist()}")
    v = v[:3].copy()
    if nonzero and float(np.linalg.norm(v)) < 1e-9:
        raise ValueError(f"{name} must be a non-zero vector, got {v.tolist()}")
    return v


def check_seed(name: str, value: object) -> int:
    """Return ``value`` as an int >= 0 (a seed), or raise ValueError naming ``name``.

    A float, even a whole one, is refused: ``seed=1.7`` must not quietly become seed 1.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be a non-negative int, got {short_repr(value)}")
    if int(value) < 0:
        raise ValueError(f"{name} must be a non-negative int, got {int(value)}")
    return int(value)


def check_known_keys(what: str, data: Mapping[str, object], known: Iterable[str]) -> None:
    """Raise ValueError naming every key of ``data`` that is not in ``known`` (``what``: e.g. "tare")."""
    known = set(known)
    unknown = sorted(str(k) for k in set(data) - known)
    if unknown:
        raise ValueError(f"unknown {what} keys: {unknown} (known: {sorted(known)})")


def dataclass_keys(cls: type) -> set[str]:
    """The field names of a dataclass."""
    return {f.name for f in fields(cls)}


def check_output_dir(path: str | os.PathLike[str], what: str = "output folder") -> Path:
    """Create the folder ``path`` (with its parents) if needed and check that it is writable.

    Raises:
        ValueError: naming ``what`` and the path, when it is a file or cannot be created or
            written.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{what} {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{what} {out} cannot be created: {exc.strerror or exc}") from exc
    if not os.access(out, os.W_OK):
        raise ValueError(f"{what} {out} is not writable")
    return out


def check_output_file(path: str | os.PathLike[str], what: str = "output file", folder_what: str | None = None) -> Path:
    """Check that a file can be written at ``path``: not a folder, its folder made (with its
    parents) if needed and writable (:func:`check_output_dir`; the folder named ``folder_what``,
    default "the folder of ``what``"). An existing file there must be writable (it will be
    replaced or appended to).

    Raises:
        ValueError: naming ``what`` and the path, when it is a folder, it or its folder cannot be
            written, or its folder cannot be created.
    """
    out = Path(path)
    if out.is_dir():
        raise ValueError(f"{what} {out} is a folder, not a file")
    check_output_dir(out.parent, folder_what or f"the folder of {what}")
    if out.exists() and not os.access(out, os.W_OK):
        raise ValueError(f"{what} {out} is not writable")
    return out


def check_fresh_output_dir(path: str | os.PathLike[str], outputs: Iterable[str], what: str = "output folder",
                           *, overwrite: bool = False, how: str = "--overwrite") -> Path:
    """:func:`check_output_dir`, and refuse a folder that already holds any of ``outputs`` (file
    names a run writes there: an earlier run's) unless ``overwrite`` (the user asked to replace
    them; ``how`` says how they ask, for the message).

    Raises:
        ValueError: as :func:`check_output_dir`, or naming ``what``, the folder and the files it
            would replace.
    """
    out = check_output_dir(path, what)
    if not overwrite:
        found = [name for name in outputs if (out / name).exists()]
        if found:
            raise ValueError(f"{what} {out} already holds {', '.join(found)} of an earlier run; give another "
                             f"folder, or {how} to replace them")
    return out


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether the paths ``a`` and ``b`` name one file (after resolving links and ``..``; the
    same inode when both exist)."""
    pa, pb = Path(a), Path(b)
    try:
        if pa.exists() and pb.exists():
            return os.path.samefile(pa, pb)
    except OSError:
        pass
    return pa.resolve() == pb.resolve()


def check_not_an_input(out: str | os.PathLike[str], what: str, inputs: Mapping[str, str | os.PathLike[str] | None]) -> None:
    """Refuse an output that is one of the run's inputs (``inputs``: their names -> paths; None
    skipped): writing it would destroy what the run reads.

    Raises:
        ValueError: naming ``what``, the path and the input it is.
    """
    for name, path in inputs.items():
        if path is not None and same_file(out, path):
            raise ValueError(f"{what} {out} is the {name} it reads; give another output path")
