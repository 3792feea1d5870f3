"""Calls into stretch_body that can never end the process: stretch_body calls ``sys.exit`` on
bad parameters (a missing fleet directory at import, out-of-date contact parameters inside
``move_to``/``move_by``/``set_velocity``); here that becomes an exception."""

from __future__ import annotations

from typing import Callable, TypeVar

from ..types import DriverError

T = TypeVar("T")


class StretchBodyError(DriverError):
    """stretch_body refused a call: it tried to exit the process or raised. The message names
    the call; stretch_body's own explanation is printed just before it."""


def call_stretch_body(what: str, fn: Callable[..., T], *args: object, **kwargs: object) -> T:
    """``fn(*args, **kwargs)``, with a ``SystemExit`` from stretch_body turned into
    :class:`StretchBodyError` naming ``what`` (e.g. ``"arm.move_to"``)."""
    try:
        return fn(*args, **kwargs)
    except SystemExit as exc:
        raise StretchBodyError(
            f"stretch_body tried to end the process (sys.exit({exc.code!r})) in {what}; its reason "
            "is printed above (an RE1 with out-of-date contact parameters needs "
            "RE1_migrate_contacts.py from stretch_factory)") from None
