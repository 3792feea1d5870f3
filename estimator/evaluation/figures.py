"""The evaluation's figures (PNG): per-axis 2-D histograms of ground truth against estimate,
F/T against time for one session, and force arrows drawn on camera frames.

matplotlib (Agg backend) and OpenCV are imported only when a figure is drawn. The figures show
the sensor-frame values as they are; the authors' paper figures negated Fx, Fy, Tx and Ty for
display (a 180° rotation about z), which is not done here.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from robot_io.wrench import WRENCH_AXES

__all__ = ["HIST_BINS", "HIST_RANGE_F", "HIST_RANGE_T", "draw_force_arrows", "plot_ft_vs_time", "plot_hist2d"]

#: The authors' 2-D histogram settings: 75 bins over ±10 N (forces) and ±2.5 N·m (torques).
HIST_BINS = 75
HIST_RANGE_F = 10.0
HIST_RANGE_T = 2.5


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    return plt, LogNorm


def _save_figure(plt, fig, path: str | os.PathLike[str], title: str, dpi: int) -> Path:
    """Title ``fig``, write it to ``path`` as PNG (making the folder), close it; return the path."""
    if title:
        fig.suptitle(title)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi)
    plt.close(fig)
    return p


def plot_hist2d(pred: np.ndarray, true: np.ndarray, path: str | os.PathLike[str], title: str = "",
                bins: int = HIST_BINS, range_f: float = HIST_RANGE_F, range_t: float = HIST_RANGE_T) -> Path:
    """Per-axis 2-D histograms of ground truth (x) against estimate (y), log colour scale, to a PNG."""
    plt, LogNorm = _mpl()
    fig, axes = plt.subplots(2, 3, figsize=(12, 7.5), constrained_layout=True)
    for i, ax in enumerate(axes.flat):
        r = range_f if i < 3 else range_t
        unit = "N" if i < 3 else "N·m"
        h, _, _ = np.histogram2d(true[:, i], pred[:, i], bins=bins, range=[[-r, r], [-r, r]])
        vmax = max(h.max(), 2.0)
        # cmin=1 (empty bins blank); the authors used cmin=2 on their 65k-sample test set.
        img = ax.hist2d(true[:, i], pred[:, i], bins=bins, range=[[-r, r], [-r, r]],
                        norm=LogNorm(vmin=1, vmax=vmax), cmin=1, cmap="viridis")
        ax.plot([-r, r], [-r, r], color="0.5", lw=0.8, ls="--")
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_aspect("equal")
        ax.set_xlabel(f"ground truth {WRENCH_AXES[i]} ({unit})")
        ax.set_ylabel(f"estimate {WRENCH_AXES[i]} ({unit})")
        fig.colorbar(img[3], ax=ax, shrink=0.8, label="samples")
    return _save_figure(plt, fig, path, title, dpi=100)


def plot_ft_vs_time(t: np.ndarray, pred: np.ndarray, true: np.ndarray, path: str | os.PathLike[str],
                    title: str = "") -> Path:
    """The six components of ground truth and estimate against time (s from the first frame), to a PNG."""
    plt, _ = _mpl()
    t = np.asarray(t, dtype=np.float64)
    t = t - t[0]
    fig, axes = plt.subplots(6, 1, figsize=(10, 11), sharex=True, constrained_layout=True)
    for i, ax in enumerate(axes):
        ax.plot(t, true[:, i], color="k", lw=1.2, label="F/T sensor")
        ax.plot(t, pred[:, i], color="tab:red", lw=1.0, label="estimate")
        ax.set_ylabel(f"{WRENCH_AXES[i]} ({'N' if i < 3 else 'N·m'})")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    return _save_figure(plt, fig, path, title, dpi=90)


def draw_force_arrows(image_bgr: np.ndarray, pred: np.ndarray, true: np.ndarray, scale: float = 20.0,
                      origin: tuple[int, int] | None = None) -> np.ndarray:
    """A copy of ``image_bgr`` with the in-image force arrows of the estimate (red) and the ground truth (green).

    The authors' convention: image-right = -Fy, image-down = +Fx, so the arrow of ``F`` goes from
    ``origin`` (default: the image centre) by ``(-Fy, +Fx) * scale`` pixels. Fz (along the
    camera axis) is written as text.
    """
    import cv2

    img = np.ascontiguousarray(image_bgr).copy()
    h, w = img.shape[:2]
    ox, oy = origin if origin is not None else (w // 2, h // 2)
    for f, color, label, row in ((true, (0, 200, 0), "GT", 0), (pred, (0, 0, 255), "est", 1)):
        tip = (int(round(ox - scale * float(f[1]))), int(round(oy + scale * float(f[0]))))
        cv2.arrowedLine(img, (ox, oy), tip, color, 3, cv2.LINE_AA, tipLength=0.2)
        text = f"{label}: Fx {f[0]:+.1f} Fy {f[1]:+.1f} Fz {f[2]:+.1f} N"
        cv2.putText(img, text, (10, 25 + 25 * row), cv2.FONT_HERSHEY_SIMPLEX, 0.6, color, 2, cv2.LINE_AA)
    return img
