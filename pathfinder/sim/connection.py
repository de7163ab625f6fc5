"""``RobotConnection`` over an in-process ``SimRobot``: lockstep or real time.

Lockstep is for headless runs and tests: simulated time moves one cycle each
time the runtime answers a frame with ``send_motors``, so a run is exactly
repeatable and as fast as the CPU allows.  Real time is for watching a run:
frames fall due on the clock at ``cycle_ms / speed`` and the world keeps
moving (with the last command) when the reader is late, as a real robot would.
Neither mode needs a background task.
"""

from __future__ import annotations

import asyncio
import math
from typing import Literal

from pathfinder.clock import Clock, ManualClock
from pathfinder.connection import (
    Command,
    CommandResult,
    LinkLost,
    LinkState,
    LinkStatus,
    Observation,
    RobotConnection,
    RobotConnectionError,
)
from pathfinder.mr32 import MR32Readings, SensorFrame
from pathfinder.sim.robot import SimRobot
from pathfinder.sim.world import World

Mode = Literal["lockstep", "realtime"]
_EPS = 1e-9  # slack for float cycle deadlines
_LIVE, _CLOSED = LinkState.LIVE, LinkState.CLOSED  # read every cycle


class SimConnection(MR32Readings, RobotConnection):
    def __init__(
        self,
        robot: SimRobot,
        clock: Clock,
        *,
        mode: Mode = "lockstep",
        speed: float = 1.0,
    ) -> None:
        if mode not in ("lockstep", "realtime"):
            raise ValueError(f"SimConnection mode must be 'lockstep' or 'realtime', not {mode!r}")
        if mode == "lockstep" and not isinstance(clock, ManualClock):
            raise ValueError("lockstep mode moves the clock itself: pass a ManualClock")
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"SimConnection speed must be a positive number, not {speed!r}")
        self.robot = robot
        self.clock = clock
        self.mode = mode
        self.speed = speed
        self._state = LinkState.DISCONNECTED
        # Lockstep hand-over: set by send_motors, awaited by the next read_frame.
        # A flag and at most one future (one reader), lighter than asyncio.Event.
        self._answered = False
        self._answer_waiter: asyncio.Future[None] | None = None
        self._frames = 0  # frames returned
        self._steps = 0  # cycles simulated since connect
        self._t0 = 0.0
        self._period = robot.cycle_ms / 1000.0 / speed
        self._cycle_s = robot.cycle_ms / 1000.0  # lockstep's clock step

    @property
    def world(self) -> World:
        return self.robot.world

    def ground_truth(self) -> World:
        return self.robot.world

    async def connect(self) -> None:
        if self._state is LinkState.CLOSED:
            raise RobotConnectionError("this SimConnection was closed; make a new one")
        if self._state is LinkState.LIVE:
            return  # already connected: keep the time line
        self._state = LinkState.LIVE
        self._t0 = self.clock.now()
        self._answered = False

    async def close(self) -> None:
        if self._state is LinkState.CLOSED:
            return
        self.robot.disarm()
        self._state = LinkState.CLOSED
        self._answer()  # wake a reader blocked in lockstep, so it sees the close

    def _check_live(self) -> None:  # twice a cycle: the states bound at module level
        state = self._state
        if state is _CLOSED:
            raise LinkLost("the simulator connection is closed")
        if state is not _LIVE:
            raise RobotConnectionError("SimConnection used before connect()")

    async def read_frame(self) -> SensorFrame:
        self._check_live()
        if self.mode == "lockstep":
            frame = await self._next_lockstep()
        else:
            frame = (await self._next_realtime()).stamped(self.clock.now())
        self._frames += 1
        return frame

    async def read_observation(self) -> Observation:
        # MR32Readings' conversion, with ``_next_lockstep`` inlined on the lockstep path: no
        # coroutine below this one per cycle.
        observer = self._observer
        if observer is None:
            return await super().read_observation()
        if self._state is not _LIVE or self.mode != "lockstep":
            return observer(await self.read_frame())
        if self._frames:
            if not self._answered:
                await self._answer_awaited()
            self._advance()
        self._answered = False
        frame = self.robot.frame(self.clock.now())
        self._frames += 1
        return observer(frame)

    def _answer(self) -> None:
        self._answered = True
        waiter, self._answer_waiter = self._answer_waiter, None
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    def _answer_awaited(self) -> asyncio.Future[None]:
        """A future the slewer's answer to the last frame resolves.

        A plain future, awaited by the reader itself: no coroutine between. ``_answer``
        takes it off before resolving it, and never resolves one that is already done
        (a run cancelled while waiting).
        """
        waiter: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        self._answer_waiter = waiter
        return waiter

    def _advance(self) -> None:
        """The last frame was answered: the world moves one cycle on."""
        self._check_live()
        self.robot.step_motion()
        self._steps += 1
        assert isinstance(self.clock, ManualClock)
        self.clock.advance(self._cycle_s)

    async def _next_lockstep(self) -> SensorFrame:
        """The next frame, stamped: time moves one cycle once the last frame was answered."""
        if self._frames:
            if not self._answered:
                await self._answer_awaited()
            self._advance()
        self._answered = False
        return self.robot.frame(self.clock.now())

    async def _next_realtime(self) -> SensorFrame:
        wanted = self._steps + 1 if self._frames else 0
        delay = self._t0 + wanted * self._period - self.clock.now()
        if delay > 0:
            await self.clock.sleep(delay)
            self._check_live()
        due = max(wanted, math.floor((self.clock.now() - self._t0) / self._period + _EPS))
        frame: SensorFrame | None = None
        while self._steps < due:
            frame = self.robot.step()
            self._steps += 1
        return frame if frame is not None else self.robot.frame()

    async def send_motors(self, left: int, right: int, ttl_ms: int = 200) -> None:
        self._check_live()
        self.robot.set_motors(left, right, ttl_ms)
        self._answer()

    async def command(self, command: Command) -> CommandResult:
        self._check_live()
        return self.robot.command(command)

    def status(self) -> LinkStatus:
        return LinkStatus(
            kind="sim",
            state=self._state,
            boot_id=self.robot.boot_id,
            cycle_ms=self.robot.cycle_ms,
            counters={"frames": self._frames},
            detail=f"{self.mode} x{self.speed:g}" if self.mode == "realtime" else self.mode,
        )
