"""One measured headless run, for bench_runtime.py's before/after table (prints one JSON line).

    PYTHONPATH=<tree> python benchmarks/runtime_probe.py stages|speed asyncio|uvloop MAZE

It runs in its own process against whichever tree PYTHONPATH names, so it
uses only names that the baseline commit has too.  ``stages`` wraps each
stage's function with a timer and counts the time the event loop spends
outside every callback; ``speed`` is a plain run.
"""

from __future__ import annotations

import asyncio
import importlib
import json
import sys
import time
from asyncio import events
from collections.abc import Callable
from typing import Any

from pathfinder.agent.behaviours.priority_arbiter import Arbiter
from pathfinder.agent.localiser import Localiser
from pathfinder.agent.sensor_filters import SensorFilter
from pathfinder.agent.step import Agent
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.sim.robot import SimRobot
from pathfinder.sim.sensors import IRSensors
from pathfinder.sim.world import World


def _timed(cls: type | None, name: str, stage: str, acc: dict[str, float]) -> None:
    """Time ``cls.name`` as ``stage``; a stage the tree does not have is left out."""
    inner: Callable[..., Any] | None = getattr(cls, name, None)
    if inner is None:
        return
    clock = time.perf_counter
    acc.setdefault(stage, 0.0)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        started = clock()
        try:
            return inner(*args, **kwargs)
        finally:
            acc[stage] += clock() - started

    setattr(cls, name, wrapper)


def _run(maze: str, loop: str) -> dict[str, Any]:
    coro = headless_run(SimSource(load_builtin(maze), seed=1), RunConfig())
    if loop == "uvloop":
        import uvloop

        return uvloop.run(coro)
    return asyncio.run(coro)


def _class(module: str, name: str) -> type | None:
    """A class only newer trees have, or None."""
    try:
        return getattr(importlib.import_module(module), name, None)
    except ImportError:
        return None


def stages(maze: str) -> dict[str, float]:
    acc: dict[str, float] = {}
    _timed(World, "advance", "world advance", acc)
    _timed(IRSensors, "distances", "ray casts", acc)
    _timed(SimRobot, "frame", "sensor frame", acc)  # the ray casts, noise and the record
    observer = _class("pathfinder.robots.mr32", "MR32Observer") or _class(
        "pathfinder.mr32",
        "MR32Observer",  # trees before the robots/ package
    )
    _timed(observer, "__call__", "observation", acc)
    _timed(SensorFilter, "update", "filter", acc)
    _timed(Localiser, "correct", "localiser", acc)
    _timed(Localiser, "predict", "localiser", acc)
    _timed(Arbiter, "tick", "arbiter", acc)
    _timed(Agent, "step", "agent step", acc)  # the whole step: localiser and arbiter included
    inside = [0.0]
    handle_run = events.Handle._run
    clock = time.perf_counter

    def timed_handle(self: events.Handle) -> None:
        started = clock()
        try:
            handle_run(self)
        finally:
            inside[0] += clock() - started

    events.Handle._run = timed_handle  # type: ignore[method-assign]
    summary = _run(maze, "asyncio")
    cycles = summary["cycles"]
    out = {stage: total / cycles * 1e6 for stage, total in acc.items()}
    out["event loop"] = (summary["wall_time_s"] - inside[0]) / cycles * 1e6
    # What is left of the cycle: the actors' own code, the mailboxes, the connection and
    # the simulated robot around the world (and the timers' own cost).  The outermost
    # stages only: the others are inside them.
    outermost = ("world advance", "sensor frame", "observation", "filter", "agent step")
    out["actors and hand-overs"] = (
        summary["wall_time_s"] / cycles * 1e6
        - out["event loop"]
        - sum(out.get(stage, 0.0) for stage in outermost)
    )
    return out


def speed(maze: str, loop: str) -> dict[str, float]:
    summary = _run(maze, loop)
    out = {
        "speed": summary["sim_time_s"] / summary["wall_time_s"],
        "us_per_cycle": summary["wall_time_s"] / summary["cycles"] * 1e6,
    }
    if summary.get("cpu_speed_factor"):  # CPU time: less sensitive to the other load on the machine
        cpu_s = summary["sim_time_s"] / summary["cpu_speed_factor"]
        out["cpu_us_per_cycle"] = cpu_s / summary["cycles"] * 1e6
    return out


def main() -> None:
    what, loop, maze = sys.argv[1:4]
    print(json.dumps(stages(maze) if what == "stages" else speed(maze, loop)))


if __name__ == "__main__":
    main()
