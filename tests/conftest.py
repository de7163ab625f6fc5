"""Fixtures more than one test module uses."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
from browser_support import launch_chromium


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """One headless Chromium per module of browser tests."""
    with launch_chromium() as b:
        yield b
