"""Helpers for the CiberRato tests: a scriptable fake simulator and small mazes."""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass, field
from typing import cast

from pathfinder.ciberrato.client import CiberRatoClient
from pathfinder.ciberrato.emulator import StartPose
from pathfinder.ciberrato.protocol import (
    Actions,
    Leds,
    Measures,
    RobotStatus,
    SimParameters,
    encode_measures,
)
from pathfinder.maze.model import Maze
from pathfinder.runtime.run_config import RunConfig
from pathfinder.testing.ciberrato_runs import (
    RobotRun,
    corridor_with_a_way_round,
    run_robots_on_emulator,
)
from pathfinder.types import Heading

Address = tuple[str, int]


class FakeSocket(asyncio.DatagramProtocol):
    """A UDP socket on a free port that queues what it receives, for scripted servers."""

    def __init__(self) -> None:
        self.received: asyncio.Queue[tuple[bytes, Address]] = asyncio.Queue()
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = cast(asyncio.DatagramTransport, transport)

    def datagram_received(self, data: bytes, addr: Address) -> None:
        self.received.put_nowait((data, addr))

    @property
    def port(self) -> int:
        assert self.transport is not None
        return int(self.transport.get_extra_info("sockname")[1])

    def send(self, data: bytes, addr: Address) -> None:
        assert self.transport is not None
        self.transport.sendto(data, addr)

    def close(self) -> None:
        if self.transport is not None:
            self.transport.close()


async def fake_socket() -> FakeSocket:
    loop = asyncio.get_running_loop()
    _, sock = await loop.create_datagram_endpoint(FakeSocket, local_addr=("127.0.0.1", 0))
    return sock


def measures(time: int, *, start: bool = True) -> bytes:
    return encode_measures(
        Measures(
            time=time,
            collision=False,
            compass=0.0,
            ground=-1,
            ir=(1.0, 1.0, 1.0, 1.0),
            line="0000000",
            leds=Leds(),
            start_button=start,
            stop_button=not start,
        )
    )


PARAMETERS = SimParameters(SimTime=5000, CycleTime=50)


def corridor(length: int = 3) -> Maze:
    """``length`` cells in a row, start at the west end facing east, target at the east end."""
    return Maze.from_walls(
        length, 1, [], start=(0, 0), heading=Heading.E, targets=[(length - 1, 0)], name="corridor"
    )


def meet_in_the_corridor(
    width: int, seed: int, settings: RunConfig | None = None, **obstacles: float
) -> list[RobotRun]:
    """Two robots started at the two ends of ``corridor_with_a_way_round(width)``, robot 1
    at the west end facing east and robot 2 at the east end facing west, both with
    ``settings`` (the defaults if None) and these ``[obstacles]`` settings changed."""
    settings = settings or RunConfig()
    settings = settings.model_copy(
        update={"obstacles": settings.obstacles.model_copy(update=obstacles)}
    )
    poses = [StartPose(1.0, 3.0, 0.0), StartPose(2.0 * (width - 1) + 1.0, 3.0, math.pi)]
    maze = corridor_with_a_way_round(width)
    return asyncio.run(run_robots_on_emulator(maze, seed, poses, settings=settings))


def open_room(width: int = 4, height: int = 4) -> Maze:
    return Maze.from_walls(
        width, height, [], start=(1, 1), heading=Heading.E, targets=[(width - 1, height - 1)]
    )


Command = tuple[float, float]


def open_loop_commands(t: int) -> Command:
    """A fixed drive: ahead, a slow left turn, slowly ahead, a fast right spin, full speed."""
    if t < 40:
        return (0.1, 0.1)
    if t < 55:
        return (-0.03, 0.03)
    if t < 80:
        return (0.05, 0.05)
    if t < 110:
        return (0.15, -0.15)
    return (0.15, 0.15)


async def open_loop(client: CiberRatoClient, cycles: int, run: OpenLoopRun) -> None:
    """Drive ``open_loop_commands`` by Measures Time (zero before Start) for ``cycles`` cycles.

    ``run`` collects the Measures; give the client ``status_sink=run.record`` for the poses.
    """

    def decide(m: Measures) -> Actions:
        if m.start_button:
            run.measures.setdefault(m.time, m)
            return Actions(*open_loop_commands(m.time))
        return Actions(0.0, 0.0)

    await client.run(decide, until=lambda m: m.time >= cycles)


@dataclass
class OpenLoopRun:
    measures: dict[int, Measures] = field(default_factory=dict)
    statuses: dict[int, RobotStatus] = field(default_factory=dict)

    def record(self, status: RobotStatus) -> None:
        self.statuses[status.time] = status
