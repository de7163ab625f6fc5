"""Fixtures more than one test module uses."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from browser_support import launch_chromium
from wheel_build import BackgroundWheel

_COMPILED_MODULE = "test_compiled.py"
_wheel: BackgroundWheel | None = None


def pytest_collection_modifyitems(session: pytest.Session, items: list[pytest.Item]) -> None:
    """The compiled wheel's tests run last, so its build overlaps everything before them."""
    items.sort(key=lambda item: item.path.name == _COMPILED_MODULE)


def pytest_collection_finish(session: pytest.Session) -> None:
    """Start the wheel build as soon as it is known to be needed (see wheel_build.py)."""
    global _wheel
    if session.config.option.collectonly:
        return
    if any(item.path.name == _COMPILED_MODULE for item in session.items):
        _wheel = BackgroundWheel()


def pytest_sessionfinish(session: pytest.Session) -> None:
    if _wheel is not None:
        _wheel.close()


@pytest.fixture(scope="session")
def compiled_wheel() -> Path:
    """The standard wheel of this tree (compiled where a C compiler is at hand)."""
    if _wheel is None:  # pragma: no cover - collection always starts it for its module
        pytest.fail("the background wheel build was not started")
    return _wheel.result()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """One headless Chromium per module of browser tests."""
    with launch_chromium() as b:
        yield b
