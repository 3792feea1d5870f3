"""The int8 features of this CPU, and the warning when an int8 graph runs on another kind.

ONNX Runtime runs a QDQ graph's convolutions as uint8 activations times int8 weights (U8S8),
with a kernel picked from the CPU's features: on an x86 CPU without VNNI (AVX2, AVX-512
without VNNI) the kernels add pairs of byte products in 16-bit integers with saturation, with
AVX-VNNI, AVX-512 VNNI or AMX they do not (:mod:`estimator.deployment.int8_emulator` says where
in ONNX Runtime, and computes both). So an int8 graph's error depends on which kind of CPU runs
it: :func:`cpu_features` reads this CPU's flags, ``vfts-export --int8`` records them in the
graph it checked (:mod:`estimator.deployment.int8_check`), and :func:`cpu_mismatch` warns when
the graph runs on a CPU of the other kind.
"""

from __future__ import annotations

import os
import platform
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

__all__ = ["CpuFeatures", "cpu_features", "cpu_mismatch"]


@dataclass(frozen=True)
class CpuFeatures:
    """The int8-relevant features of a CPU, from the Linux ``/proc/cpuinfo`` flags.

    ``known`` is False where the flags could not be read (not Linux): every flag is False then.
    """

    model: str
    machine: str
    known: bool
    avx2: bool = False
    avx512f: bool = False
    avx512bw: bool = False
    avx512_vnni: bool = False
    avx_vnni: bool = False
    amx_int8: bool = False

    @property
    def x86(self) -> bool:
        """True on x86-64 / x86 (the only CPUs whose ONNX Runtime U8S8 kernels can saturate)."""
        return self.machine.lower() in ("x86_64", "amd64", "i386", "i686", "x86")

    @property
    def vnni(self) -> bool:
        """True where ONNX Runtime's U8S8 kernels add bytes straight into 32 bits (VNNI or AMX)."""
        return self.avx512_vnni or self.avx_vnni or self.amx_int8

    @property
    def u8s8_saturates(self) -> bool:
        """True where ONNX Runtime's U8S8 kernels add byte-product pairs in 16 bits (x86 without VNNI)."""
        return self.x86 and not self.vnni

    def summary(self) -> str:
        """One line: the model and each flag, e.g. ``'AMD EPYC ...: avx2 yes, avx512f yes, ...'``."""
        if not self.known:
            return f"{self.model} ({self.machine}): CPU flags unknown (no /proc/cpuinfo)"
        names = ("avx2", "avx512f", "avx512_vnni", "avx_vnni", "amx_int8")
        flags = ", ".join(f"{n} {'yes' if getattr(self, n) else 'no'}" for n in names)
        kind = "16-bit pair sums (saturate)" if self.u8s8_saturates else "no 16-bit pair sums"
        return f"{self.model}: {flags}; U8S8 kernels: {kind}"

    def as_metadata(self) -> dict[str, str]:
        """The features as ONNX metadata strings (``'1'`` / ``'0'``), keys ``int8_checked_<name>``."""
        out = {"int8_checked_cpu": self.model, "int8_checked_machine": self.machine}
        for name, value in asdict(self).items():
            if isinstance(value, bool) and name != "known":
                out[f"int8_checked_{name}"] = "1" if value else "0"
        out["int8_checked_vnni"] = "1" if self.vnni else "0"
        return out


def _cpu_model(lines: list[str]) -> str:
    for line in lines:
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine() or "unknown CPU"


def cpu_features(cpuinfo: str | os.PathLike[str] = "/proc/cpuinfo", machine: str | None = None) -> CpuFeatures:
    """The int8 features of this CPU (or of a saved ``/proc/cpuinfo`` file), read from its first ``flags`` line."""
    machine = machine or platform.machine()
    try:
        lines = Path(cpuinfo).read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return CpuFeatures(model=platform.processor() or machine or "unknown CPU", machine=machine, known=False)
    flags = set(next((ln.split(":", 1)[1].split() for ln in lines if ln.startswith("flags")), []))
    return CpuFeatures(model=_cpu_model(lines), machine=machine, known=bool(flags), avx2="avx2" in flags,
                       avx512f="avx512f" in flags, avx512bw="avx512bw" in flags,
                       avx512_vnni="avx512_vnni" in flags, avx_vnni="avx_vnni" in flags, amx_int8="amx_int8" in flags)


def cpu_mismatch(meta: dict[str, str], path: str | os.PathLike[str], cpu: CpuFeatures | None = None,
                 warn: bool = True) -> str | None:
    """A one-line warning when the int8 graph at ``path`` (its metadata ``meta``) runs on a CPU
    whose VNNI differs from the CPU it was checked on; None otherwise (an fp32 graph, an int8
    graph exported without a check, or a CPU whose flags are unknown). With ``warn`` it is also
    issued with :func:`warnings.warn`."""
    if "int8_checked_vnni" not in meta:
        return None
    cpu = cpu or cpu_features()
    if cpu.known and (meta["int8_checked_vnni"] == "1") != cpu.vnni:
        checked = meta.get("int8_checked_cpu", "?")
        figure = meta.get("int8_rmse_f_increase_other_emulated")
        emulated = f" (its RMSE_F increase there was only emulated: {100 * float(figure):+.2f} %)" if figure else ""
        message = (f"int8 graph {path} was checked on a CPU {'with' if meta['int8_checked_vnni'] == '1' else 'without'} "
                   f"VNNI ({checked}) and runs on one {'with' if cpu.vnni else 'without'} ({cpu.model}){emulated}; "
                   "export it again here with vfts-export --int8 to measure it on this CPU")
    else:
        return None
    if warn:
        warnings.warn(message, RuntimeWarning, stacklevel=3)
    return message
