"""Every command-line tool answers an argument mistake (argparse's own included) in one line on
stderr, ``prog: message``, with exit status 2; ``--help`` still prints the usage, and every
option has its help; docs/cli.md is what the parsers say; the progress bar is drawn on a
terminal only."""

from __future__ import annotations

import importlib
import io
import runpy
from pathlib import Path

import pytest

from robot_io.util.cli import EXIT_USAGE, OneLineParser, one_line
from skills.cli.cli_docs import TOOLS, build_parser_of, cli_markdown

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "module, argv, prog, says",
    [
        ("estimator.cli.train", [], "vfts-train", "the following arguments are required: --config"),
        ("estimator.cli.evaluate", ["--checkpoint"], "vfts-eval", "argument --checkpoint: expected one argument"),
        ("estimator.cli.export", ["ck.pt"], "vfts-export", "the following arguments are required: out"),
        ("estimator.cli.synth", ["--out", "x", "--bogus"], "vfts-synth", "unrecognized arguments: --bogus"),
    ],
)
def test_each_console_script_answers_an_argument_mistake_in_one_line(module, argv, prog, says, capsys) -> None:
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == EXIT_USAGE
    err = capsys.readouterr().err
    assert err == f"{prog}: {says}\n"


def test_run_tasks_answers_a_wrong_type_in_one_line(capsys) -> None:
    mod = runpy.run_module("skills.cli.tasks")
    with pytest.raises(SystemExit) as exit_:
        mod["main"](["--trials", "x"])
    assert exit_.value.code == EXIT_USAGE
    assert capsys.readouterr().err == "vfts-tasks: argument --trials: invalid int value: 'x'\n"


def test_help_is_still_the_usage(capsys) -> None:
    parser = OneLineParser(prog="tool", description="A tool.")
    parser.add_argument("--n", type=int)
    with pytest.raises(SystemExit) as exit_:
        parser.parse_args(["--help"])
    assert exit_.value.code == 0 and "usage: tool" in capsys.readouterr().out


def test_a_message_of_several_lines_becomes_one() -> None:
    assert one_line("first\n\n  second  \n") == "first; second"


def _installed() -> dict[str, str]:
    """pyproject.toml's console scripts: name -> ``module:function`` (read by hand: tomllib is
    Python 3.11's, the package runs on 3.10)."""
    import re

    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = text.split("[project.scripts]", 1)[1].split("\n[", 1)[0]
    return dict(re.findall(r'^([\w-]+) = "([\w.]+:\w+)"$', section, flags=re.M))


def test_the_documented_tools_are_the_installed_console_scripts() -> None:
    assert sorted(tool for tool, _ in TOOLS) == sorted(_installed())
    for tool, target in _installed().items():
        module, function = target.split(":")
        assert callable(getattr(importlib.import_module(module), function)), target


@pytest.mark.parametrize("tool", [tool for tool, _ in TOOLS])
def test_every_option_of_every_console_script_has_its_help(tool, capsys) -> None:
    parser = build_parser_of(tool)  # built without running the tool
    assert [a.option_strings or a.dest for a in parser._actions if not (a.help or "").strip()] == []
    with pytest.raises(SystemExit) as exit_:
        parser.parse_args(["--help"])
    assert exit_.value.code == 0 and capsys.readouterr().out.startswith(f"usage: {tool} ")


@pytest.mark.parametrize("tool", sorted(_installed()))
def test_every_console_script_answers_an_unknown_option_in_one_line(tool, capsys, monkeypatch) -> None:
    """The installed entry point itself (``module:function`` of pyproject.toml), on sys.argv."""
    module, function = _installed()[tool].split(":")
    monkeypatch.setattr("sys.argv", [tool, "--no-such-option"])
    with pytest.raises(SystemExit) as exit_:
        raise SystemExit(getattr(importlib.import_module(module), function)())
    err = capsys.readouterr().err
    assert exit_.value.code == EXIT_USAGE and err.startswith(f"{tool}: ") and err.count("\n") == 1, err


def test_docs_cli_md_is_what_the_parsers_say() -> None:
    """docs/cli.md is written from the parsers; after a change to an option, regenerate it with
    ``python -m skills.cli.cli_docs > docs/cli.md``."""
    assert (ROOT / "docs" / "cli.md").read_text(encoding="utf-8") == cli_markdown(), \
        "docs/cli.md is out of date: python -m skills.cli.cli_docs > docs/cli.md"


def test_the_reference_of_a_parser_lists_its_usage_and_options() -> None:
    from robot_io.util.cli import parser_markdown

    p = OneLineParser(prog="tool", description="A  tool\n that does it.", epilog="Read more.")
    p.add_argument("path", help="where it goes")
    p.add_argument("--n", type=int, default=3, metavar="N", help="how many (default %(default)s)")
    p.add_argument("--mode", choices=["a", "b"], default="a", required=False, help="a | b")
    p.add_argument("--size", type=int, nargs=2, metavar=("H", "W"), help="the size")
    p.add_argument("--name", required=True, help="its name")
    p.add_argument("--quiet", action="store_true", help="say nothing")
    g = p.add_argument_group("extra settings")
    g.add_argument("--list", default=[1, 2], help="a list")
    assert parser_markdown(p) == "\n".join([
        "## tool", "", "A tool that does it.", "",
        "```", "tool path [--n N] [--mode {a,b}] [--size H W] --name NAME [--quiet] [--list LIST]", "```", "",
        "### Arguments", "", "| argument | value | default | what it does |", "|---|---|---|---|",
        "| `path` |  |  | where it goes |", "",
        "### Options", "", "| argument | value | default | what it does |", "|---|---|---|---|",
        "| `-h, --help` |  |  | show this help message and exit |",
        "| `--n` | `N` | `3` | how many (default 3) |",
        "| `--mode` | `{a,b}` | `a` | a \\| b |",
        "| `--size` | `H W` |  | the size |",
        "| `--name` (required) | `NAME` |  | its name |",
        "| `--quiet` |  |  | say nothing |", "",
        "### Extra settings", "", "| argument | value | default | what it does |", "|---|---|---|---|",
        "| `--list` | `LIST` | `1,2` | a list |", "",
        "Read more.", ""])


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar_is_drawn_on_a_terminal_only() -> None:
    from robot_io.util.cli import progress_bar

    for stream, drawn in ((io.StringIO(), False), (_Terminal(), True)):
        with progress_bar(3, "trial", file=stream) as bar:
            for _ in range(3):
                bar.update()
        text = stream.getvalue()
        assert ("\r" in text and "3/3" in text) if drawn else text == "", repr(text)
