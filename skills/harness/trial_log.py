"""The JSON-lines trial log: durable appends, a cut partial tail, and reading back what is done.

A log holds one JSON object per line, one line per finished trial (see
:func:`skills.harness.trials.run_trial` for the record). The rules that keep it readable whatever
happens to the writer:

* :func:`append_record` writes a record as one complete line in a single ``os.write`` on an
  ``O_APPEND`` descriptor and ``os.fsync``\\ s it before returning, so a trial whose record was
  appended survives a kill (SIGINT, SIGKILL) or a crash of the writer.
* A kill *during* a write can at worst leave an unterminated last line. :func:`repair_tail`
  cuts such a partial tail off (it is not a finished trial), or, in the one case where the
  unterminated text is a whole record and only the newline is missing, adds the newline.
  Complete (newline-terminated) lines are never rewritten.
* A file is repaired or appended to only when it is a trial log (:func:`check_trial_log`):
  a file of other content (notes, another program's JSON lines) is refused with
  :class:`NotATrialLog`, never cut; a partial tail is cut only when every complete line is a
  trial record and the tail begins as a record's line does (``{"task": ``).
* :func:`read_log` returns the readable records with their line numbers and reports, rather
  than raising on, complete lines that are not valid JSON records.
* :func:`settings_match` tells whether a record was run with given settings, for resuming.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

from skills.harness.trials import TASKS, trial_seed

#: Values that records written before a field was logged implicitly had.
LEGACY_DEFAULTS: Mapping[str, object] = {
    "robot": "mock", "checkpoint": None, "backend": None, "onnx": None, "gripper": "tendon",
    # records of the simulated sensor from before it took the paper's per-axis error had this
    # one (sqrt(3) smaller); VFTS-Net records (estimator "vfts") have none
    "sensor_error": [0.705, 0.543, 1.434, 0.0772, 0.1665, 0.023],
    # records without a force limit ran under the library's (SafetyConfig's default, N)
    "force_limit": 25.0,
}


def _legacy(record: Mapping[str, object], key: str) -> object:
    if key == "sensor_error" and record.get("estimator") == "vfts":
        return None
    return LEGACY_DEFAULTS.get(key)

_CHUNK = 64 * 1024


@dataclass
class LogContents:
    """What :func:`read_log` found.

    Attributes:
        records: ``(line number, record)`` of every readable trial record, in file order
            (line numbers start at 1).
        problems: one message per complete line that was skipped (corrupt JSON, not a trial
            record), naming its line number.
    """

    records: list[tuple[int, dict[str, object]]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)


def _is_record(obj: object) -> bool:
    return (
        isinstance(obj, dict)
        and obj.get("task") in TASKS
        and isinstance(obj.get("trial"), int)
        and not isinstance(obj.get("trial"), bool)
        and isinstance(obj.get("result"), dict)
    )


def _parse_line(raw: bytes) -> dict[str, object] | None:
    """The trial record on one line, or None if the line is not one."""
    try:
        obj = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        return None
    return obj if _is_record(obj) else None


def _tail_start(fd: int, size: int) -> int:
    """Offset just after the file's last newline (0 if it has none), reading backwards."""
    end = size
    while end > 0:
        start = max(0, end - _CHUNK)
        chunk = os.pread(fd, end - start, start)
        nl = chunk.rfind(b"\n")
        if nl >= 0:
            return start + nl + 1
        end = start
    return 0


#: How every record line this module writes begins (a record's first key is its task), so
#: the only unterminated tail a kill during :func:`append_record` can leave is a prefix of a
#: line that begins so.
RECORD_START = b'{"task": '


class NotATrialLog(ValueError):
    """A file given as a trial log that holds something else: it is neither cut nor appended to."""


def _starts_like_a_record(tail: bytes) -> bool:
    head = tail[:len(RECORD_START)]
    return RECORD_START.startswith(head) if len(head) < len(RECORD_START) else head == RECORD_START


