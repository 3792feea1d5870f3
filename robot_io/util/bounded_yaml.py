"""YAML read safely and boundedly: what every config file of the library is parsed with.

:func:`yaml_load` is ``yaml.safe_load`` with two changes. Strings such as ``"1e-4"`` (an exponent
without a dot, a string to PyYAML's YAML 1.1) are read as floats, as a person writing a config
means them. And the document is bounded before anything is built: more than
:data:`YAML_MAX_DEPTH` levels of nesting, more than :data:`YAML_MAX_NODES` values once its aliases
are expanded (an "alias bomb"), or an alias inside the node it names raises
:class:`YamlLimitError`, so a hostile or broken file is refused in one message instead of
exhausting memory or the recursion limit.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

__all__ = ["YAML_MAX_DEPTH", "YAML_MAX_NODES", "YamlLimitError", "yaml_load"]


#: PyYAML (YAML 1.1) reads ``1e-4`` (an exponent without a dot) as the string "1e-4"; such
#: strings are read back as floats by :func:`yaml_load`.
_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


def _exponent_floats(value: Any) -> Any:
    if isinstance(value, str) and _EXPONENT_FLOAT.match(value):
        return float(value)
    if isinstance(value, dict):
        return {k: _exponent_floats(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_exponent_floats(v) for v in value]
    return value


#: The deepest nesting of mappings and lists a YAML config may have (levels).
YAML_MAX_DEPTH = 64
#: The most values (scalars, lists and mappings) a YAML config may hold with every alias
#: expanded where it is used: an "alias bomb" of a few lines can stand for billions.
YAML_MAX_NODES = 100_000


class YamlLimitError(yaml.YAMLError):
    """A YAML document nested too deeply, or too large once its aliases are expanded."""


class _BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses nesting deeper than :data:`YAML_MAX_DEPTH` while it
    composes (before Python's recursion limit is reached)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > YAML_MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise YamlLimitError(f"nested more than {YAML_MAX_DEPTH} levels deep (at line {mark.line + 1})")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _expanded_size(root: yaml.Node) -> int:
    """How many values the node graph ``root`` stands for with every alias expanded (each
    shared node counted once per use, its size computed once), or :class:`YamlLimitError`
    when that is over :data:`YAML_MAX_NODES` or an alias refers to a node it is inside."""
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in open_nodes:
            raise YamlLimitError(f"an alias refers to a node it is inside (line {node.start_mark.line + 1})")
        open_nodes.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            children: list[yaml.Node] = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = []
        for child in children:
            total += size(child)
            if total > YAML_MAX_NODES:
                raise YamlLimitError(f"more than {YAML_MAX_NODES} values once its aliases are expanded")
        open_nodes.discard(key)
        sizes[key] = total
        return total

    size(root)
    return sizes[id(root)]


def yaml_load(text: str) -> Any:
    """``yaml.safe_load(text)``, with strings such as ``"1e-4"`` read as floats, bounded: a
    document nested more than :data:`YAML_MAX_DEPTH` levels, holding more than
    :data:`YAML_MAX_NODES` values once its aliases are expanded, or with an alias inside the
    node it names raises :class:`YamlLimitError` (a ``yaml.YAMLError``) before anything is built."""
    loader = _BoundedLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _expanded_size(node)
        return _exponent_floats(loader.construct_document(node))
    finally:
        loader.dispose()
