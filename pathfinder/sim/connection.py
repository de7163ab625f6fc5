"""``RobotConnection`` over an in-process ``SimRobot``: lockstep, as fast as it goes or paced.

Simulated time moves one cycle each time the runtime answers a frame with
``send_motors``, in both modes, so a run is exactly repeatable: the same maze,
seed and config give the same run however fast the machine is.  ``lockstep``
(headless runs and tests) goes as fast as the CPU allows.  ``realtime`` (the
dashboard) also waits for each cycle's slot on the wall clock, ``cycle_ms /
speed`` apart: the speed is an upper bound, never a change of physics.  When
the runtime cannot keep it, the world waits for it (a real robot could not, and
counts those cycles stale: see the arbiter), and ``status()`` says the speed
reached.  Neither mode needs a background task.
"""

from __future__ import annotations

import asyncio
import math
from typing import Literal

from pathfinder.clock import Clock, ManualClock
from pathfinder.config import PacingConfig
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
from pathfinder.results import SourceKind
from pathfinder.robots.mr32 import MR32Readings, SensorFrame
from pathfinder.sim.robot import SimRobot
from pathfinder.sim.world import World

Mode = Literal["lockstep", "realtime"]
_LIVE, _CLOSED = LinkState.LIVE, LinkState.CLOSED  # read every cycle


class SimConnection(MR32Readings, RobotConnection):
    def __init__(
        self,
        robot: SimRobot,
        clock: Clock,
        *,
        mode: Mode = "lockstep",
        speed: float = 1.0,
        pacing: PacingConfig | None = None,
    ) -> None:
        """``clock`` is robot time in lockstep (a ManualClock this connection moves), and
        the wall clock that paces the cycles in real time (robot time is then a ManualClock
        of its own, from 0, as in lockstep: ``robot_clock``)."""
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
        self.pacing = pacing or PacingConfig()
        # Robot time: the cycles simulated. The runtime judges staleness on it, so a frame
        # the world waited for is never stale, whatever the wall clock did meanwhile.
        lockstep_clock = clock if isinstance(clock, ManualClock) and mode == "lockstep" else None
        self._robot_clock = lockstep_clock or ManualClock()
        self._due = 0.0  # wall time the next cycle may be simulated (real time)
        self._stepped = 0.0  # wall time the last cycle was simulated
        self._window = (0.0, 0)  # (wall time, steps) where the speed measurement began
        self._reached: float | None = None  # simulated seconds per wall second, measured
        self._state = LinkState.DISCONNECTED
        # Lockstep hand-over: set by send_motors, awaited by the next read_frame.
        # A flag and at most one future (one reader), lighter than asyncio.Event.
        self._answered = False
        self._answer_waiter: asyncio.Future[None] | None = None
        self._frames = 0  # frames returned
        self._steps = 0  # cycles simulated since connect
        self._period = robot.cycle_ms / 1000.0 / speed
        self._cycle_s = robot.cycle_ms / 1000.0  # robot time's step

    @property
    def world(self) -> World:
        return self.robot.world

    def ground_truth(self) -> World:
        return self.robot.world

    def robot_clock(self) -> ManualClock:
        return self._robot_clock

    @property
    def speed_reached(self) -> float | None:
        """Simulated seconds per wall second over the last measuring window (real time)."""
        return self._reached

    async def connect(self) -> None:
        if self._state is LinkState.CLOSED:
            raise RobotConnectionError("this SimConnection was closed; make a new one")
        if self._state is LinkState.LIVE:
            return  # already connected: keep the time line
        self._state = LinkState.LIVE
        self._due = self._stepped = self.clock.now()
        self._window = (self._due, self._steps)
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
            frame = await self._next_paced()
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
        frame = self.robot.frame(self._robot_clock.now())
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
        self._robot_clock.advance(self._cycle_s)

    async def _next_lockstep(self) -> SensorFrame:
        """The next frame, stamped: time moves one cycle once the last frame was answered."""
        if self._frames:
            if not self._answered:
                await self._answer_awaited()
            self._advance()
        self._answered = False
        return self.robot.frame(self._robot_clock.now())

    async def _next_paced(self) -> SensorFrame:
        """Lockstep, and each cycle no sooner than its slot on the wall clock.

        A reader that fell behind (a slow machine, a stop) starts a new slot grid
        from now once it is more than ``catch_up_s`` late: the speed is a bound, not
        a debt to pay back in a burst.
        """
        if self._frames:
            if not self._answered:
                await self._answer_awaited()
            wall = self.clock
            now = wall.now()
            if self._due > now:
                await wall.sleep(self._due - now)
                now = wall.now()
            elif now - self._due > self.pacing.catch_up_s:
                self._due = now
            if now - self._stepped > self.pacing.catch_up_s:  # stopped meanwhile, or paused:
                self._window = (now, self._steps)  # no measure of the machine's speed
            self._stepped = now
            self._due += self._period
            self._advance()
            self._measure(now)
        self._answered = False
        return self.robot.frame(self._robot_clock.now())

    def _measure(self, now: float) -> None:
        since, steps = self._window
        if now - since >= self.pacing.measure_s:
            self._reached = (self._steps - steps) * self._cycle_s / (now - since)
            self._window = (now, self._steps)

    async def send_motors(self, left: int, right: int, ttl_ms: int = 200) -> None:
        self._check_live()
        self.robot.set_motors(left, right, ttl_ms)
        self._answer()

    async def command(self, command: Command) -> CommandResult:
        self._check_live()
        return self.robot.command(command)

    def status(self) -> LinkStatus:
        if self.mode != "realtime":
            return LinkStatus(
                kind=SourceKind.SIM,
                state=self._state,
                boot_id=self.robot.boot_id,
                cycle_ms=self.robot.cycle_ms,
                counters={"frames": self._frames},
                detail=self.mode,
            )
        reached = self._reached
        kept = reached is None or reached >= self.speed * self.pacing.kept_share
        detail = f"realtime x{self.speed:g}"
        if not kept:
            detail += f", reached x{reached:.3g}: this machine cannot keep up"
        return LinkStatus(
            kind=SourceKind.SIM,
            state=self._state,
            boot_id=self.robot.boot_id,
            cycle_ms=self.robot.cycle_ms,
            counters={"frames": self._frames},
            detail=detail,
            speed={"asked": self.speed, "reached": reached, "kept": kept},
        )
