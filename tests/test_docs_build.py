"""The documentation site and its API reference build with warnings as errors, and the docstrings
it is rendered from are complete.

- ``mkdocs build --strict``: a broken link or anchor in ``docs/``, a docstring section that does
  not parse, an ``Args`` entry naming no parameter or one without a type fails.
- Every public module, class, function, method and property of the library has a docstring
  (griffe has no warning for a missing one, so this test is the check).
- Every Sphinx role in a docstring that names an object of the library names one that exists
  (a renamed or moved object leaves a broken reference; ``docs/api/sphinx_roles.py`` turns the
  roles into links on the rendered pages).

The ``docs`` extra (also in ``test``) installs mkdocs and mkdocstrings; without them the tests skip.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["robot_io", "controllers", "skills", "estimator"]

# mkdocs 1.6 and mkdocstrings-python 2.0 on this repository: the build takes about 10 s on 2 cores.
BUILD_TIMEOUT_S = 300


def _require(*modules: str) -> None:
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed (pip install -e '.[docs]')")


def _sphinx_roles() -> ModuleType:
    """The griffe extension beside the API pages (not a package: loaded from its file)."""
    path = ROOT / "docs" / "api" / "sphinx_roles.py"
    spec = importlib.util.spec_from_file_location("sphinx_roles", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _load_library():  # type: ignore[no-untyped-def]
    """The library packages as griffe reads them from this tree (static analysis, no import)."""
    import griffe

    loader = griffe.GriffeLoader(search_paths=[str(ROOT)])
    for package in PACKAGES:
        loader.load(package)
    loader.resolve_aliases(implicit=False, external=False)
    return loader.modules_collection


def test_docs_build_strict(tmp_path: Path) -> None:
    _require("mkdocs", "mkdocstrings_handlers.python")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(ROOT / "mkdocs.yml"),
         "--site-dir", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S,
    )
    assert proc.returncode == 0, f"mkdocs build --strict failed (exit {proc.returncode}):\n{proc.stdout}{proc.stderr}"
    for page in ("api/robot_io", "api/controllers", "api/skills", "api/estimator.model"):
        assert (tmp_path / "site" / page / "index.html").is_file(), f"no {page} page in the built site"


def test_public_objects_have_docstrings() -> None:
    _require("griffe")
    roles = _sphinx_roles()
    collection = _load_library()
    missing = []
    for package in PACKAGES:
        for obj in roles.defined_objects(collection[package]):
            if any(part.startswith("_") for part in obj.path.split(".")):
                continue
            if (obj.is_module or obj.is_class or obj.is_function or "property" in obj.labels) and not obj.docstring:
                missing.append(f"{obj.filepath.relative_to(ROOT)}:{obj.lineno or 1}: {obj.path}")
    assert not missing, f"{len(missing)} public objects without a docstring:\n" + "\n".join(sorted(missing))


def test_docstring_references_resolve() -> None:
    _require("griffe")
    import estimator

    roles = _sphinx_roles()
    # `estimator` makes its names on first use (PEP 562), which griffe cannot see.
    lazy = {f"estimator.{name}" for name in estimator.__all__}
    broken = roles.broken_references(_load_library(), PACKAGES, known=lazy)
    assert not broken, f"{len(broken)} docstring references name nothing:\n" + "\n".join(broken)
