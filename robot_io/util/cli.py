"""What every command-line tool of the library shares: a mistake is one line on stderr,
``prog: message``, and exit status 2 (:data:`EXIT_USAGE`), argparse's own mistakes included;
the progress bar (:func:`progress_bar`, drawn only on a terminal); and the reference page of a
parser's options (:func:`parser_markdown`, which ``docs/cli.md`` is written from)."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Callable, NoReturn, TextIO

if TYPE_CHECKING:
    from tqdm import tqdm

#: Exit status of a command-line tool for a mistake in its arguments or inputs (as argparse's).
EXIT_USAGE = 2


def one_line(message: object) -> str:
    """``message`` on one line: its non-empty lines stripped and joined with ``"; "``."""
    return "; ".join(line.strip() for line in str(message).splitlines() if line.strip())


def say(prog: str, message: object) -> None:
    """Write ``prog: message`` to stderr (a note or a warning; the message as it is)."""
    sys.stderr.write(f"{prog}: {message}\n")
    sys.stderr.flush()


def usage_error(prog: str, message: object) -> int:
    """Say ``prog: message`` on one line of stderr (:func:`one_line`); :data:`EXIT_USAGE`, for a
    ``main`` to return."""
    say(prog, one_line(message))
    return EXIT_USAGE


def fail(prog: str, message: object) -> NoReturn:
    """Say ``prog: message`` on one line of stderr and exit with :data:`EXIT_USAGE`."""
    raise SystemExit(usage_error(prog, message))


class _Once(argparse.Action):
    """Wraps an option's own action (store, store_true, ...): a second use of the option in one
    command line is refused (argparse would keep only the last value, dropping the first)."""

    def __init__(self, inner: argparse.Action, parser: OneLineParser) -> None:
        super().__init__(option_strings=inner.option_strings, dest=inner.dest, nargs=inner.nargs,
                         const=inner.const, default=inner.default, type=inner.type, choices=inner.choices,
                         required=inner.required, help=inner.help, metavar=inner.metavar)
        self.inner, self.parser = inner, parser

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object,
                 option_string: str | None = None) -> None:
        given = self.parser.given
        name = "/".join(self.option_strings)
        if self.dest in given and given[self.dest] != values:
            fail(self.parser.prog, f"{name} given twice ({_shown(given[self.dest])}, then {_shown(values)}): only the "
                                   "last would be used; give it once")
        given[self.dest] = values
        self.inner(parser, namespace, values, option_string)


def _shown(values: object) -> str:
    if isinstance(values, (list, tuple)):
        return " ".join(map(str, values))
    return str(values)


#: The action that keeps only the last value of an option given several times (flags,
#: ``append`` and ``count`` lose nothing when repeated).
_LAST_WINS = (argparse._StoreAction,)


class OneLineParser(argparse.ArgumentParser):
    """argparse whose mistakes (a missing or unknown option, a value of the wrong type) are
    one line, ``prog: message``, with exit status 2, instead of a usage block; ``--help`` is
    unchanged. An option that takes one value (argparse's ``store``), given twice with
    different values, is refused the same way (``--tasks grasp --tasks cover`` would run cover
    only). :attr:`given` maps the ``dest`` of each such option the last parse saw to its value."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.given: dict[str, object] = {}

    def _add_action(self, action: argparse.Action) -> argparse.Action:
        if action.option_strings and isinstance(action, _LAST_WINS):
            action = _Once(action, self)
        return super()._add_action(action)

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[no-untyped-def, override]
        """argparse's ``parse_known_args``, with :attr:`given` emptied first so it holds this parse's options."""
        self.given = {}
        return super().parse_known_args(args, namespace)

    def error(self, message: str) -> NoReturn:
        """Exit with ``prog: message`` on one line of stderr (:func:`fail`) instead of argparse's usage block."""
        fail(self.prog, message)


#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130

#: What a script's ``main`` raises for a mistake in its inputs (a value the library's checks
#: refuse, a file that is missing or unreadable, an optional dependency not installed).
INPUT_ERRORS: tuple[type[BaseException], ...] = (ValueError, OSError, ImportError)


def run_script(prog: str, main: Callable[..., object], *args: object) -> int:
    """Call ``main(*args)`` as a script's entry point: its return value (None: 0) as the exit
    status; one of :data:`INPUT_ERRORS` is one line ``prog: message`` and :data:`EXIT_USAGE`,
    Ctrl-C one line and :data:`EXIT_INTERRUPTED` (no traceback for either).

    For ``if __name__ == "__main__": raise SystemExit(run_script("name", main))``."""
    try:
        status = main(*args)
    except INPUT_ERRORS as exc:
        return usage_error(prog, exc)
    except KeyboardInterrupt:
        say(prog, "interrupted")
        return EXIT_INTERRUPTED
    return 0 if status is None else int(status)  # type: ignore[call-overload]


def positive_int(text: str) -> int:
    """An argparse ``type``: an int >= 1 (a count: trials, frames, iterations)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def nonneg_int(text: str) -> int:
    """An argparse ``type``: an int >= 0 (a seed, an index)."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {value}")
    return value


