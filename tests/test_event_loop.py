"""Which event loop a headless run gets: uvloop by default, asyncio's on request."""

from __future__ import annotations

import asyncio
import importlib.util
from collections.abc import Iterator

import pytest

from pathfinder.errors import UsageError
from pathfinder.runtime import event_loop
from pathfinder.runtime.event_loop import ENV_VAR, use_fast_loop


@pytest.fixture(autouse=True)
def _restore_policy() -> Iterator[None]:
    policy = asyncio.get_event_loop_policy()
    yield
    asyncio.set_event_loop_policy(policy)


def _loop_module() -> str:
    async def probe() -> str:
        return type(asyncio.get_running_loop()).__module__

    return asyncio.run(probe())


@pytest.mark.skipif(importlib.util.find_spec("uvloop") is None, reason="uvloop not installed")
def test_a_headless_run_gets_uvloop_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    assert use_fast_loop() == "uvloop"
    assert _loop_module().startswith("uvloop")


def test_the_standard_loop_on_request(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_VAR, "asyncio")
    assert use_fast_loop() == "asyncio"
    assert _loop_module().startswith("asyncio")


def test_a_misspelt_loop_name_is_refused_naming_the_variable(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(ENV_VAR, "uv-loop")
    with pytest.raises(UsageError, match=ENV_VAR):
        use_fast_loop()


def test_asking_for_uvloop_without_it_says_how_to_get_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_VAR, "uvloop")
    monkeypatch.setattr(event_loop.importlib.util, "find_spec", lambda _name: None)
    with pytest.raises(UsageError, match="pip install uvloop"):
        use_fast_loop()


def test_without_uvloop_auto_falls_back_to_the_standard_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setattr(event_loop.importlib.util, "find_spec", lambda _name: None)
    assert use_fast_loop() == "asyncio"
