"""A whole agent run against a CiberRato simulator (our emulator, or a real one).

A harness the tests and ``benchmarks/bench_ciberrato_runs.py`` share.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pathfinder.arena import Arena
from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.connection import CiberRatoConnection
from pathfinder.ciberrato.emulator import Emulator, StartPose
from pathfinder.clock import MonotonicClock
from pathfinder.maze.model import Maze
from pathfinder.robots.ciberrato import ROBOT, UNIT_M, UNITS_PER_CELL
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.run_session import RunSession
from pathfinder.runtime.source import CiberRatoSource
from pathfinder.runtime.views import run_summary
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.types import Heading

LOCKSTEP_LOST_AFTER_S = 30.0
"""How long robots on a lockstep emulator wait for Measures before the link counts as lost."""

LOCKSTEP_IDLE_S = 10.0
"""How long a lockstep emulator waits for an answer before it runs a cycle without it."""


@dataclass
class CiberRatoRun:
    summary: dict[str, Any]
    connection: CiberRatoConnection
    dead_reckoning_error_m: float  # |start→end as the agent saw it − as it truly was|


async def run_against(
    port: int,
    maze: Maze,
    *,
    frame: str = "start",
    wrap_step: Callable[[Callable[[Any], Any]], Callable[[Any], Any]] | None = None,
    lost_after_s: float | None = None,
) -> CiberRatoRun:
    """``pathfinder run --ciberrato --start-sim`` in-process, with the viewer's truth kept.

    ``wrap_step`` wraps the agent's step (a test's stalling laptop, a trace).
    ``lost_after_s``: the client's patience for Measures (default: the real simulator's).
    """
    arena = (
        Arena.start_frame(maze.width, maze.height, maze.heading, ROBOT.arena)
        if frame == "start"
        else Arena(maze.width, maze.height, maze.start, maze.heading, ROBOT.arena)
    )
    client = ClientConfig(port=port, start_sim=True, register_timeout_s=15.0)
    if lost_after_s is not None:
        client = client.model_copy(
            update={"lost_after_s": lost_after_s, "first_measures_s": lost_after_s}
        )
    source = CiberRatoSource(client, arena)
    config = source.agent_config(RunConfig())
    session = RunSession(source, config, MonotonicClock(), TelemetryHub(), 1)
    truths: list[tuple[float, float]] = []
    poses: list[tuple[float, float]] = []
    await session.open()
    connection = session.connection
    assert isinstance(connection, CiberRatoConnection)
    step = session.agent.step if wrap_step is None else wrap_step(session.agent.step)

    def watched(p):  # type: ignore[no-untyped-def]
        decision = step(p)
        truth = connection.truth
        if truth is not None:
            truths.append((truth.x * UNIT_M, truth.y * UNIT_M))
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
    # Lockstep however loaded the machine: the emulator waits for the robot's answer (its
    # 1 s idle default let a stalled process's run go on without it, so 2 of 30 bench runs
    # came out different under load), and the robot waits as long for its Measures.
    config = EmulatorConfig(port=0, lockstep=True, seed=seed, lockstep_idle_s=LOCKSTEP_IDLE_S)
    emulator = Emulator(maze, config, poses=poses)
    port = await emulator.open()
    cycles = asyncio.create_task(emulator.run())
    try:
        return await run_against(port, maze, frame=frame, lost_after_s=LOCKSTEP_LOST_AFTER_S)
    finally:
        emulator.close()  # ends the cycle loop; the cancel is for a loop that is sleeping
        cycles.cancel()
        await asyncio.gather(cycles, return_exceptions=True)


@dataclass
class RobotRun:
    robot_id: int
    summary: dict[str, Any]
    logs: list[str]
    score: float | None  # the emulator's own score for the robot (lower is better)
    collisions: int
    phantom_walls: list[str]  # walls in its map where the lab has none
    # the emulator's cycles run without an owed answer (the whole run's): 0, or the run
    # depended on the machine's speed and need not repeat
    lockstep_timeouts: int = 0


def phantom_walls(session: RunSession, maze: Maze, start: tuple[int, int]) -> list[str]:
    """The walls a robot's start-frame map holds where the maze has none."""
    grid = session.agent.map
    shift = (grid.start[0] - start[0], grid.start[1] - start[1])
    return [e for e in grid.errors_against(maze, shift) if "a wall where there is none" in e]


