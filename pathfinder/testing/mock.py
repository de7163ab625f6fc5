"""A scripted robot connection, beside the real ones (as httpx's MockTransport is).

Tests and users who tune behaviours hand it the frames to deliver; it records
every MOTORS and COMMAND it is sent.  A frame factory can look at what was
sent so far, so a test can script a robot that reacts.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from pathfinder.config import IRModelConfig, RobotConfig
from pathfinder.connection import (
    Command,
    CommandResult,
    LinkLost,
    LinkState,
    LinkStatus,
    Observation,
    RobotConnection,
)
from pathfinder.results import SourceKind
from pathfinder.robots.mr32 import MR32Observer, MR32Readings, SensorFrame

FrameFactory = Callable[["MockConnection"], SensorFrame | Observation | None]


def blank_frame(t_ms: int = 0, **fields: int) -> SensorFrame:
    """A frame of a robot standing still far from every wall."""
    base = dict(
        t_ms=t_ms,
        ir_left=150,
        ir_front=150,
        ir_right=150,
        ground=0,
        x_mm=0,
        y_mm=0,
        theta_mrad=0,
        ticks_left=0,
        ticks_right=0,
        status=1,
        battery_dv=112,
    )
    base.update(fields)
    return SensorFrame(**base)  # type: ignore[arg-type]


class MockConnection(MR32Readings, RobotConnection):
    def __init__(self, frames: FrameFactory, *, lockstep: bool = True) -> None:
        self._factory = frames
        self.lockstep = lockstep
        self.motors: list[tuple[int, int, int]] = []
        self.commands: list[Command] = []
        self.refuse: set[Command] = set()
        self.state = LinkState.DISCONNECTED
        self._answered = asyncio.Event()
        self._answered.set()
        self.frames_sent = 0
        self._profile = (RobotConfig(), IRModelConfig())

    async def connect(self) -> None:
        self.state = LinkState.LIVE

    async def close(self) -> None:
        self.state = LinkState.CLOSED

    def use_profile(self, robot: RobotConfig, ir: IRModelConfig) -> None:
        self._profile = (robot, ir)  # MR32 frames are converted only if the script sends any

    async def read_observation(self) -> Observation:
        item = await self._next()
        if isinstance(item, Observation):
            return item  # a script for any robot: observations as they are
        if self._observer is None:
            self._observer = MR32Observer(*self._profile)
        return self._observer(item)

    async def read_frame(self) -> SensorFrame:
        item = await self._next()
        if not isinstance(item, SensorFrame):
            raise TypeError("this scripted robot sends observations, not SENSORS frames")
        return item

    async def _next(self) -> SensorFrame | Observation:
        if self.lockstep:
            await self._answered.wait()
            self._answered.clear()
        frame = self._factory(self)
        if frame is None:
            self.state = LinkState.LOST
            raise LinkLost("the scripted robot went away")
        self.frames_sent += 1
        return frame

    async def send_motors(self, left: int, right: int, ttl_ms: int = 200) -> None:
        self.motors.append((left, right, ttl_ms))
        self._answered.set()

    async def command(self, command: Command) -> CommandResult:
        self.commands.append(command)
        return CommandResult.REFUSED if command in self.refuse else CommandResult.DONE

    def status(self) -> LinkStatus:
        counters = {"frames": self.frames_sent}
        return LinkStatus(kind=SourceKind.MOCK, state=self.state, counters=counters)
