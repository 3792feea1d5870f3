"""A griffe extension for the API reference: the docstrings' Sphinx roles as links.

The docstrings cross-reference with Sphinx roles (``:class:`~robot_io.WrenchEstimate```,
``:mod:`.layout```, ``:meth:`WipePlan.across```), which Markdown would print as they are. This
rewrites each role, before mkdocstrings renders the docstring, into an optional autorefs
cross-reference: a link where the target is rendered somewhere in the reference, inline code
where it is not (a private helper, an outside library). The target is resolved the way Sphinx
does: a leading ``.`` from the current module or its package, a bare name from the scopes
around the docstring (the class, the module, the packages above), a dotted name as written;
``~`` shows only the last part.

mkdocs.yml loads it (``extensions`` of the Python handler); it is no part of the library.
"""

from __future__ import annotations

import builtins
import html
import importlib.util
import re
from typing import Any

import griffe

#: A Sphinx role in a docstring: ``:kind:`target``` with an optional ``~`` (or ``!``) in front.
ROLE = re.compile(r":(?:py:)?(?P<kind>mod|class|func|meth|data|attr|exc|obj|const):`(?P<mark>[~!]?)(?P<target>[^`]+)`")
#: A role's ``title <target>`` form.
TITLED = re.compile(r"(?P<title>.*?)\s*<(?P<target>[^<>]+)>", flags=re.DOTALL)


def _module_of(obj: griffe.Object) -> griffe.Module:
    return obj if isinstance(obj, griffe.Module) else obj.module


def lookup(collection: griffe.ModulesCollection, path: str) -> griffe.Object | None:
    """The object at the dotted ``path`` (inherited members and aliases followed), or None
    where nothing loaded is there."""
    parts = path.split(".")
    try:
        obj: griffe.Object | griffe.Alias = collection[parts[0]]
        for part in parts[1:]:
            if isinstance(obj, griffe.Alias):
                obj = obj.final_target
            members = obj.all_members if isinstance(obj, griffe.Class) else obj.members
            obj = members[part]
        return obj.final_target if isinstance(obj, griffe.Alias) else obj
    except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None


def resolve_target(obj: griffe.Object, target: str, collection: griffe.ModulesCollection) -> str:
    """The full dotted path a role's ``target`` names, seen from ``obj``'s docstring.

    A target this cannot place comes back as written, so autorefs tries it as a full path.
    """
    if target.startswith("."):
        module = _module_of(obj)
        bases = [module.path] + ([module.parent.path] if module.parent is not None else [])
        for base in bases:
            if lookup(collection, base + target) is not None:
                return base + target
        return bases[0] + target
    head, _, rest = target.partition(".")
    tail = "." + rest if rest else ""
    scope: griffe.Object | None = obj
    while scope is not None:
        if scope.name == head:
            return scope.path + tail
        member = scope.members.get(head)
        if member is not None:
            return (member.target_path if isinstance(member, griffe.Alias) else member.path) + tail
        if isinstance(scope, griffe.Class):
            try:
                inherited = head in scope.inherited_members
            except (griffe.AliasResolutionError, griffe.CyclicAliasError):
                inherited = False
            if inherited:
                return scope.path + "." + target
        scope = scope.parent
    if head in collection.members:
        return target
    # As Sphinx does for a name no scope holds: the one object of that name in the loaded
    # packages (a class or module when the target goes on past it, so `time.monotonic` is not a
    # field `time`).
    found = [path for package in collection.members.values() if isinstance(package, griffe.Module)
             for path in _paths_by_name(package).get(head, [])]
    if len(found) == 1:
        if not rest or isinstance(lookup(collection, found[0]), (griffe.Class, griffe.Module)):
            return found[0] + tail
    return target


_BY_NAME: dict[int, tuple[griffe.Module, dict[str, list[str]]]] = {}


