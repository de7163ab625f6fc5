"""A whole run over the serial path: runtime, SerialConnection, a real pty, emulated firmware.

The emulator runs in lockstep on the run's ManualClock (it ticks as soon as the
runtime's MOTORS answer arrives), so a run of simulated minutes takes about a
second and is exactly repeatable.
"""

from __future__ import annotations

import itertools
from typing import Any

import pytest
from link_support import ROBOT_SIDES, emulator_for

from pathfinder.arena import Arena
from pathfinder.clock import Clock, ManualClock
from pathfinder.config import SimConfig
from pathfinder.connection import RobotConnection
from pathfinder.link.config import FirmwareConfig
from pathfinder.link.emulator import Emulator
from pathfinder.link.firmware_bridge import FirmwareEmulator
from pathfinder.link.serial_connection import SerialConnection
from pathfinder.maze.files import load_builtin
from pathfinder.maze.model import Maze
from pathfinder.results import SourceKind
from pathfinder.robots import mr32
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import RobotSource
from pathfinder.types import Heading


class EmulatedSerialSource(RobotSource):
    kind = SourceKind.SERIAL
    robot = mr32.ROBOT

    def __init__(self, maze: Maze, seed: int, side: str = "python") -> None:
        self.maze, self.seed, self.side = maze, seed, side
        self.arena = Arena(maze.width, maze.height, maze.start, maze.heading)
        self.emulators: list[Emulator | FirmwareEmulator] = []
        self.connections: list[SerialConnection] = []

    @property
    def truth(self) -> Maze:
        return self.maze

    def config(self) -> SimConfig:
        return SimConfig()

    def connect(self, clock: Clock) -> RobotConnection:
        assert isinstance(clock, ManualClock)
        # Generous idle wait: a loaded CI machine answering late must not make the
        # emulator tick without the runtime's MOTORS (the run would still work,
        # but would no longer repeat exactly).
        emulator = emulator_for(
            self.side,
            self.maze,
            self.config(),
            self.seed,
            clock=clock,
            config=FirmwareConfig(lockstep_idle_s=0.5),
        )
        path = emulator.open_pty()
        emulator.start(lockstep=True)
        self.emulators.append(emulator)
        self.connections.append(SerialConnection(path, clock=clock))
        return self.connections[-1]

    async def aclose(self) -> None:
        for emulator in self.emulators:
            await emulator.stop()


async def run_over_pty(
    name: str, seed: int, side: str = "python"
) -> tuple[dict[str, Any], EmulatedSerialSource]:
    source = EmulatedSerialSource(load_builtin(name), seed, side)
    try:
        return await headless_run(source, RunConfig()), source  # type: ignore[arg-type]
    finally:
        await source.aclose()


@pytest.mark.slow
@pytest.mark.parametrize("side", ROBOT_SIDES)
@pytest.mark.parametrize(("name", "seed"), [("5x5-small", 1), ("tiny-3x2", 2)])
async def test_a_full_run_over_the_pty_comes_home_by_the_shortest_path(
    name: str, seed: int, side: str
) -> None:
    summary, source = await run_over_pty(name, seed, side)
    maze = source.maze
    assert summary["outcome"] == "home", summary.get("error")
    assert summary["map_errors"] == []
    path = [tuple(c) for c in summary["return_path"]]
    assert path[0] in maze.targets and path[-1] == maze.start
    for a, b in itertools.pairwise(path):
        assert not maze.has_wall(a, Heading.between(a, b)), f"return crossed a wall {a}→{b}"
    assert summary["return_cells"] == len(path) - 1 == maze.shortest_return_length()
    (emulator,) = source.emulators
    assert emulator.robot.world.collisions == 0
    counters = source.connections[0].status().counters
    assert counters["crc"] == counters["framing"] == counters["lost"] == 0
    assert counters["commands_failed"] == 0 and counters["losses"] == 0
    assert emulator.firmware.received["Motors"] >= summary["cycles"] - 1


EXAMPLES = ("5x5-small", "8x8-loops-a", "8x8-loops-b", "8x8-open", "8x8-tree-a", "8x8-tree-b")
EXAMPLES += ("lab-8x8", "tiny-3x2")


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLES)
async def test_the_c_firmware_gives_the_python_emulators_run(name: str) -> None:
    """emulate --firmware + run --serial: home by the shortest route, the same run as Python."""
    python, _ = await run_over_pty(name, 3, "python")
    c, source = await run_over_pty(name, 3, "c")
    assert c["outcome"] == "home", c.get("error")
    assert c["return_cells"] == source.maze.shortest_return_length()
    keys = ("outcome", "cycles", "explore_cells", "return_path", "sim_time_s", "map", "map_errors")
    assert {k: c[k] for k in keys} == {k: python[k] for k in keys}


@pytest.mark.slow
async def test_a_run_over_the_pty_is_repeatable() -> None:
    first, _ = await run_over_pty("tiny-3x2", 4)
    second, _ = await run_over_pty("tiny-3x2", 4)
    keys = ("outcome", "cycles", "explore_cells", "return_path", "sim_time_s", "map")
    assert {k: first[k] for k in keys} == {k: second[k] for k in keys}


@pytest.mark.slow
@pytest.mark.parametrize("side", ROBOT_SIDES)
async def test_a_robot_reboot_mid_run_pauses_re_bases_odometry_and_still_comes_home(
    side: str,
) -> None:
    """Fault 11 end to end: the new boot restarts odometry at 0 where the robot stands."""
    import asyncio

    source = EmulatedSerialSource(load_builtin("5x5-small"), 1, side)
    losses: list[str] = []

    async def resume(reason: str) -> bool:
        losses.append(reason)
        return True  # the user presses Enter

    clock = ManualClock()

    async def reboot_later() -> None:
        while not source.emulators:
            await asyncio.sleep(0)
        await clock.sleep(15.0)  # robot time, while exploring (the target is found at about 24 s)
        source.emulators[0].reboot()

    rebooter = asyncio.create_task(reboot_later())
    try:
        summary = await headless_run(source, RunConfig(), clock=clock, on_link_lost=resume)
    finally:
        rebooter.cancel()
        await source.aclose()
    assert len(losses) == 1 and "reboot" in losses[0], losses  # detected, paused once
    assert summary["outcome"] == "home", summary.get("error")
    assert summary["map_errors"] == []
    assert summary["return_cells"] == source.maze.shortest_return_length()