def check_trial_log(path: Path) -> None:
    """Refuse a file at ``path`` that is not a trial log; a missing or empty file is fine.

    It is one when at least one complete line is a trial record, or when it holds only the
    partial first line a kill during the first write leaves (it begins as a record does).

    Raises:
        NotATrialLog: naming the file and its first line that is not a trial record.
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return
    if not data.strip():
        return
    lines = data.split(b"\n")
    tail = lines.pop()  # b"" when the file ends in a newline
    first_bad = None
    for n, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        if _parse_line(raw) is not None:
            return
        if first_bad is None:
            first_bad = n
    if first_bad is None and _starts_like_a_record(tail):
        return
    line = first_bad if first_bad is not None else len(lines) + 1
    raise NotATrialLog(f"{path} is not a trial log (line {line} is not a trial record; none is); it is left as it "
                       "is: give a new log path")


def repair_tail(path: Path) -> str | None:
    """Make ``path`` end in a complete line; return what was done, or None if nothing was.

    An unterminated last line is what a kill during a write leaves. If it is not a whole
    trial record it is cut off (``os.truncate`` at the last newline); if it is one (only the
    newline is missing) the newline is appended instead, so no finished trial is dropped.
    The file is fsynced after a change. A missing file is left alone.

    Raises:
        NotATrialLog: the file is not a trial log (:func:`check_trial_log`), or it would need a
            repair while one of its complete lines is not a trial record or its tail does not
            begin as a record does: nothing is changed.
    """
    check_trial_log(path)
    try:
        fd = os.open(path, os.O_RDWR)
    except FileNotFoundError:
        return None
    try:
        size = os.fstat(fd).st_size
        start = _tail_start(fd, size)
        if start == size:
            return None
        tail = os.pread(fd, size - start, start)
        line_no = 1 + _count_newlines(fd, start)
        bad = _first_non_record(os.pread(fd, start, 0))
        if bad is not None or not _starts_like_a_record(tail):
            why = (f"line {bad} is not a trial record" if bad is not None
                   else "that line does not begin as a trial record")
            raise NotATrialLog(f"{path}: its last line (line {line_no}) is unterminated but {why}, so it is not "
                               "cut: repair it by hand, or give a new log path")
        if _parse_line(tail) is not None:
            os.pwrite(fd, b"\n", size)
            os.fsync(fd)
            return f"{path}: line {line_no} was a complete record without its newline; added the newline"
        os.ftruncate(fd, start)
        os.fsync(fd)
        return (f"{path}: cut off a partial last line (line {line_no}, {len(tail)} bytes; "
                f"a write interrupted by a kill, not a finished trial)")
    finally:
        os.close(fd)


def _first_non_record(data: bytes) -> int | None:
    """The number of the first non-blank line of ``data`` (complete lines) that is not a trial record."""
    for n, raw in enumerate(data.split(b"\n")[:-1], start=1):
        if raw.strip() and _parse_line(raw) is None:
            return n
    return None


def _count_newlines(fd: int, end: int) -> int:
    count, offset = 0, 0
    while offset < end:
        chunk = os.pread(fd, min(_CHUNK, end - offset), offset)
        if not chunk:
            break
        count += chunk.count(b"\n")
        offset += len(chunk)
    return count


def read_log(path: Path) -> LogContents:
    """The trial records of the complete lines of ``path`` (call :func:`repair_tail` first).

    Blank lines are skipped silently; lines that are not valid JSON trial records are skipped
    and reported in :attr:`LogContents.problems`. An unterminated last line is ignored (it is
    a partial write, see :func:`repair_tail`). Raises ``FileNotFoundError`` if there is no log.
    """
    out = LogContents()
    data = path.read_bytes()
    lines = data.split(b"\n")
    if lines and lines[-1]:
        lines = lines[:-1]  # unterminated: not a complete line
    for n, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        rec = _parse_line(raw)
        if rec is None:
            out.problems.append(f"{path}: line {n} is not a valid trial record (corrupt JSON?); skipped")
        else:
            out.records.append((n, rec))
    return out


def open_for_append(path: Path) -> int:
    """An ``O_APPEND`` descriptor on ``path``, creating it (and its directory) if needed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    created = not path.exists()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    if created:
        _fsync_dir(path.parent)  # the new file's name is durable too
    return fd


def _fsync_dir(directory: Path) -> None:
    try:
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:
        return  # e.g. platforms that cannot open directories
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)


def append_record(fd: int, record: Mapping[str, object]) -> None:
    """Append ``record`` as one JSON line in a single write, then fsync.

    Raises ``ValueError`` for a record JSON cannot hold (NaN, infinities) before writing
    anything, and ``OSError`` if the line could not be written whole.
    """
    line = (json.dumps(record, allow_nan=False) + "\n").encode("utf-8")
    written = os.write(fd, line)
    if written != len(line):
        raise OSError(f"short write to the trial log: {written} of {len(line)} bytes")
    os.fsync(fd)


def settings_match(record: Mapping[str, object], wanted: Mapping[str, object]) -> bool:
    """Whether ``record`` was run with the settings ``wanted`` (field name -> value).

    A field missing from an older record counts as its :data:`LEGACY_DEFAULTS` value. A
    ``base_seed`` in ``wanted`` is also checked against the record's derived per-trial
    ``seed`` (:func:`~skills.harness.trials.trial_seed`), which lets records from before
    ``base_seed`` was logged match too.
    """
    for key, value in wanted.items():
        if key == "base_seed":
            if "base_seed" in record and record["base_seed"] != value:
                return False
            if record.get("seed") != trial_seed(int(value), str(record["task"]), int(record["trial"])):
                return False
        elif record.get(key, _legacy(record, key)) != value:
            return False
    return True


def completed_trials(
    records: Iterable[tuple[int, dict[str, object]]], wanted: Mapping[str, object], jobs: Iterable[tuple[str, int]]
) -> dict[tuple[str, int], dict[str, object]]:
    """The first record, per ``(task, trial)`` of ``jobs``, that matches the settings ``wanted``.

    A trial logged twice with the same settings counts once; records of other settings or of
    trials not in ``jobs`` are ignored.
    """
    wanted_jobs = set(jobs)
    done: dict[tuple[str, int], dict[str, object]] = {}
    for _, rec in records:
        key = (str(rec["task"]), int(rec["trial"]))
        if key in wanted_jobs and key not in done and settings_match(rec, wanted):
            done[key] = rec
    return done