def _paths_by_name(package: griffe.Module) -> dict[str, list[str]]:
    """The paths of the objects defined in ``package``, by name (built once per package)."""
    cached = _BY_NAME.get(id(package))
    if cached is None or cached[0] is not package:
        names: dict[str, list[str]] = {}
        for obj in defined_objects(package):
            names.setdefault(obj.name, []).append(obj.path)
        cached = _BY_NAME[id(package)] = (package, names)
    return cached[1]


def defined_objects(root: griffe.Object) -> list[griffe.Object]:
    """``root`` and every object defined under it: modules, classes, functions, attributes
    (not the names they import)."""
    found, stack = [], [root]
    while stack:
        obj = stack.pop()
        found.append(obj)
        stack.extend(m for m in obj.members.values() if not isinstance(m, griffe.Alias))
    return found


def role_target(match: re.Match[str]) -> tuple[str, str]:
    """A role's target as written and the text to show for it (``~`` keeps the last part)."""
    target = match["target"].strip()
    titled = TITLED.fullmatch(target)
    if titled:
        return titled["target"].strip(), " ".join(titled["title"].split())
    shown = target.lstrip(".").rsplit(".", 1)[-1] if match["mark"] == "~" else target
    return target, shown + ("()" if match["kind"] in {"func", "meth"} else "")


def rewrite(obj: griffe.Object, text: str, collection: griffe.ModulesCollection) -> str:
    """``text`` with each Sphinx role replaced by an optional autorefs cross-reference."""

    def replace(match: re.Match[str]) -> str:
        target, shown = role_target(match)
        identifier = resolve_target(obj, target, collection)
        return (f'<autoref identifier="{html.escape(identifier)}" optional>'
                f"<code>{html.escape(shown)}</code></autoref>")

    return ROLE.sub(replace, text)


def _documented_attribute(collection: griffe.ModulesCollection, path: str) -> bool:
    """Whether ``path`` is an attribute its class's docstring lists under ``Attributes:`` (one
    set outside ``__init__``, which griffe does not see)."""
    owner, _, name = path.rpartition(".")
    cls = lookup(collection, owner)
    if not isinstance(cls, griffe.Class) or cls.docstring is None:
        return False
    sections = cls.docstring.parse("google", warnings=False)
    return any(s.kind is griffe.DocstringSectionKind.attributes and any(a.name == name for a in s.value)
               for s in sections)


def broken_references(collection: griffe.ModulesCollection, packages: list[str],
                      known: set[str] = frozenset()) -> list[str]:
    """Each role in the docstrings of ``packages`` that names nothing, as ``owner: role ->
    resolved target``: a target in one of ``packages`` that is not there (a renamed or moved
    object), or one that resolves nowhere and starts with neither a builtin nor an importable
    module (a bare ``:meth:`sleep``` in a module docstring, a typo).

    ``known`` holds targets that exist though griffe cannot see them (names a package makes
    on first use, in its ``__getattr__``).
    """
    broken = []
    for package in packages:
        for obj in defined_objects(collection[package]):
            if obj.docstring is None:
                continue
            for match in ROLE.finditer(obj.docstring.value):
                path = resolve_target(obj, role_target(match)[0], collection)
                if path in known:
                    continue
                head = path.split(".")[0]
                if head in packages:
                    ok = lookup(collection, path) is not None or _documented_attribute(collection, path)
                else:
                    ok = hasattr(builtins, head) or _importable(head)
                if not ok:
                    broken.append(f"{obj.path}: {' '.join(match.group(0).split())} -> {path}")
    return broken


def _importable(name: str) -> bool:
    """Whether ``name`` is a module Python can find (found, not imported)."""
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring in a package once it is loaded."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        """Rewrite the docstrings of ``pkg`` and everything defined in it (aliases are skipped:
        their targets' docstrings are rewritten where those are defined)."""
        for obj in defined_objects(pkg):
            if obj.docstring is not None:
                obj.docstring.value = rewrite(obj, obj.docstring.value, loader.modules_collection)
