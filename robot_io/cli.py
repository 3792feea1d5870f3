"""What every command-line tool of the library does with a mistake: one line on stderr,
``prog: message``, and exit status 2 (:data:`EXIT_USAGE`), argparse's own mistakes included."""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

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


class OneLineParser(argparse.ArgumentParser):
    """argparse whose mistakes (a missing or unknown option, a value of the wrong type) are
    one line, ``prog: message``, with exit status 2, instead of a usage block; ``--help`` is
    unchanged."""

    def error(self, message: str) -> NoReturn:
        fail(self.prog, message)


__all__ = ["EXIT_USAGE", "OneLineParser", "fail", "one_line", "say", "usage_error"]
