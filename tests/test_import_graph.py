"""The package layout, checked on the source: who may import whom.

Every ``import`` statement of every module counts, also those inside functions (a lazy import
is still a dependency). The layers, from the ground up:

- the library: ``robot_io`` (without ``robot_io.sim``), ``controllers`` above it, ``skills``
  (without its harness and command-line tools) above that, ``estimator`` (without its synthetic
  data and command-line tools) beside ``controllers`` and ``skills``;
- above the library: the simulator (``robot_io.sim``), the harness (``skills.harness``), the
  synthetic data (``estimator.synthetic``) and the command-line tools (``skills.cli``,
  ``estimator.cli``); then examples, benchmarks and tests.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("robot_io", "controllers", "skills", "estimator")
#: Subpackages that exercise the library (the simulator, the harness, the tools): above it.
ABOVE = ("robot_io.sim", "skills.harness", "skills.cli", "estimator.synthetic", "estimator.cli")
#: For each library package, the packages its modules may import (besides its own).
ALLOWED = {
    "robot_io": set(),
    "controllers": {"robot_io"},
    "skills": {"robot_io", "controllers"},
    "estimator": {"robot_io"},
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Absolute names of every module ``path`` imports (a ``from X import y`` counts ``X`` and
    ``X.y``, since ``y`` may be a submodule)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


def _library_modules() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            graph[_module_name(path)] = _imports(path)
    return graph


GRAPH = _library_modules()
KNOWN = set(GRAPH)
#: What exercises the library: the examples, benchmarks and tests (and their helper modules).
EXERCISERS = {"examples", "benchmarks", "tests"} | {p.stem for d in ("examples", "benchmarks", "tests")
                                                   for p in (ROOT / d).rglob("*.py")} | {"stretch_body"}


def _within(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def _is_library(module: str) -> bool:
    return not any(_within(module, above) for above in ABOVE)


def _project(names: set[str]) -> set[str]:
    """The project's modules among ``names`` (a ``from pkg import name`` of a function is dropped)."""
    return {n for n in names if n in KNOWN}


def test_the_graph_sees_the_whole_tree() -> None:
    assert len(GRAPH) > 100 and "skills.blanket" in GRAPH and "robot_io.sim.mock" in GRAPH
    assert "robot_io.sim" in _project(GRAPH["skills.harness.trials"])


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if _is_library(m)))
def test_the_library_imports_nothing_above_it(module: str) -> None:
    """No library module imports the simulator, the harness, the tools, or another package's
    layer above its own."""
    top = module.split(".")[0]
    bad = [f"{name} (an example, benchmark or test)" for name in sorted(GRAPH[module])
           if name.split(".")[0] in EXERCISERS - {"stretch_body"}]
    for name in sorted(_project(GRAPH[module])):
        other = name.split(".")[0]
        if not _is_library(name):
            bad.append(f"{name} (above the library)")
        elif other != top and other not in ALLOWED[top]:
            bad.append(f"{name} ({top} may import only {sorted(ALLOWED[top]) or 'itself'})")
    assert not bad, f"{module} imports {', '.join(bad)}"


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected set of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _without_packages(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Module-to-module edges, leaving out edges into a package ``__init__`` (which only
    re-exports) and a package's own edges into its children."""
    packages = {m for m in graph if (ROOT / m.replace(".", "/") / "__init__.py").exists()}
    return {m: {n for n in _project(names) if n not in packages and n != m}
            for m, names in graph.items() if m not in packages}


def test_no_module_circle() -> None:
    assert _cycles(_without_packages(GRAPH)) == []


def test_the_estimators_subpackages_form_no_circle() -> None:
    sub: dict[str, set[str]] = defaultdict(set)
    for module, names in _without_packages(GRAPH).items():
        if module.startswith("estimator.") and module.count(".") >= 2:
            for name in names:
                if name.startswith("estimator.") and name.count(".") >= 2:
                    a, b = ".".join(module.split(".")[:2]), ".".join(name.split(".")[:2])
                    if a != b:
                        sub[a].add(b)
    assert _cycles(dict(sub)) == [], dict(sub)


def test_the_cycle_finder_finds_a_circle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