def positive_float(text: str) -> float:
    """An argparse ``type``: a finite float > 0 (a duration, a speed)."""
    value = float(text)
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def nonneg_float(text: str) -> float:
    """An argparse ``type``: a finite float >= 0 (a noise scale)."""
    value = float(text)
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def noise_scale(text: str) -> float:
    """An argparse ``type``: a scale of the simulated sensor's error, in [0,
    :data:`~robot_io.wrench.error_figures.MAX_NOISE_SCALE`] (times the paper's per-axis error)."""
    from robot_io.wrench.error_figures import MAX_NOISE_SCALE

    value = float(text)
    if not 0 <= value <= MAX_NOISE_SCALE:  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be in [0, {MAX_NOISE_SCALE:g}] (times the paper's error), got {text}")
    return value


#: The longest latency (camera frames) the sweeps and benchmarks take: past the 9 frames
#: (0.3 s) the skills control, so a sweep can show where they refuse.
MAX_SWEEP_FRAMES = 12


def latency_list(text: str) -> list[int]:
    """An argparse ``type``: comma-separated latencies in camera frames, each 0 to
    :data:`MAX_SWEEP_FRAMES` (``"0,2,4,8"``)."""
    try:
        values = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be comma-separated whole numbers of frames, got {text!r}") from None
    if not values or any(not 0 <= k <= MAX_SWEEP_FRAMES for k in values):
        raise argparse.ArgumentTypeError(f"must name 0-{MAX_SWEEP_FRAMES} frames each, got {text!r}")
    return values


def progress_bar(total: int, unit: str, file: TextIO | None = None) -> "tqdm":
    """A progress bar over ``total`` steps of ``unit`` (trials, samples) on ``file`` (default
    stderr), with the rate and the time left: tqdm's, which draws only when ``file`` is a
    terminal (``disable=None``). Into a log file or a pipe it writes nothing, so a captured
    run holds no ``\\r`` frames of a redrawn bar; the tool's own lines say what ran."""
    from tqdm import tqdm  # a dependency of the tools alone: the library does not import it

    return tqdm(total=total, unit=f" {unit}", file=file if file is not None else sys.stderr, disable=None,
                dynamic_ncols=True, leave=True)


def _cell(text: object) -> str:
    """``text`` as one cell of a Markdown table (a ``|`` escaped, lines joined)."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _help_text(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    """The action's help with argparse's ``%(name)s`` fields filled in, as ``--help`` shows it."""
    params = {k: v for k, v in vars(action).items() if v is not argparse.SUPPRESS}
    params["prog"] = parser.prog
    if action.choices is not None:
        params["choices"] = ", ".join(map(str, action.choices))
    return (action.help or "") % params


def _metavar(action: argparse.Action) -> str:
    """What follows the option on a command line (``N``, ``{torch,onnx}``, ``H W``; '' for a flag)."""
    if action.nargs == 0:
        return ""
    if action.metavar is not None:
        names = action.metavar if isinstance(action.metavar, tuple) else (action.metavar,)
    elif action.choices is not None:
        names = ("{" + ",".join(map(str, action.choices)) + "}",)
    else:
        names = (action.dest.upper() if action.option_strings else action.dest,)
    if isinstance(action.nargs, int):
        names = names * action.nargs if len(names) == 1 else names
    elif action.nargs == "+":
        names = (names[0], "...")
    elif action.nargs in ("*", "?"):
        names = (f"[{names[0]}]",)
    return " ".join(names)


def _default(action: argparse.Action) -> str:
    """The option's default as a cell ('' when there is none to show: a flag, None)."""
    value = action.default
    if action.nargs == 0 or value is None or value is argparse.SUPPRESS:
        return ""
    if isinstance(value, (list, tuple)):
        return ",".join(map(str, value))
    return str(value)


def parser_markdown(parser: argparse.ArgumentParser, level: int = 2) -> str:
    """A Markdown section for ``parser``'s tool: its name as a heading of ``level``, its
    description, its usage and a table of its arguments and options (value, default, help),
    one table per argument group, then its epilog.

    Built from the parser's actions, not from ``format_help()``, so the text is the same on every
    Python version and terminal width (``docs/cli.md`` is compared with it in CI)."""
    head = "#" * level
    parts = [f"{head} {parser.prog}", ""]
    if parser.description:
        parts += [" ".join(parser.description.split()), ""]
    usage = [parser.prog]
    for action in parser._actions:
        if action.help is argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
            continue
        word = " ".join(filter(None, [action.option_strings[-1] if action.option_strings else "",
                                      _metavar(action)]))
        usage.append(word if action.required or not action.option_strings else f"[{word}]")
    parts += ["```", " ".join(usage), "```", ""]
    for group in parser._action_groups:
        actions = [a for a in group._group_actions if a.help is not argparse.SUPPRESS]
        if not actions:
            continue
        title = group.title or ""
        title = {"positional arguments": "Arguments", "options": "Options",
                 "optional arguments": "Options"}.get(title, title[:1].upper() + title[1:])
        parts += [f"{head}# {title}", "", "| argument | value | default | what it does |", "|---|---|---|---|"]
        for a in actions:
            name = ", ".join(a.option_strings) if a.option_strings else a.dest
            value = _metavar(a) if a.option_strings else ""  # an argument is its own value
            required = " (required)" if a.required and a.option_strings else ""
            parts.append(f"| `{name}`{required} | {f'`{value}`' if value else ''} | "
                         f"{f'`{_cell(_default(a))}`' if _default(a) else ''} | {_cell(_help_text(parser, a))} |")
        parts.append("")
    if parser.epilog:
        parts += [" ".join(parser.epilog.split()), ""]
    return "\n".join(parts)


# argparse names the type in "invalid <name> value: 'abc'"
positive_int.__name__ = nonneg_int.__name__ = "int"
positive_float.__name__ = nonneg_float.__name__ = noise_scale.__name__ = "float"
latency_list.__name__ = "latency list"

__all__ = ["EXIT_INTERRUPTED", "EXIT_USAGE", "INPUT_ERRORS", "MAX_SWEEP_FRAMES", "OneLineParser", "fail", "latency_list",
           "noise_scale", "nonneg_float", "nonneg_int", "one_line", "parser_markdown", "positive_float", "positive_int",
           "progress_bar", "run_script", "say", "usage_error"]
