"""One way to configure: typed dataclasses checked against their annotations, loaded from YAML.

Every config of the library is a (frozen) dataclass that derives from :class:`ConfigBase` and
calls :func:`check_fields` first thing in its ``__post_init__``; the class then checks only
its *values* (ranges, relations between fields: physics, written by hand), never the types.
The type rules, and :func:`from_dict`, are :mod:`robot_io.util.field_checks`; YAML is parsed by
:func:`~robot_io.util.bounded_yaml.yaml_load` (bounded in depth and size). This module is the
whole interface, theirs included: :func:`to_dict` gives plain YAML/JSON-safe values,
:func:`read_yaml` the mapping in a YAML file, :func:`load_yaml` a config from one, and
:class:`ConfigBase` the three as each class's methods. See ``docs/configuration.md``.

A mismatch raises :class:`ConfigError` (a ``ValueError`` and a ``TypeError``) naming the class,
the field, what was expected and what was given, e.g.
``SafetyConfig.force_limit: expected a finite float in N, got 'abc' (str)``.
"""

from __future__ import annotations

import dataclasses
import enum
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

from robot_io.util.bounded_yaml import YAML_MAX_DEPTH, YAML_MAX_NODES, YamlLimitError, yaml_load
from robot_io.util.field_checks import ConfigError, check_fields, from_dict, unknown_keys_message

__all__ = ["ConfigBase", "ConfigError", "check_fields", "from_dict", "load_yaml", "read_yaml", "to_dict",
           "unknown_keys_message", "YAML_MAX_DEPTH", "YAML_MAX_NODES", "YamlLimitError", "yaml_load"]

T = TypeVar("T")


def to_dict(obj: Any) -> Any:
    """Plain YAML/JSON-safe values of a dataclass instance (recursively): nested dataclasses
    and mappings become dicts, tuples and arrays lists, enums their values, paths strings,
    numpy scalars Python numbers. :func:`from_dict` inverts it."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, enum.Enum):
        return to_dict(obj.value)
    if isinstance(obj, (str, bool, int, float)) or obj is None:
        return obj
    if isinstance(obj, Mapping):
        return {to_dict(k): to_dict(v) for k, v in obj.items()}
    if isinstance(obj, (tuple, list)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"to_dict cannot turn a {type(obj).__name__} into plain data: {obj!r}")


def read_yaml(path: str | os.PathLike[str], what: str = "config") -> dict[str, Any]:
    """The mapping in the YAML file at ``path`` (read with :func:`yaml_load`; an empty file
    gives ``{}``). ``what`` names the config in the messages (e.g. ``"SceneConfig"``).

    Raises:
        FileNotFoundError: no file at ``path`` (named).
        ConfigError: the file cannot be read, is not valid YAML (file, line and column named)
            or does not hold a mapping.
    """
    p = Path(path)
    if not p.is_file():
        if p.exists():
            raise ConfigError(f"{what} file {str(p)!r} is not a file")
        raise FileNotFoundError(f"{what} file not found: {str(p)!r}")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{what} file {str(p)!r} cannot be read: {exc}") from exc
    try:
        data = yaml_load(text)
    except YamlLimitError as exc:
        raise ConfigError(f"{what} file {str(p)!r}: refused, {exc}") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"{what} file {str(p)!r}{at}: not valid YAML: {problem}") from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{what} file {str(p)!r} must hold a mapping of keys to values, got {type(data).__name__}")
    return data


def load_yaml(cls: type[T], path: str | os.PathLike[str]) -> T:
    """A ``cls`` from the YAML file at ``path``: :func:`read_yaml`, then :func:`from_dict`
    (messages prefixed with the file name; an empty file gives the defaults).

    Raises:
        FileNotFoundError: no file at ``path`` (named).
        ConfigError: the file cannot be read, is not valid YAML (file and line named), does not
            hold a mapping, or holds unknown keys or values of the wrong type (named).
        ValueError: a value out of range (the class's own checks).
    """
    return from_dict(cls, read_yaml(path, cls.__name__), where=str(path))


class ConfigBase:
    """Mixin of every config dataclass: :meth:`from_dict`, :meth:`to_dict`, :meth:`from_yaml`.

    The dataclass still calls :func:`check_fields` in its own ``__post_init__``.
    """

    __slots__ = ()

    @classmethod
    def from_dict(cls: type[T], data: Mapping[str, Any], *, where: str = "") -> T:
        """See :func:`robot_io.util.config.from_dict`."""
        return from_dict(cls, data, where=where)

    @classmethod
    def from_yaml(cls: type[T], path: str | os.PathLike[str]) -> T:
        """See :func:`robot_io.util.config.load_yaml`."""
        return load_yaml(cls, path)

    def to_dict(self) -> dict[str, Any]:
        """See :func:`robot_io.util.config.to_dict`."""
        return to_dict(self)