async def run_robots_on_emulator(
    maze: Maze,
    seed: int,
    poses: list[StartPose],
    *,
    robots: int | None = None,
    settings: RunConfig | None = None,
) -> list[RobotRun]:
    """Several ``pathfinder run --ciberrato --robot-id N`` at once on one emulated lab.

    Robot k starts at ``poses[k - 1]``; robot 1 also starts the simulation, once
    every robot has registered (the emulator's ``robots``).  Lockstep, so the
    whole run is as repeatable as its seed.  ``settings``: every robot's configuration
    (default: ``RunConfig()``).
    """
    count = robots or len(poses)
    config = EmulatorConfig(
        port=0, lockstep=True, seed=seed, robots=count, lockstep_idle_s=LOCKSTEP_IDLE_S
    )
    emulator = Emulator(maze, config, poses=poses)
    port = await emulator.open()
    cycles = asyncio.create_task(emulator.run())
    arena = Arena.start_frame(maze.width, maze.height, Heading.E, ROBOT.arena)

    async def one(robot_id: int) -> tuple[dict[str, Any], list[str], list[str]]:
        # Lockstep: a cycle lasts as long as the slowest of the robots sharing this process
        # takes to answer, so on a loaded machine a second without Measures is no lost link
        # (seen as LinkLost with benches running beside the suite); nor are five seconds
        # before the first, while every robot's session opens in this one process.
        client = ClientConfig(
            port=port,
            robot_id=robot_id,
            start_sim=robot_id == 1,
            register_timeout_s=15.0,
            lost_after_s=LOCKSTEP_LOST_AFTER_S,
            first_measures_s=LOCKSTEP_LOST_AFTER_S,
        )
        source = CiberRatoSource(client, arena)
        config = source.agent_config(settings or RunConfig())  # the robot's settings and its rank
        session = RunSession(source, config, MonotonicClock(), TelemetryHub(), robot_id)
        logs: list[str] = []
        await session.open()
        step = session.agent.step

        def logged(p):  # type: ignore[no-untyped-def]
            decision = step(p)
            logs.extend(f"{p.t:.2f} {line}" for line in decision.logs)
            return decision

        session.agent.step = logged  # type: ignore[method-assign]
        try:
            outcome = await session.run()
            pose = poses[robot_id - 1]
            cell = (int(pose.x // UNITS_PER_CELL), int(pose.y // UNITS_PER_CELL))
            phantoms = phantom_walls(session, maze, cell)
            return run_summary(session, outcome), logs, phantoms
        finally:
            await session.close()

    try:
        results = await asyncio.gather(*(one(k) for k in range(1, count + 1)))
    finally:
        emulator.close()
        cycles.cancel()
        await asyncio.gather(cycles, return_exceptions=True)
    runs = []
    for k, (summary, logs, phantoms) in enumerate(results, start=1):
        robot = emulator.robots[k]
        runs.append(
            RobotRun(
                k,
                summary,
                logs,
                robot.scorer.score,
                robot.scorer.collisions,
                phantoms,
                emulator.stats.lockstep_timeouts,
            )
        )
    return runs


def corridor_with_a_way_round(width: int) -> Maze:
    """Row 1 is a corridor with a way round below it; the target is a dead end above.

    Two robots started at its two ends meet head-on in it (tests/test_head_on.py,
    tests/test_corridor_meetings.py and benchmarks/bench_company.py).
    """
    walls = []
    for x in range(width):
        if x not in (0, width - 1):
            walls.append(((x, 1), Heading.S))
        if x != width // 2:
            walls.append(((x, 1), Heading.N))
    return Maze.from_walls(
        width, 3, walls, start=(0, 1), heading=Heading.E, targets=[(width // 2, 2)], name="corr"
    )
