"""The check ``vfts-export --int8`` makes before it keeps an int8 graph, and the record it leaves.

:func:`check_int8` runs the fp32 and the int8 network graphs on held-out frames (never
calibrated on) and compares their RMSE_F against the true wrenches: once with ONNX Runtime on
this machine, and once emulated (:class:`~estimator.deployment.int8_emulator.Int8Emulator`) for the other kind of
x86 CPU, so that an export made on a workstation with VNNI is also checked for a robot
computer without it (the Stretch RE1's i5-8259U has AVX2 and no VNNI) and the other way round.
The export is refused when either RMSE_F increase exceeds the limit (2 % by default, the goal of
``benchmarks/bench_live.py``).

The result goes into the graph's ONNX metadata (:func:`write_check_metadata`): the weights'
precision, the CPU features of the machine that checked it, and both RMSE_F figures.
:func:`~estimator.deployment.int8_cpu.cpu_mismatch` (called by
:class:`~estimator.deployment.backends.OnnxBackend`) reads it to warn when a graph runs on a CPU
whose VNNI differs from the checking machine's.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from estimator.deployment.backends import OnnxBackend
from estimator.deployment.int8_cpu import CpuFeatures, cpu_features
from estimator.deployment.int8_emulator import Int8Emulator
from estimator.evaluation.metrics import rmse_force

__all__ = ["DEFAULT_CHECK_FRAMES", "DEFAULT_MAX_RMSE_F_INCREASE", "Int8Check", "Int8CheckError", "check_int8",
           "read_check_metadata", "write_check_metadata"]

#: Held-out frames ``vfts-export --int8`` checks on unless told otherwise.
DEFAULT_CHECK_FRAMES = 50
#: The largest relative RMSE_F increase of int8 over fp32 an export may have (0.02: 2 %).
DEFAULT_MAX_RMSE_F_INCREASE = 0.02
#: Frames the emulator runs at once (bounds its memory: about 60 MB per 224-px frame).
_EMULATION_BATCH = 8


class Int8CheckError(ValueError):
    """An int8 graph whose RMSE_F increase over fp32 exceeds the limit (the message is one line)."""


@dataclass(frozen=True)
class Int8Check:
    """The RMSE_F (N) of fp32 and int8 on the check frames, here and on the other kind of CPU.

    ``rmse_f_int8`` is measured with ONNX Runtime on this machine (``cpu``); ``rmse_f_int8_other``
    is the emulated figure on an x86 CPU with VNNI when this one lacks it, without VNNI when
    this one has it (``other_vnni``). ``saturated`` counts the pair sums that saturate on a CPU
    without VNNI (emulated there, or 0 when this machine is the one without).
    """

    weights: str
    frames: int
    cpu: CpuFeatures
    rmse_f_fp32: float
    rmse_f_int8: float
    rmse_f_int8_other: float
    other_vnni: bool
    saturated: int

    @property
    def increase(self) -> float:
        """RMSE_F of int8 / RMSE_F of fp32 - 1, measured here."""
        return self.rmse_f_int8 / self.rmse_f_fp32 - 1.0

    @property
    def increase_other(self) -> float:
        """The same on the other kind of CPU, emulated."""
        return self.rmse_f_int8_other / self.rmse_f_fp32 - 1.0

    @property
    def worst(self) -> float:
        """The larger of :attr:`increase` and :attr:`increase_other`, the one held to the limit."""
        return max(self.increase, self.increase_other)

    def summary(self) -> str:
        """One line: both RMSE_F increases, which CPU each is for."""
        here = "with VNNI" if self.cpu.vnni else ("without VNNI" if self.cpu.x86 else "not x86")
        other = "with VNNI" if self.other_vnni else "without VNNI"
        return (f"weights {self.weights}: RMSE_F int8 {self.rmse_f_int8:.4g} N against fp32 {self.rmse_f_fp32:.4g} N "
                f"on {self.frames} held-out frames, {100 * self.increase:+.2f} % on this CPU ({here}), "
                f"{100 * self.increase_other:+.2f} % emulated on an x86 CPU {other}"
                + (f" ({self.saturated} saturated pair sums)" if not self.other_vnni else ""))


def _network_outputs(path: Path, x: np.ndarray) -> np.ndarray:
    backend = OnnxBackend(path, torch_threads=None, warn_cpu=False)
    return np.concatenate([backend(x[i:i + 1]) for i in range(len(x))])


def check_int8(fp32_path: str | os.PathLike[str], int8_path: str | os.PathLike[str], inputs: np.ndarray,
               wrenches: np.ndarray, weights: str, cpu: CpuFeatures | None = None) -> Int8Check:
    """Compare the plain fp32 and int8 network graphs (input ``image``) on held-out frames.

    Args:
        fp32_path: the fp32 graph (:func:`~estimator.deployment.export.export_onnx`).
        int8_path: the int8 graph (:func:`~estimator.deployment.quantize.quantize_onnx`).
        inputs: (N, 3, crop, crop) float32, the frames preprocessed as the checkpoint says.
        wrenches: (N, 6) the frames' true wrenches (N, N·m).
        weights: the weights' precision of the int8 graph (recorded, see :data:`~estimator.deployment.quantize.WEIGHT_MODES`).
        cpu: this machine's features (default :func:`~estimator.deployment.int8_cpu.cpu_features`).

    Raises:
        ValueError: inputs and wrenches of different lengths, or fewer than 2 frames.
    """
    x = np.ascontiguousarray(inputs, np.float32)
    truth = np.asarray(wrenches, np.float64)
    if len(x) != len(truth) or len(x) < 2:
        raise ValueError(f"check frames: {len(x)} inputs and {len(truth)} wrenches (need the same number, at least 2)")
    cpu = cpu or cpu_features()
    fp32 = _network_outputs(Path(fp32_path), x)
    int8 = _network_outputs(Path(int8_path), x)
    emulator = Int8Emulator(int8_path)
    saturate = not cpu.u8s8_saturates  # emulate the other kind of CPU
    parts = [emulator.run(x[i:i + _EMULATION_BATCH], saturate=saturate) for i in range(0, len(x), _EMULATION_BATCH)]
    other = np.concatenate([p.outputs for p in parts])
    return Int8Check(weights=weights, frames=len(x), cpu=cpu, rmse_f_fp32=rmse_force(fp32, truth),
                     rmse_f_int8=rmse_force(int8, truth), rmse_f_int8_other=rmse_force(other, truth),
                     other_vnni=not saturate, saturated=sum(p.total_saturated for p in parts))


# ----------------------------------------------------------------------------------------------
# The record in the graph


def write_check_metadata(path: str | os.PathLike[str], weights: str, check: Int8Check | None) -> None:
    """Record in the ONNX file at ``path`` (in place) its weights' precision and, if checked,
    the checking CPU's features (``int8_checked_*``) and both RMSE_F increases."""
    import onnx

    model = onnx.load(str(path))
    meta = {"vfts_int8_weights": weights}
    if check is not None:
        meta.update(check.cpu.as_metadata())
        meta.update({"int8_check_frames": str(check.frames), "int8_rmse_f_increase": f"{check.increase:.6f}",
                     "int8_rmse_f_increase_other_emulated": f"{check.increase_other:.6f}",
                     "int8_other_vnni": "1" if check.other_vnni else "0", "int8_check_summary": check.summary()})
    kept = [p for p in model.metadata_props if p.key not in meta]
    del model.metadata_props[:]
    model.metadata_props.extend(kept)
    for key, value in meta.items():
        model.metadata_props.add(key=key, value=value)
    onnx.save(model, str(path))


def read_check_metadata(path: str | os.PathLike[str]) -> dict[str, str]:
    """The ``vfts_int8_*`` / ``int8_*`` metadata of the ONNX file at ``path`` (empty for an fp32 graph)."""
    import onnx

    model = onnx.load(str(path), load_external_data=False)
    return {p.key: p.value for p in model.metadata_props if p.key.startswith(("vfts_int8_", "int8_"))}
