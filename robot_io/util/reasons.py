"""The base of every reason enum (why a move, a wipe, a skill or the safety monitor stopped)."""

from __future__ import annotations

from enum import Enum


class Reason(str, Enum):
    """A ``str`` enum whose members print, format and compare as their plain value
    (``"force_limit"``), so results and JSON logs hold the plain string. Subclass it with the
    members, one meaning each."""

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)
