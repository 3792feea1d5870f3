"""Ground truth stays in the simulator: no controller, skill or estimator takes or returns it.

The judges (:mod:`robot_io.sim.judges`) score a run against the truth by observing the simulated
world from outside; the library's own functions and results know only what a real robot's
sensing gives. Checked on every public function, method and dataclass of the library.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re

import pytest

from test_import_graph import GRAPH, _is_library

#: A name that carries the truth: ``truth``, ``true_force``, ``ground_truth``, ``simulated``...
TRUTH = re.compile(r"(^|_)(truth|true_[a-z]+|simulated|ground_truth)($|_)")
#: Modules that need an optional dependency a test machine may lack (stretch_body).
OPTIONAL = ("robot_io.stretch",)


def _library_modules() -> list[str]:
    return sorted(m for m in GRAPH if _is_library(m) and not m.startswith(OPTIONAL))


def _names(obj: object) -> list[str]:
    found: list[str] = []
    if dataclasses.is_dataclass(obj) and isinstance(obj, type):
        found += [f.name for f in dataclasses.fields(obj)]
    if callable(obj):
        try:
            found += list(inspect.signature(obj).parameters)
        except (TypeError, ValueError):
            pass
    return found


@pytest.mark.parametrize("module", _library_modules())
def test_no_library_name_carries_the_truth(module: str) -> None:
    mod = importlib.import_module(module)
    bad = []
    for name, obj in vars(mod).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module:
            continue
        members = [(name, obj)]
        if isinstance(obj, type):
            members += [(f"{name}.{k}", v) for k, v in vars(obj).items() if not k.startswith("_") and callable(v)]
        for label, member in members:
            bad += [f"{label}({p})" for p in _names(member) if TRUTH.search(p)]
    assert not bad, f"{module}: {', '.join(bad)}"


def test_the_check_sees_a_truth_parameter() -> None:
    def wipe(robot: object, truth: object = None) -> None:
        """A wipe that would take the truth."""

    assert any(TRUTH.search(p) for p in _names(wipe))
    assert not TRUTH.search("trusted") and not TRUTH.search("construct")
