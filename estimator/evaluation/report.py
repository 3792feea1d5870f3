"""The evaluation's written report: ``report.md`` (a table like the paper's Table I) and
``report.csv``, one row per method, with the samples left out and the frames far from the
camera's size listed under the table."""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any, Sequence

from robot_io.wrench import WRENCH_AXES

__all__ = ["CAMERA_FRAME_HW", "FRAME_SIZE_FACTOR", "GRIPPER_LABEL", "RMSE_KEYS", "far_from_camera", "report_row",
           "write_report"]

#: The grippers' names as the paper's table writes them.
GRIPPER_LABEL = {"tendon": "Tendon-Act.", "pneumatic": "Pneumatic"}

#: The gripper camera's frame size (H, W; px): the frames the network is trained and run on.
CAMERA_FRAME_HW = (480, 640)
#: A frame whose height or width is more than this factor from :data:`CAMERA_FRAME_HW`
#: is far from the camera's size (the report notes it: a thumbnail, a stitched or a foreign image).
FRAME_SIZE_FACTOR = 2.0


def far_from_camera(height: int, width: int) -> bool:
    """Whether a ``height`` x ``width`` (px) frame is far from the camera's
    (:data:`CAMERA_FRAME_HW`, by more than :data:`FRAME_SIZE_FACTOR` on a side)."""
    return any(not (ref / FRAME_SIZE_FACTOR <= v <= ref * FRAME_SIZE_FACTOR)
               for v, ref in zip((height, width), CAMERA_FRAME_HW))


#: The report's error columns: the paper's form (RMS over axes), then the Euclidean form.
RMSE_KEYS = ("rmse_f_axes", "rmse_t_axes", "rmse_f", "rmse_t")


def report_row(method: str, gripper: str, m: dict[str, Any]) -> dict[str, Any]:
    """One method's row of the report: its name, the gripper's label (:data:`GRIPPER_LABEL`),
    RMSE_F and RMSE_T in both forms (N, N·m), each axis's RMSE and the sample count, from an
    :func:`~estimator.evaluation.metrics.evaluate_arrays` dict ``m``."""
    row: dict[str, Any] = {"method": method, "gripper": GRIPPER_LABEL.get(gripper, gripper),
                           "rmse_f_axes": m["rmse_f_axes"], "rmse_t_axes": m["rmse_t_axes"],
                           "rmse_f": m["rmse_f"], "rmse_t": m["rmse_t"]}
    for ax in WRENCH_AXES:
        row[f"rmse_{ax}"] = m["rmse_axis"][ax]
    row["n"] = m["n"]
    return row


def write_report(rows: Sequence[dict[str, Any]], out_dir: str | os.PathLike[str], title: str = "",
                 left_out: Sequence[str] = (), odd_frames: Sequence[str] = ()) -> list[Path]:
    """``report.md`` (Table I style: method, gripper, RMSE_F and RMSE_T as the paper's table
    computed them (RMS over samples and axes), the same in the Euclidean form, then per axis)
    and ``report.csv`` (the same columns: ``rmse_f_axes``, ``rmse_t_axes``, ``rmse_f``,
    ``rmse_t`` (Euclidean), ``rmse_<axis>``, ``n``). ``left_out`` (samples left out, with
    their reasons) and ``odd_frames`` (evaluated frames far from the camera's size) are listed."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["method", "gripper"] + list(RMSE_KEYS) + [f"rmse_{a}" for a in WRENCH_AXES] + ["n"]
    with open(out / "report.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in cols})
    head = ["Method", "Gripper", "RMSE_F (N)", "RMSE_T (N·m)", "RMSE_F Euclidean (N)", "RMSE_T Euclidean (N·m)"] + [
        f"{a} RMSE ({'N' if a.startswith('F') else 'N·m'})" for a in WRENCH_AXES] + ["N"]
    lines = [f"# {title}" if title else "# Force and torque error", "",
             "| " + " | ".join(head) + " |", "|" + "|".join(["---"] * 2 + ["---:"] * (len(head) - 2)) + "|"]
    for r in rows:
        vals = [str(r["method"]), str(r["gripper"])] + [f"{r[k]:.3f}" for k in RMSE_KEYS]
        vals += [f"{r[f'rmse_{a}']:.3f}" for a in WRENCH_AXES] + [str(r["n"])]
        lines.append("| " + " | ".join(vals) + " |")
    lines += ["", "RMSE_F = sqrt(mean of (F_hat - F)^2 over the samples and Fx, Fy, Fz), as the paper's Table I computed "
              "it; RMSE_T likewise. The Euclidean form, sqrt(mean ||F_hat - F||^2), is sqrt(3) times larger.",
              "Mean-Guesser: the mean of the training targets; Zero-Guesser: always 0.", ""]
    if left_out:
        lines += [f"Left out as unreadable ({len(left_out)} sample(s); not replaced by a neighbour):", ""]
        lines += [f"- {p}" for p in left_out[:50]] + ([f"- and {len(left_out) - 50} more"] if len(left_out) > 50 else [])
        lines.append("")
    if odd_frames:
        hw = "x".join(map(str, CAMERA_FRAME_HW))
        lines += [f"Evaluated, but far from the camera's {hw} (H x W) frame size ({len(odd_frames)} sample(s)):", ""]
        lines += [f"- {p}" for p in odd_frames[:50]] + ([f"- and {len(odd_frames) - 50} more"] if len(odd_frames) > 50 else [])
        lines.append("")
    (out / "report.md").write_text("\n".join(lines), encoding="utf-8")
    return [out / "report.md", out / "report.csv"]
