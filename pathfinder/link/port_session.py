"""The per-port half of the PC side: sending frames, dispatching received ones, HELLO, COMMAND.

``SerialConnection`` adds the lifetime around it (supervision, reconnects,
the ``RobotConnection`` methods); this class holds what one handshake needs
and what must survive a reconnect (seq and cmd_id counters, the boot id seen
last, the counters).
"""

from __future__ import annotations

import asyncio
from collections import Counter, deque
from dataclasses import fields

from pathfinder.clock import Clock
from pathfinder.connection import (
    Command,
    CommandResult,
    LinkLost,
    LinkState,
    RobotConnectionError,
)
from pathfinder.link.codec import Decoder, encode
from pathfinder.link.config import LinkConfig
from pathfinder.link.port import Opener, Port
from pathfinder.link.timing import first_or_timeout
from pathfinder.link.wire_messages import (
    PROTOCOL_VERSION,
    CommandAck,
    CommandMsg,
    Hello,
    HelloAck,
    LinkStats,
    Message,
    Sensors,
)
from pathfinder.robots.mr32 import SensorFrame


class PortSession:
    def __init__(self, port: str, config: LinkConfig, clock: Clock, opener: Opener) -> None:
        self.port = port
        self.config = config
        self.clock = clock
        self._opener = opener
        self._decoder = Decoder()
        self._port: Port | None = None
        self._state = LinkState.DISCONNECTED
        self._detail = ""
        self._frames: deque[SensorFrame | LinkLost] = deque()
        self._frame_ready = asyncio.Event()
        self._hello: asyncio.Future[HelloAck] | None = None
        self._pending: dict[int, asyncio.Future[CommandResult]] = {}
        self._seq = 0
        self._cmd_id = 0
        self._boot_id: int | None = None
        self._firmware: int | None = None
        self._cycle_ms: int | None = None
        self._boot_changed = False
        self._last_valid = clock.now()
        self._last_sensors = clock.now()
        self._last_t_ms: int | None = None
        self._robot_stats: LinkStats | None = None
        self._rebooted = ""
        self.tx: Counter[str] = Counter(
            tx_frames=0, tx_bytes=0, tx_dropped=0, commands_resent=0, commands_failed=0,
            frames_dropped=0, ignored=0, losses=0,
        )  # fmt: skip

    # -- port -------------------------------------------------------------------

    async def _open(self) -> None:
        self._state = LinkState.CONNECTING
        try:
            self._port = await Port.open(self._opener, self.port, self.config.baud, self._on_bytes)
        except (OSError, ValueError) as exc:  # serial.SerialException is an OSError
            raise RobotConnectionError(f"cannot open {self.port}: {exc}") from exc

    async def _close_port(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            await port.close(self.config.close_timeout_s)

    def _send(self, msg: Message) -> None:
        data = encode(msg, self._seq)
        if self._port is None or not self._port.write(data):
            self.tx["tx_dropped"] += 1
            return
        self._seq = (self._seq + 1) & 0xFF
        self.tx["tx_frames"] += 1
        self.tx["tx_bytes"] += len(data)

    # -- receiving --------------------------------------------------------------

    def _on_bytes(self, data: bytes) -> None:
        now = self.clock.now()
        for msg in self._decoder.feed(data):
            self._last_valid = now
            if isinstance(msg, Sensors):
                self._on_sensors(msg, now)
            elif isinstance(msg, HelloAck):
                if self._hello is not None and not self._hello.done():
                    self._hello.set_result(msg)
            elif isinstance(msg, CommandAck):
                self._on_ack(msg)
            elif isinstance(msg, LinkStats):
                self._robot_stats = msg
            else:  # a PC → robot message: an echo or a crossed wire
                self.tx["ignored"] += 1

    def _on_sensors(self, msg: Sensors, now: float) -> None:
        if self._state not in (LinkState.LIVE, LinkState.STALE):
            return  # before HELLO_ACK the boot is unknown
        if self._last_t_ms is not None and msg.t_ms < self._last_t_ms:
            self._rebooted = (
                f"robot clock went back from {self._last_t_ms} to {msg.t_ms} ms (reboot)"
            )
            self._state = LinkState.CONNECTING
            self._wake_supervisor()
            return
        self._last_t_ms = msg.t_ms
        self._last_sensors = now
        if len(self._frames) >= self.config.frame_queue:
            self.tx["frames_dropped"] += 1
            del self._frames[1 if isinstance(self._frames[0], LinkLost) else 0]
        self._frames.append(msg.to_frame(now, self._boot_id or 0))
        self._frame_ready.set()

    def _on_ack(self, msg: CommandAck) -> None:
        fut = self._pending.get(msg.cmd_id)
        if fut is None or fut.done():
            return  # the ack of a resend we no longer wait for
        try:
            fut.set_result(CommandResult(msg.result))
        except ValueError:
            fut.set_exception(
                RobotConnectionError(
                    f"robot acknowledged cmd_id {msg.cmd_id} with "
                    f"result {msg.result}, which is not 0, 1 or 2"
                )
            )

    def _wake_supervisor(self) -> None:
        """Overridden by the connection: something needs the supervisor's attention."""

    # -- handshake and commands -------------------------------------------------

    async def _handshake(self) -> None:
        assert self._port is not None
        c = self.config
        self._state = LinkState.CONNECTING
        self._decoder.reset_sequence()
        # A fragment the last port left in the decoder (the cable came out mid-frame) must
        # not swallow this port's first frame: the robot's own opening delimiter may have
        # been flushed with the old input when the port was opened.
        self._decoder.feed(b"\x00")
        self._port.write(b"\x00")  # a receiver that joined mid-frame drops the fragment
        loop = asyncio.get_running_loop()
        for _ in range(c.hello_tries):
            self._hello = loop.create_future()
            self._send(Hello())
            await first_or_timeout(self.clock, c.hello_timeout_s, self._hello, self._port.closed)
            if self._hello.done():
                break
            if self._port.closed.done():
                raise RobotConnectionError(f"{self.port} closed during the handshake")
        else:
            raise RobotConnectionError(
                f"no HELLO_ACK from the robot on {self.port} after {c.hello_tries} tries of "
                f"{c.hello_timeout_s} s: is it powered, at {c.baud} baud, running link protocol v1?"
            )
        ack, self._hello = self._hello.result(), None
        if ack.version != PROTOCOL_VERSION:
            raise RobotConnectionError(
                f"the robot on {self.port} speaks link protocol v{ack.version}, "
                f"this runtime speaks v{PROTOCOL_VERSION}"
            )
        if self._boot_id is not None and ack.boot_id != self._boot_id:
            self._boot_changed = True
        self._boot_id, self._firmware, self._cycle_ms = ack.boot_id, ack.firmware, ack.cycle_ms
        self._last_valid = self.clock.now()
        self._last_t_ms = None
        self._rebooted = ""

    async def _disarm(self) -> None:
        """After every handshake, before going live: the robot may still be armed from before."""
        await self._command(Command.DISARM)

    def _go_live(self) -> None:
        self._last_sensors = self.clock.now()
        self._state = LinkState.LIVE
        self._detail = ""

    def _next_cmd_id(self) -> int:
        self._cmd_id = (self._cmd_id + 1) & 0xFF
        return self._cmd_id

    async def _command(self, command: Command) -> CommandResult:
        c = self.config
        cmd_id = self._next_cmd_id()
        fut: asyncio.Future[CommandResult] = asyncio.get_running_loop().create_future()
        self._pending[cmd_id] = fut
        try:
            for attempt in range(1 + c.command_max_resends):
                if attempt:
                    self.tx["commands_resent"] += 1
                self._send(CommandMsg(cmd_id, command))
                if await first_or_timeout(self.clock, c.command_resend_s, fut):
                    return fut.result()
            self.tx["commands_failed"] += 1
            raise RobotConnectionError(
                f"the robot on {self.port} did not acknowledge {command.name} (cmd_id {cmd_id}) "
                f"after {1 + c.command_max_resends} sends {c.command_resend_s} s apart"
            )
        finally:
            self._pending.pop(cmd_id, None)

    def _fail_pending(self, exc: Exception) -> None:
        for fut in self._pending.values():
            if not fut.done():
                fut.set_exception(exc)

    def _current_state(self) -> LinkState:
        if self._state is LinkState.LIVE and (
            self.clock.now() - self._last_sensors > self.config.stale_s
        ):
            return LinkState.STALE
        return self._state

    def _robot_counters(self) -> dict[str, int]:
        if self._robot_stats is None:
            return {}
        return {f"robot_{f.name}": getattr(self._robot_stats, f.name) for f in fields(LinkStats)}
