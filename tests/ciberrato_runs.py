"""A whole agent run against a CiberRato simulator (our emulator, or a real one)."""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass
from typing import Any

from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.connection import CiberRatoConnection
from pathfinder.ciberrato.emulator import Emulator, StartPose
from pathfinder.clock import MonotonicClock
from pathfinder.maze.model import Maze
from pathfinder.profiles import CIBERRATO_UNIT_M, agent_config, ciberrato_arena
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.run_session import RunSession
from pathfinder.runtime.source import CiberRatoSource, parse_arena
from pathfinder.runtime.summary import run_summary
from pathfinder.telemetry.hub import TelemetryHub


@dataclass
class CiberRatoRun:
    summary: dict[str, Any]
    connection: CiberRatoConnection
    dead_reckoning_error_m: float  # |start→end as the agent saw it − as it truly was|


async def run_against(port: int, maze: Maze, *, frame: str = "start") -> CiberRatoRun:
    """``pathfinder run --ciberrato --start-sim`` in-process, with the viewer's truth kept."""
    config = agent_config("ciberrato", RunConfig())
    start = None if frame == "start" else f"{maze.start[0]},{maze.start[1]}"
    arena = parse_arena(f"{maze.width}x{maze.height}", start, maze.heading.name, ciberrato_arena())
    client = ClientConfig(port=port, start_sim=True, register_timeout_s=15.0)
    session = RunSession(
        CiberRatoSource(client, arena), config, MonotonicClock(), TelemetryHub(), 1
    )
    truths: list[tuple[float, float]] = []
    poses: list[tuple[float, float]] = []
    await session.open()
    connection = session.connection
    assert isinstance(connection, CiberRatoConnection)
    step = session.agent.step

    def watched(p):  # type: ignore[no-untyped-def]
        decision = step(p)
        truth = connection.truth
        if truth is not None:
            truths.append((truth.x * CIBERRATO_UNIT_M, truth.y * CIBERRATO_UNIT_M))
            poses.append((session.agent.ctx.pose.x, session.agent.ctx.pose.y))
        return decision

    session.agent.step = watched  # type: ignore[method-assign]
    try:
        outcome = await session.run()
        summary = run_summary(session, outcome)
    finally:
        await session.close()
    error = math.inf
    if truths:
        (tx0, ty0), (tx1, ty1) = truths[0], truths[-1]
        (px0, py0), (px1, py1) = poses[0], poses[-1]
        error = math.hypot((px1 - px0) - (tx1 - tx0), (py1 - py0) - (ty1 - ty0))
    return CiberRatoRun(summary, connection, error)


async def run_on_emulator(
    maze: Maze, seed: int, *, poses: list[StartPose] | None = None, frame: str = "start"
) -> CiberRatoRun:
    emulator = Emulator(maze, EmulatorConfig(port=0, lockstep=True, seed=seed), poses=poses)
    port = await emulator.open()
    cycles = asyncio.create_task(emulator.run())
    try:
        return await run_against(port, maze, frame=frame)
    finally:
        emulator.close()  # ends the cycle loop; the cancel is for a loop that is sleeping
        cycles.cancel()
        await asyncio.gather(cycles, return_exceptions=True)
