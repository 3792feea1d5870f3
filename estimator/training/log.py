"""What a training run reports: a progress bar and its messages on stderr, the messages in
``train.log``, and ``metrics.csv`` (plus TensorBoard).

Only rank 0 reports; the rows are also kept in memory for :class:`~estimator.training.trainer.TrainResult`.
"""

from __future__ import annotations

import csv
import math
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["METRICS_COLUMNS", "MetricsLog", "Progress", "unreadable_line"]

#: Columns of ``metrics.csv``. ``f_mse``/``t_mse``/``val_rmse_*`` are validation values (empty on
#: rows written only for the training loss); ``time`` is wall seconds since the run (re)started.
METRICS_COLUMNS: tuple[str, ...] = (
    "iteration", "train_loss", "val_loss", "f_mse", "t_mse", "lr", "time", "val_rmse_f", "val_rmse_t",
)


class Progress:
    """A small text progress bar on stderr (a line per ``log_every`` when stderr is not a tty),
    and the run's messages, also appended to ``log_path`` (``train.log``) when one is given,
    with or without the bar."""

    def __init__(self, total: int, start: int, enabled: bool, log_every: int, log_path: Path | None = None) -> None:
        self.total, self.start, self.enabled, self.log_every = total, start, enabled, log_every
        self.log_path = log_path
        self.t0 = time.perf_counter()
        self.last_draw = 0.0
        self.tty = sys.stderr.isatty()

    def update(self, step: int, loss: float, extra: str = "") -> None:
        """Show iteration ``step`` of ``total`` with the running training ``loss``, the rate and the ETA."""
        if not self.enabled:
            return
        now = time.perf_counter()
        done = step - self.start
        rate = done / max(now - self.t0, 1e-9)
        eta = (self.total - step) / rate if rate > 0 else float("inf")
        frac = step / self.total
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        text = f"[{bar}] {step}/{self.total} loss {loss:.4g} {rate:.2f} it/s eta {_fmt_time(eta)}{extra}"
        if self.tty:
            if now - self.last_draw >= 0.2 or step == self.total:
                sys.stderr.write("\r" + text + "\x1b[K")
                sys.stderr.flush()
                self.last_draw = now
        elif step % self.log_every == 0 or step == self.total:
            sys.stderr.write(text + "\n")
            sys.stderr.flush()

    def message(self, text: str) -> None:
        """Write one line of ``text`` (on its own line, below the bar) and append it to the log file."""
        if self.log_path is not None:
            with open(self.log_path, "a", encoding="utf-8") as fh:
                fh.write(text + "\n")
        if self.enabled:
            sys.stderr.write(("\n" if self.tty else "") + text + "\n")
            sys.stderr.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.enabled and self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()


def unreadable_line(what: str, paths: list[str] | set[str], shown: int = 5) -> str:
    """One log line naming unreadable files, e.g. ``"epoch 0: 2 unreadable training sample(s)
    skipped: a.jpg (image unreadable); b.jpg (image missing)"``: the first ``shown`` paths, sorted,
    then how many more."""
    items = sorted(paths)
    more = f"; and {len(items) - shown} more" if len(items) > shown else ""
    return f"{what}: " + "; ".join(items[:shown]) + more


def _fmt_time(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(s)
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class MetricsLog:
    """metrics.csv (appending on resume) and, when importable, TensorBoard."""

    def __init__(self, out: Path, enabled: bool, append: bool) -> None:
        self.path = out / "metrics.csv"
        self.enabled = enabled
        self.rows: list[dict[str, Any]] = []
        self.tb = None
        if not enabled:
            return
        fresh = not (append and self.path.is_file())
        self.fh = open(self.path, "w" if fresh else "a", newline="", encoding="utf-8")
        self.writer = csv.DictWriter(self.fh, fieldnames=list(METRICS_COLUMNS))
        if fresh:
            self.writer.writeheader()
        try:  # needs the optional `tensorboard` package
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(log_dir=str(out / "tb"))
        except Exception:
            self.tb = None

    def write(self, row: dict[str, Any]) -> None:
        """Add one row (keys of :data:`METRICS_COLUMNS`; missing ones are left empty) and flush it."""
        full = {k: row.get(k, "") for k in METRICS_COLUMNS}
        self.rows.append(full)
        if not self.enabled:
            return
        self.writer.writerow({k: ("" if v is None else v) for k, v in full.items()})
        self.fh.flush()
        if self.tb is not None:
            step = int(row["iteration"])
            for k in ("train_loss", "val_loss", "f_mse", "t_mse", "lr", "val_rmse_f", "val_rmse_t"):
                v = row.get(k)
                if v not in (None, ""):
                    self.tb.add_scalar(("val/" if k != "train_loss" and k != "lr" else "train/") + k, float(v), step)

    def close(self) -> None:
        """Close ``metrics.csv`` and the TensorBoard writer."""
        if self.enabled:
            self.fh.close()
            if self.tb is not None:
                self.tb.close()
