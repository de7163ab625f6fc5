"""A laptop that stalls now and then, against a simulator whose timer does not wait.

At a short CycleTime a busy machine falls behind: the runtime acts on the newest
Measures and skips the rest, and some Actions reach the simulator ticks late.  The
robot moved through every one of those cycles, under whichever command the simulator
had.  Before the dead reckoning counted them, the robot lost about a cell per 25
skipped cycles: on the real simulator it came home a cell short or never home, and a
VisitingLed overwritten by the next Off let a ReturningLed end its run on the spot.

The stall is a ``time.sleep`` inside the agent's step: it blocks the event loop as a
busy machine does, while the emulator, a separate process, keeps its 10 ms timer.
That is real time by necessity, so the test is slow (about 20 s).
"""

from __future__ import annotations

import asyncio
import re
import sys
import time
from collections.abc import Callable
from typing import Any

import pytest

from pathfinder.maze.files import resolve_maze
from pathfinder.testing.ciberrato_runs import run_against

STALL_EVERY = 25  # cycles
STALL_S = 0.035  # three and a half 10 ms cycles


def stalling(step: Callable[[Any], Any]) -> Callable[[Any], Any]:
    count = 0

    def stalled(perception: Any) -> Any:
        nonlocal count
        count += 1
        if count % STALL_EVERY == 0:
            time.sleep(STALL_S)  # the machine is busy elsewhere: nothing runs, not even I/O
        return step(perception)

    return stalled


@pytest.mark.slow
async def test_a_stalling_laptop_still_comes_home_by_the_shortest_route_with_score_0() -> None:
    maze = resolve_maze("lab-8x8.xml", None, require_target=True)
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "pathfinder", "emulate", "--ciberrato", "--port", "0",
        "--maze", "lab-8x8.xml", "--cycle-ms", "10", "--seed", "2",
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL,
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        line = (await asyncio.wait_for(proc.stdout.readline(), 20)).decode()
        match = re.search(r"127\.0\.0\.1:(\d+) \(10 ms cycles\)", line)
        assert match, line
        run = await asyncio.wait_for(run_against(int(match[1]), maze, wrap_step=stalling), 120)
    finally:
        proc.kill()
        await proc.wait()
    s = run.summary
    link = s["ciberrato"]["link"]
    assert link["skipped_measures"] >= 50  # the stalls did make it skip (about 1 in 14)
    assert s["outcome"] == "home"
    assert s["return_cells"] == maze.shortest_return_length()
    assert s["ciberrato"]["score"] == 0
    assert run.dead_reckoning_error_m < 0.05  # before: 11 cm to 2 m
