"""The runtime's side of link protocol v1 over a serial port.

Bytes arrive through the port's callback and are decoded at once; SENSORS go
to a bounded queue that ``read_frame`` drains.  One supervisor task, created
by ``connect`` and cancelled by ``close``, watches for link loss (no valid
frame for ``link_loss_s``, a port error, or a robot clock that jumped back,
i.e. a reboot) and reconnects with back-off.  A loss is raised from
``read_frame`` exactly once, as ``LinkLost``; after reconnecting the robot is
sent DISARM and nothing else, so motion never resumes unless the runtime arms
it again.  MOTORS are written by the caller's control cycle only: there is
deliberately no keep-alive task, so a stalled runtime lets the robot's
watchdog stop the motors.
"""

from __future__ import annotations

import asyncio
import math
import random
from collections.abc import Coroutine
from typing import Any

from pathfinder.clock import Clock, MonotonicClock
from pathfinder.connection import (
    Command,
    CommandResult,
    LinkLost,
    LinkState,
    LinkStatus,
    RobotConnection,
    RobotConnectionError,
)
from pathfinder.link.config import LinkConfig
from pathfinder.link.port import Opener, open_serial
from pathfinder.link.port_session import PortSession
from pathfinder.link.timing import Backoff, first_or_timeout
from pathfinder.link.wire_messages import CommandMsg, Motors
from pathfinder.results import SourceKind
from pathfinder.robots.mr32 import MR32Readings, SensorFrame

_LIVE = (LinkState.LIVE, LinkState.STALE)


