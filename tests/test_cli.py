"""Every command-line tool answers an argument mistake (argparse's own included) in one line on
stderr, ``prog: message``, with exit status 2; ``--help`` still prints the usage."""

from __future__ import annotations

import importlib
import runpy
from pathlib import Path

import pytest

from robot_io.util.cli import EXIT_USAGE, OneLineParser, one_line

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


@pytest.mark.parametrize("parser", ["skills.cli.tasks_options:build_parser", "estimator.cli.record:_parser"])
def test_every_option_of_a_robot_tool_has_its_help(parser) -> None:
    module, name = parser.split(":")
    actions = getattr(importlib.import_module(module), name)()._actions
    assert [a.option_strings for a in actions if not (a.help or "").strip()] == []
