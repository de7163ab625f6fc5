"""Issue 11: an acknowledged e-stop holds until a reset that *starts after it*, even when it
arrives while a reset is half-way through closing the session."""

from __future__ import annotations

import asyncio

from pathfinder.clock import ManualClock
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.run_session import RunSession
from pathfinder.runtime.source import SimSource


async def test_an_estop_during_a_reset_keeps_the_latch(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    controller = Controller(SimSource(load_builtin("tiny-3x2"), seed=1), clock=ManualClock())
    await controller.start()
    await controller.stop()
    closing = asyncio.Event()
    release = asyncio.Event()
    close = RunSession.close

    async def slow_close(self: RunSession) -> None:
        closing.set()
        await release.wait()  # the reset is half-way: its session is being closed
        await close(self)

    monkeypatch.setattr(RunSession, "close", slow_close)
    reset = asyncio.create_task(controller.reset())
    await closing.wait()
    await controller.estop()
    assert controller.state is RunState.ESTOPPED  # what the e-stop request answered
    release.set()
    await reset
    assert controller.state is RunState.ESTOPPED  # still latched after the reset finished
    await controller.reset()  # a reset that starts after the e-stop clears it
    assert controller.state is RunState.IDLE
    await controller.aclose()