class SerialConnection(MR32Readings, PortSession, RobotConnection):
    """A robot on ``port`` (``/dev/ttyUSB0``, ``/dev/ttyACM0``, a pty slave path, …)."""

    def __init__(
        self,
        port: str,
        config: LinkConfig | None = None,
        clock: Clock | None = None,
        *,
        opener: Opener | None = None,
        rng: random.Random | None = None,
    ) -> None:
        super().__init__(
            port, config or LinkConfig(), clock or MonotonicClock(), opener or open_serial
        )
        self._backoff = Backoff(self.config, rng or random.Random())
        self._supervisor: asyncio.Task[None] | None = None
        self._wake = asyncio.Event()
        self.reconnects = 0

    @property
    def boot_changed(self) -> bool:
        """True once a reconnect met a different ``boot_id``: odometry started over at 0."""
        return self._boot_changed

    def clear_boot_changed(self) -> None:
        """The runtime calls this after it re-based its odometry."""
        self._boot_changed = False

    # -- RobotConnection ----------------------------------------------------

    async def connect(self) -> None:
        if self._state is LinkState.CLOSED:
            raise RobotConnectionError(f"the connection to {self.port} was closed; make a new one")
        if self._supervisor is not None:
            return
        try:
            await self._open()
            await self._handshake()
            await self._disarm()
        except BaseException:
            await self._close_port()
            self._state = LinkState.DISCONNECTED
            raise
        self._go_live()
        self._supervisor = asyncio.create_task(self._supervise(), name=f"link {self.port}")

    async def close(self) -> None:
        if self._state is LinkState.CLOSED:
            return
        supervisor, self._supervisor = self._supervisor, None
        if supervisor is not None:
            supervisor.cancel()
            await asyncio.gather(supervisor, return_exceptions=True)
        if self._state in _LIVE:  # best effort: stop now rather than when the watchdog expires
            self._send(Motors(0, 0, self.config.motors_ttl_ms))
            self._send(CommandMsg(self._next_cmd_id(), Command.DISARM))
        self._state = LinkState.CLOSED
        self._fail_pending(RobotConnectionError(f"the connection to {self.port} was closed"))
        await self._close_port()
        self._frame_ready.set()

    async def read_frame(self) -> SensorFrame:
        while True:
            if self._frames:
                item = self._frames.popleft()
                if isinstance(item, LinkLost):
                    raise item
                return item
            if self._state in (LinkState.CLOSED, LinkState.DISCONNECTED):
                raise RobotConnectionError(f"the connection to {self.port} is {self._state.value}")
            self._frame_ready.clear()
            await self._frame_ready.wait()

    def discard_pending_loss(self) -> bool:
        """Forget a loss nobody read, and the frames from before it.

        A loss while no run was driving (stopped, paused) is queued for the
        next ``read_frame``; once the user has seen the link live again and
        pressed start, that old news must not pause the new start.
        """
        if not any(isinstance(item, LinkLost) for item in self._frames):
            return False
        self._frames.clear()
        return True

    async def send_motors(self, left: float, right: float, ttl_ms: int | None = None) -> None:
        """Write MOTORS now; floats are rounded, out-of-range values raise ValueError.

        While the link is down the frame is dropped (counted ``tx_dropped``):
        the runtime has been told by ``LinkLost`` and is writing zeros anyway.
        """
        ttl = self.config.motors_ttl_ms if ttl_ms is None else ttl_ms
        if not (math.isfinite(left) and math.isfinite(right)):
            self.tx["tx_nonfinite"] += 1  # never a command: a NaN would otherwise raise or drive
            left = left if math.isfinite(left) else 0.0
            right = right if math.isfinite(right) else 0.0
        msg = Motors(round(left), round(right), ttl)
        msg.check()
        if self._state not in _LIVE:
            self.tx["tx_dropped"] += 1
            return
        self._send(msg)

    async def command(self, command: Command) -> CommandResult:
        command = Command(command)
        if self._state not in _LIVE:
            raise LinkLost(
                f"cannot send {command.name}: the link to {self.port} is {self._state.value}"
            )
        return await self._command(command)

    def status(self) -> LinkStatus:
        counters = self._decoder.counters.as_dict() | self._robot_counters() | dict(self.tx)
        return LinkStatus(
            kind=SourceKind.SERIAL,
            state=self._current_state(),
            boot_id=self._boot_id,
            firmware=self._firmware,
            cycle_ms=self._cycle_ms,
            reconnects=self.reconnects,
            counters=counters,
            detail=self._detail,
        )

    # -- supervision --------------------------------------------------------

    def _wake_supervisor(self) -> None:
        self._wake.set()

    async def _supervise(self) -> None:
        while True:
            reason = await self._watch()
            await self._recover(reason)

    async def _watch(self) -> str:
        """Return why the link is gone, as soon as it is."""
        while True:
            self._wake.clear()
            if self._rebooted:
                return self._rebooted
            if self._port is None or self._port.closed.done():
                error = self._port.closed.result() if self._port else None
                return f"the port closed ({error or 'no error given'})"
            silent = self.clock.now() - self._last_valid
            if silent >= self.config.link_loss_s:
                return f"no valid frame for {silent:.2f} s"
            await first_or_timeout(
                self.clock, self.config.link_loss_s - silent, self._wake.wait(), self._port.closed
            )

    def _lose(self, reason: str) -> None:
        self.tx["losses"] += 1
        self._state = LinkState.LOST
        self._detail = reason
        lost = LinkLost(f"link to the robot on {self.port} lost: {reason}")
        self._frames.clear()
        self._frames.append(lost)
        self._frame_ready.set()
        self._fail_pending(lost)

    async def _recover(self, reason: str) -> None:
        rebooted = bool(self._rebooted)
        self._lose(reason)
        if rebooted and await self._try(self._handshake()):
            return
        due = self._schedule_retry(reason)  # back-off counts from the loss, not the close
        if self._port is not None and self._port.is_open:
            self._send(Motors(0, 0, self.config.motors_ttl_ms))  # in case one direction works
        await self._close_port()
        while True:
            await self.clock.sleep(due - self.clock.now())
            try:
                await self._open()
            except RobotConnectionError as exc:
                due = self._schedule_retry(str(exc))
                continue
            if await self._try(self._handshake()):
                return
            due = self._schedule_retry(self._detail)
            await self._close_port()

    def _schedule_retry(self, reason: str) -> float:
        delay = self._backoff.next_delay()
        self._state = LinkState.LOST
        self._detail = f"{reason}; reconnecting in {delay:.2f} s (attempt {self._backoff.attempt})"
        return self.clock.now() + delay

    async def _try(self, handshake: Coroutine[Any, Any, None]) -> bool:
        """Complete a handshake and the DISARM after it; on failure record why."""
        try:
            await handshake
            await self._disarm()
        except RobotConnectionError as exc:
            self._state = LinkState.LOST
            self._detail = str(exc)
            return False
        self._backoff.reset()
        self.reconnects += 1
        self._go_live()
        return True
