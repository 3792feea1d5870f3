"""The wrench distribution of a synthetic split (:class:`SplitReport`), as ``vfts-synth`` prints it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SplitReport"]


@dataclass
class SplitReport:
    """The wrench distribution of one split: samples, sessions and per-axis statistics."""

    split: str
    sessions: int = 0
    samples: int = 0
    wrenches: list[np.ndarray] = field(default_factory=list, repr=False)

    def stats(self) -> dict[str, object]:
        """Per axis (Fx..Tz): mean, std, min, 5th and 95th percentile, max; and force bands."""
        w = np.array(self.wrenches) if self.wrenches else np.zeros((0, 6))
        out: dict[str, object] = {"split": self.split, "sessions": self.sessions, "samples": self.samples}
        if len(w):
            f = np.linalg.norm(w[:, :3], axis=1)
            out["axes"] = {axis: {"mean": float(w[:, i].mean()), "std": float(w[:, i].std()), "min": float(w[:, i].min()),
                                  "p5": float(np.percentile(w[:, i], 5)), "p95": float(np.percentile(w[:, i], 95)),
                                  "max": float(w[:, i].max())}
                           for i, axis in enumerate(("Fx", "Fy", "Fz", "Tx", "Ty", "Tz"))}
            out["force_bands"] = {"<1 N": float(np.mean(f < 1)), "1-5 N": float(np.mean((f >= 1) & (f < 5))),
                                  "5-15 N": float(np.mean((f >= 5) & (f < 15))), ">=15 N": float(np.mean(f >= 15)),
                                  "max N": float(f.max())}
        return out

    def format(self) -> str:
        """A small text table of :meth:`stats`."""
        s = self.stats()
        lines = [f"{self.split}: {self.samples} samples in {self.sessions} sessions"]
        if "axes" in s:
            lines.append("axis |    mean |     std |     min |      p5 |     p95 |     max")
            for axis, a in s["axes"].items():  # type: ignore[union-attr]
                lines.append(f"{axis:>4} | {a['mean']:7.2f} | {a['std']:7.2f} | {a['min']:7.2f} | {a['p5']:7.2f} | "
                             f"{a['p95']:7.2f} | {a['max']:7.2f}")
            bands = s["force_bands"]
            lines.append("|F|: " + ", ".join(f"{k} {100 * v:.0f} %" if k != "max N" else f"max {v:.1f} N"
                                            for k, v in bands.items()))  # type: ignore[union-attr]
        return "\n".join(lines)
