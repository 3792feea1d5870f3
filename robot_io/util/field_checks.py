"""Dataclass fields checked against their annotations: the type checks of every config.

Every config of the library is a (frozen) dataclass that derives from
:class:`~robot_io.util.config.ConfigBase` and calls :func:`check_fields` first thing in its
``__post_init__``; the class then checks only its *values* (ranges, relations between fields:
physics, written by hand), never the types.

Rules :func:`check_fields` applies, per field, from its annotation (string annotations are
resolved with :func:`typing.get_type_hints`; the result is compiled once per class and cached):

- ``float``: a real number (an int is accepted and kept as given), never a bool; finite unless
  the field's metadata says ``allow_inf=True`` (then +-inf pass; NaN never does).
- ``int``: an integer, never a bool or a float (``2.0`` is refused); numpy integers become int.
- ``bool``: True or False (numpy's bool becomes bool); ``str``: a str; ``Path``: a str or
  path-like, made a :class:`~pathlib.Path`.
- ``X | None``: None or an X. ``Literal[...]``: one of the values. An :class:`~enum.Enum`: a
  member, or its value or name (made the member).
- ``tuple[X, ...]`` / ``tuple[X, Y]``: a tuple, list or 1-D array (made a tuple) of that length.
  ``list[X]``: a list or tuple (made a list). ``Mapping[K, V]`` / ``dict[K, V]``: a mapping
  whose keys and values are checked (a new dict only when a value had to be converted).
- a dataclass: an instance, or a mapping of its fields (built with :func:`from_dict`).
- ``numpy.ndarray``: an array, or a (nested) list of numbers (made a float64 array).
- ``Any`` / ``object``: anything. Other classes: an instance of them.

Field metadata (``field(metadata={...})``): ``unit`` (named in the messages, e.g. ``"N"``) and
``allow_inf``. A mismatch raises :class:`ConfigError` (a ``ValueError`` and a ``TypeError``)
naming the class, the field, what was expected and what was given, e.g.
``SafetyConfig.force_limit: expected a finite float in N, got 'abc' (str)``.

:func:`from_dict` builds a dataclass from a mapping with the same checks (a nested dataclass
given as a mapping is built by it too) and refuses unknown keys, naming them with a close match
and the valid keys (:func:`unknown_keys_message`).
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import math
import numbers
import os
import types
from collections.abc import Mapping, MutableMapping
from pathlib import Path
from typing import Any, Callable, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

import numpy as np

from robot_io.util.validation import short_repr

__all__ = ["ConfigError", "check_fields", "from_dict", "unknown_keys_message"]

T = TypeVar("T")


class ConfigError(ValueError, TypeError):
    """A config value of the wrong type, an unknown key or an unreadable config file.

    Both a ``ValueError`` (a value that does not fit, as a class's own range checks raise) and a
    ``TypeError`` (a value of the wrong type).
    """


class _Mismatch(Exception):
    """Internal: a value that does not fit a checker; ``where`` is the path inside the field."""

    def __init__(self, noun: str, value: object, where: str = "", detail: str | None = None) -> None:
        super().__init__(noun)
        self.noun, self.value, self.where, self.detail = noun, value, where, detail

    def inside(self, step: str) -> _Mismatch:
        """This mismatch, one level deeper (``step``: ``"[2]"`` or ``"['lift']"``)."""
        self.where = step + self.where
        return self

    def message(self, name: str) -> str:
        if self.detail is not None:
            return f"{name}{self.where}: {self.detail}"
        v = self.value
        return f"{name}{self.where}: expected {_a(self.noun)}, got {short_repr(v)} ({type(v).__name__})"


def _a(noun: str) -> str:
    """``noun`` with its article ("a finite float", "an int"; "one of ..." and "true or false" bare)."""
    if noun.startswith(("one of", "true or false", "None", "anything")):
        return noun
    return ("an " if noun[0].lower() in "aeiou" else "a ") + noun


def _plural(noun: str) -> str:
    """``noun`` for several items ("finite floats in N", "strings", "items (a str or None)")."""
    if " in " in noun and " or " not in noun:
        head, unit = noun.split(" in ", 1)
        return f"{_plural(head)} in {unit}"
    if noun == "true or false":
        return "bools"
    if noun == "str":
        return "strings"
    if " or " in noun or noun.startswith("one of") or " of " in noun:
        return f"items ({_a(noun)})"
    return noun + "s"


Checker = Callable[[Any], Any]

_isfinite = math.isfinite
_Real, _Integral = numbers.Real, numbers.Integral


# ---------------------------------------------------------------------------- scalar checkers
def _float_checker(allow_inf: bool, unit: str | None) -> tuple[Checker, str]:
    noun = ("float" if allow_inf else "finite float") + (f" in {unit}" if unit else "")

    def check(v: Any) -> Any:
        t = type(v)
        if t is float:
            if _isfinite(v) or (allow_inf and v == v):
                return v
        elif t is int:
            return v
        elif isinstance(v, _Real) and t is not bool and not isinstance(v, np.bool_):
            if _isfinite(v) or (allow_inf and v == v):
                return v
        raise _Mismatch(noun, v)

    return check, noun


def _int_checker(unit: str | None) -> tuple[Checker, str]:
    noun = "int" + (f" in {unit}" if unit else "")

    def check(v: Any) -> Any:
        t = type(v)
        if t is int:
            return v
        if isinstance(v, _Integral) and t is not bool:
            return int(v)
        raise _Mismatch(noun, v)

    return check, noun


def _bool_check(v: Any) -> Any:
    if v is True or v is False:
        return v
    if isinstance(v, np.bool_):
        return bool(v)
    raise _Mismatch("true or false", v)


def _str_check(v: Any) -> Any:
    if isinstance(v, str):
        return v
    raise _Mismatch("str", v)


def _path_check(v: Any) -> Any:
    if isinstance(v, Path):
        return v
    if isinstance(v, (str, os.PathLike)):
        return Path(v)
    raise _Mismatch("path", v)


def _class_checker(cls: type) -> tuple[Checker, str]:
    noun = cls.__name__

    def check(v: Any) -> Any:
        if isinstance(v, cls):
            return v
        raise _Mismatch(noun, v)

    return check, noun


_ARRAY = "numpy array (or a nested list of numbers)"


def _array_check(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v
    if isinstance(v, (list, tuple)):
        try:
            return np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            pass
    raise _Mismatch(_ARRAY, v)


def _literal_checker(values: tuple[Any, ...]) -> tuple[Checker, str]:
    noun = "one of " + ", ".join(map(repr, values))
    allowed = {(type(x), x) for x in values}

    def check(v: Any) -> Any:
        try:
            if (type(v), v) in allowed:
                return v
        except TypeError:  # unhashable
            pass
        raise _Mismatch(noun, v)

    return check, noun


def _enum_checker(cls: type[enum.Enum]) -> tuple[Checker, str]:
    noun = "one of " + ", ".join(repr(m.value) for m in cls)

    def check(v: Any) -> Any:
        if isinstance(v, cls):
            return v
        try:
            return cls(v)
        except (ValueError, TypeError):
            pass
        if isinstance(v, str) and v in cls.__members__:
            return cls.__members__[v]
        raise _Mismatch(noun, v)

    return check, noun


def _dataclass_checker(cls: type) -> tuple[Checker, str]:
    noun = f"{cls.__name__} (or a mapping of its fields)"

    def check(v: Any) -> Any:
        if isinstance(v, cls):
            return v
        if isinstance(v, Mapping):
            try:
                return from_dict(cls, v)
            except ConfigError as exc:
                raise _Mismatch(noun, v, detail=str(exc)) from None
        raise _Mismatch(noun, v)

    return check, noun


# ------------------------------------------------------------------------- container checkers
def _optional_checker(inner: Checker, noun: str) -> tuple[Checker, str]:
    noun_or_none = f"{noun} or None"

    def check(v: Any) -> Any:
        if v is None:
            return v
        try:
            return inner(v)
        except _Mismatch as m:
            if not m.where and m.detail is None:
                m.noun = noun_or_none
            raise

    return check, noun_or_none


def _union_checker(options: list[tuple[Checker, str]]) -> tuple[Checker, str]:
    noun = " or ".join(n for _, n in options)

    def check(v: Any) -> Any:
        for chk, _ in options:
            try:
                return chk(v)
            except _Mismatch:
                continue
        raise _Mismatch(noun, v)

    return check, noun


def _sequence_items(v: Any, noun: str) -> tuple[Any, ...] | list[Any]:
    if isinstance(v, (tuple, list)):
        return v
    if isinstance(v, np.ndarray) and v.ndim == 1:
        return v.tolist()
    raise _Mismatch(noun, v)


def _tuple_checker(items: list[tuple[Checker, str]] | None, rest: tuple[Checker, str] | None) -> tuple[Checker, str]:
    if rest is not None:
        item_check, item_noun = rest
        noun = f"tuple of {_plural(item_noun)}"
    else:
        assert items is not None
        nouns = [n for _, n in items]
        noun = (f"tuple of {len(items)} {_plural(nouns[0])}" if len(set(nouns)) == 1
                else f"tuple ({', '.join(nouns)})")
    n_items = None if items is None else len(items)

    def check(v: Any) -> Any:
        seq = _sequence_items(v, noun)
        if n_items is not None and len(seq) != n_items:
            raise _Mismatch(noun, v)
        out = []
        same = type(seq) is tuple
        for i, x in enumerate(seq):
            try:
                y = item_check(x) if items is None else items[i][0](x)
            except _Mismatch as m:
                raise m.inside(f"[{i}]") from None
            same = same and y is x
            out.append(y)
        return v if same else tuple(out)

    return check, noun


def _list_checker(item: tuple[Checker, str]) -> tuple[Checker, str]:
    item_check, item_noun = item
    noun = f"list of {_plural(item_noun)}"

    def check(v: Any) -> Any:
        if not isinstance(v, (list, tuple)):
            raise _Mismatch(noun, v)
        out = []
        for i, x in enumerate(v):
            try:
                out.append(item_check(x))
            except _Mismatch as m:
                raise m.inside(f"[{i}]") from None
        return out

    return check, noun


def _mapping_checker(key: tuple[Checker, str] | None, value: tuple[Checker, str] | None) -> tuple[Checker, str]:
    noun = "mapping" if key is None else f"mapping of {key[1]} to {value[1]}"  # type: ignore[index]

    def check(v: Any) -> Any:
        if not isinstance(v, Mapping):
            raise _Mismatch(noun, v)
        if key is None or value is None:
            return v
        changed = False
        out = {}
        for k, x in v.items():
            try:
                key[0](k)
                y = value[0](x)
            except _Mismatch as m:
                raise m.inside(f"[{k!r}]") from None
            changed = changed or y is not x
            out[k] = y
        return out if changed else v

    return check, noun


# ----------------------------------------------------------------------------------- compiling
def _compile(hint: Any, meta: Mapping[str, Any]) -> tuple[Checker, str] | None:
    """A checker and its noun for the annotation ``hint``; None: anything goes."""
    unit = meta.get("unit")
    if hint is Any or hint is object:
        return None
    if hint is float:
        return _float_checker(bool(meta.get("allow_inf", False)), unit)
    if hint is bool:
        return _bool_check, "true or false"
    if hint is int:
        return _int_checker(unit)
    if hint is str:
        return _str_check, "str"
    origin, args = get_origin(hint), get_args(hint)
    if origin is Union or origin is types.UnionType:
        rest = [a for a in args if a is not type(None)]
        inner = [_compile(a, meta) for a in rest]
        if any(c is None for c in inner):
            return None
        one = inner[0] if len(inner) == 1 else _union_checker(inner)  # type: ignore[arg-type]
        return _optional_checker(*one) if len(rest) < len(args) else one  # type: ignore[misc]
    if origin is Literal:
        return _literal_checker(args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return _tuple_checker(None, _compile(args[0], meta) or (lambda v: v, "value"))
        return _tuple_checker([_compile(a, meta) or (lambda v: v, "value") for a in args], None)
    if origin is list:
        return _list_checker((_compile(args[0], meta) or (lambda v: v, "value")) if args else (lambda v: v, "value"))
    if origin in (dict, Mapping, MutableMapping):
        if not args:
            return _mapping_checker(None, None)
        k, v = (_compile(a, meta) for a in args)
        return _mapping_checker(k or (lambda x: x, "value"), v or (lambda x: x, "value"))
    if hint in (dict, Mapping):
        return _mapping_checker(None, None)
    if hint is tuple:
        return _tuple_checker(None, (lambda v: v, "value"))
    if isinstance(hint, type):
        if issubclass(hint, Path):
            return _path_check, "path"
        if issubclass(hint, enum.Enum):
            return _enum_checker(hint)
        if dataclasses.is_dataclass(hint):
            return _dataclass_checker(hint)
        if hint is np.ndarray:
            return _array_check, _ARRAY
        return _class_checker(hint)
    if origin is os.PathLike:  # os.PathLike[str]
        return _class_checker(origin)
    raise TypeError(f"typed_config cannot check the annotation {hint!r}")


@dataclasses.dataclass(frozen=True)
class _Spec:
    """What is cached per class: the checker of each checked field, the init field names."""

    checks: tuple[tuple[str, Checker], ...]
    names: frozenset[str]


#: The one piece of module state: each config class's compiled checks (annotations resolved once).
_SPECS: dict[type, _Spec] = {}


def _spec(cls: type) -> _Spec:
    spec = _SPECS.get(cls)
    if spec is not None:
        return spec
    try:
        hints = get_type_hints(cls)
    except NameError as exc:
        raise TypeError(f"{cls.__name__}: cannot resolve its annotations ({exc})") from exc
    checks = []
    for f in dataclasses.fields(cls):
        compiled = _compile(hints[f.name], f.metadata)
        if compiled is not None:
            checks.append((f.name, compiled[0]))
    spec = _Spec(tuple(checks), frozenset(f.name for f in dataclasses.fields(cls) if f.init))
    _SPECS[cls] = spec
    return spec


# ------------------------------------------------------------------------------------- the API
def check_fields(obj: Any) -> None:
    """Check every field of the dataclass instance ``obj`` against its annotation (the rules in
    the module docstring), converting in place where a rule says so (lists to tuples, mappings
    to nested dataclasses, numpy integers to int).

    Raises:
        ConfigError: naming ``<class>.<field>``, the expected type and the value given.
    """
    cls = type(obj)
    spec = _SPECS.get(cls) or _spec(cls)
    for name, check in spec.checks:
        v = getattr(obj, name)
        try:
            new = check(v)
        except _Mismatch as m:
            raise ConfigError(m.message(f"{cls.__name__}.{name}")) from None
        if new is not v:
            object.__setattr__(obj, name, new)


def unknown_keys_message(what: str, unknown: list[str], known: frozenset[str] | set[str]) -> str:
    """``unknown <what> keys: ['x'] (did you mean 'y' for 'x'?); valid keys: a, b``."""
    hints = []
    for k in unknown[:8]:  # hints for the first few (a config of a million stray keys stays quick)
        close = difflib.get_close_matches(k, sorted(known), n=1)
        if close:
            hints.append(f"{close[0]!r} for {k!r}")
    hint = f" (did you mean {', '.join(hints)}?)" if hints else ""
    return f"unknown {what} keys: {short_repr(unknown)}{hint}; valid keys: {', '.join(sorted(known))}"


def from_dict(cls: type[T], data: Mapping[str, Any], *, where: str = "") -> T:
    """A ``cls`` from a mapping of its fields (missing keys take the defaults).

    Nested dataclasses may be given as mappings, tuples as lists (converted by
    :func:`check_fields`). ``where`` (e.g. a file name or a parent key) prefixes the messages.

    Raises:
        ConfigError: ``data`` is not a mapping, has unknown keys (named, with a close match and
            the valid keys), or a value of the wrong type (named).
        ValueError: a value out of range (the class's own checks).
    """
    prefix = f"{where}: " if where else ""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{prefix}{cls.__name__} needs a mapping of its fields, got {type(data).__name__}")
    spec = _SPECS.get(cls) or _spec(cls)
    unknown = sorted(str(k) for k in data if k not in spec.names)
    if unknown:
        raise ConfigError(prefix + unknown_keys_message(cls.__name__, unknown, spec.names))
    try:
        obj = cls(**data)
        check_fields(obj)  # for a dataclass whose __post_init__ does not (idempotent otherwise)
    except ConfigError as exc:
        if where:
            raise ConfigError(f"{prefix}{exc}") from None
        raise
    return obj
