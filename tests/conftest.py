"""Test-run settings shared by every test module."""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Keep tests marked ``slow`` out of the default run (each has a script that gives its
    figures); ``-m slow`` (or any ``-m`` expression) selects them explicitly."""
    if config.getoption("markexpr"):
        return
    skip = pytest.mark.skip(reason="slow: run with `pytest -m slow`")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
