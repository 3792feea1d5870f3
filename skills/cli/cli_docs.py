"""``docs/cli.md``, written from the console scripts' own parsers:

    python -m skills.cli.cli_docs > docs/cli.md

Each tool's module builds its parser without running the tool (``build_parser()``), so the page
is made from what ``--help`` shows: each tool's usage and a table of its options, with their
values, defaults and help (:func:`robot_io.util.cli.parser_markdown`). ``tests/test_cli.py``
fails when ``docs/cli.md`` differs from :func:`cli_markdown`, and when :data:`TOOLS` and
``pyproject.toml``'s ``[project.scripts]`` name different tools.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from robot_io.util.cli import parser_markdown

__all__ = ["TOOLS", "build_parser_of", "cli_markdown", "main"]

#: Every console script, in the order the page lists them: its name and the module whose
#: ``build_parser()`` makes its parser.
TOOLS: tuple[tuple[str, str], ...] = (
    ("vfts-tasks", "skills.cli.tasks_options"),
    ("vfts-robustness", "skills.cli.robustness"),
    ("vfts-synth", "estimator.cli.synth"),
    ("vfts-train", "estimator.cli.train"),
    ("vfts-eval", "estimator.cli.evaluate"),
    ("vfts-table1", "estimator.cli.table1"),
    ("vfts-export", "estimator.cli.export"),
    ("vfts-record", "estimator.cli.record"),
    ("vfts-camera-check", "estimator.cli.camera_check"),
)

_HEADER = """# Command-line tools

Every console script the package installs, with its options as `--help` shows them. This page is
written from the tools' parsers (`python -m skills.cli.cli_docs > docs/cli.md`); a test fails when
it differs from them. A mistake in the options of any tool is one line on stderr, `prog: message`,
and exit status 2 (docs/errors.md).
"""


def build_parser_of(tool: str) -> argparse.ArgumentParser:
    """The parser of console script ``tool`` (a name in :data:`TOOLS`), built without running it.

    Raises:
        ValueError: ``tool`` is not one of :data:`TOOLS`.
    """
    modules = dict(TOOLS)
    if tool not in modules:
        raise ValueError(f"unknown tool {tool!r}; expected one of {', '.join(modules)}")
    parser = importlib.import_module(modules[tool]).build_parser()
    if parser.prog != tool:
        raise ValueError(f"{modules[tool]}.build_parser() makes the parser of {parser.prog!r}, not {tool!r}")
    return parser


def cli_markdown() -> str:
    """The text of ``docs/cli.md``: a header, then one section per tool of :data:`TOOLS`."""
    sections = [_HEADER] + [parser_markdown(build_parser_of(tool)) for tool, _ in TOOLS]
    return "\n".join(sections).rstrip("\n") + "\n"


def main() -> int:
    """Write :func:`cli_markdown` to stdout; 0."""
    sys.stdout.write(cli_markdown())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
