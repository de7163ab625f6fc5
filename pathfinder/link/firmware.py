"""The robot's side of link protocol v1, on top of ``SimRobot``.

``SimRobot`` already implements arming, the e-stop latch and the MOTORS
watchdog; this adds what only exists on a wire: framing, seq numbers, HELLO,
COMMAND acknowledgement with de-duplication, the link-loss rule and
LINK_STATS.  It does no I/O itself: bytes come in through ``feed`` and go out
through the ``write`` callable, and time comes from the injected clock, so a
test can step it on a ``ManualClock`` while real bytes cross a pty.

Choices the protocol leaves open, as this firmware makes them:

* de-duplication remembers the last ``(cmd_id, command)`` and its result; a
  HELLO or a link loss forgets it (a new PC session may reuse cmd_ids);
* MOTORS ``ttl_ms`` outside 1…1000 is clamped into it, like the speeds;
* LINK_STATS counters wrap at 2^16;
* a reboot keeps the robot where it physically is, with a new boot id, the
  clock and odometry back at 0, disarmed, and seq starting again at 0.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from pathfinder.clock import Clock
from pathfinder.connection import CommandResult
from pathfinder.link.codec import Decoder, encode
from pathfinder.link.config import FirmwareConfig
from pathfinder.link.wire_messages import (
    PROTOCOL_VERSION,
    CommandAck,
    CommandMsg,
    Hello,
    HelloAck,
    LinkStats,
    Message,
    Motors,
    Sensors,
)
from pathfinder.sim.robot import SimRobot

_TTL_RANGE = (1, 1000)
_U16 = 0xFFFF
_DUE_EARLY_S = 1e-6
"""A tick deadline this close counts as reached.  A clock moved by repeated float
steps of one cycle (a test's or a lockstep's ``advance``) falls behind ``k·period``
by nanoseconds over a long run; without this slack a tick would wait one cycle more."""


class Firmware:
    def __init__(
        self,
        robot: SimRobot,
        clock: Clock,
        write: Callable[[bytes], None],
        config: FirmwareConfig | None = None,
    ) -> None:
        self.config = config or FirmwareConfig()
        self.clock = clock
        self._write = write
        self.received: Counter[str] = Counter()
        """Valid frames received, by message class name (a test's view into the robot)."""
        self.on_send: Callable[[Message], None] | None = None
        """Called with every message as it is sent (a tap for tests and tools)."""
        self.link_losses = 0
        self.overruns = 0
        self.boots = 0
        self._boot(robot)

    def _boot(self, robot: SimRobot) -> None:
        self.robot = robot
        self.decoder = Decoder()
        self._seq = 0
        self._last_command: tuple[int, int, CommandResult] | None = None
        self._last_rx = self.clock.now()
        self._link_up = False
        self._next_stats = self.clock.now() + self.config.link_stats_s
        self.boots += 1

    def reboot(self, robot: SimRobot) -> None:
        """Start over on a freshly booted ``robot`` (the caller places it where the old one was)."""
        self._boot(robot)

    # -- receiving --------------------------------------------------------------

    def feed(self, data: bytes) -> None:
        for msg in self.decoder.feed(data):
            self._last_rx = self.clock.now()
            self._link_up = True
            self.received[type(msg).__name__] += 1
            self._handle(msg)

    def _handle(self, msg: Message) -> None:
        robot = self.robot
        if isinstance(msg, Hello):
            self._last_command = None
            # Answered whatever the version: the PC decides what a mismatch means.
            self._send(
                HelloAck(PROTOCOL_VERSION, self.config.firmware, robot.boot_id, robot.cycle_ms)
            )
        elif isinstance(msg, Motors):
            ttl = min(max(msg.ttl_ms, _TTL_RANGE[0]), _TTL_RANGE[1])
            robot.set_motors(msg.left, msg.right, ttl)  # SimRobot clamps to ±100
        elif isinstance(msg, CommandMsg):
            key = (msg.cmd_id, msg.command)
            if self._last_command is not None and self._last_command[:2] == key:
                result = self._last_command[2]  # a resend: acknowledge again, apply once
            else:
                result = robot.command(msg.command)
                self._last_command = (*key, result)
            self._send(CommandAck(msg.cmd_id, int(result)))
        # Robot → PC types arriving here are valid frames (they keep the link alive)
        # but carry nothing for the robot.

    # -- sending ----------------------------------------------------------------

    def _send(self, msg: Message) -> None:
        if self.on_send is not None:
            self.on_send(msg)
        self._write(encode(msg, self._seq))
        self._seq = (self._seq + 1) & 0xFF

    def _stats(self) -> LinkStats:
        c = self.decoder.counters
        values = (c.rx_ok, c.crc, c.framing, c.length, c.lost, self.robot.watchdog_trips)
        return LinkStats(*(v & _U16 for v in values))

    # -- time -------------------------------------------------------------------

    def tick(self) -> None:
        """One robot cycle: link-loss rule, physics, SENSORS, and LINK_STATS when due."""
        now = self.clock.now()
        if self._link_up and now - self._last_rx >= self.config.link_loss_s:
            self._link_up = False
            self.link_losses += 1
            self.robot.disarm()
            self._last_command = None
            self.decoder.reset_sequence()
        frame = self.robot.step()
        self._send(Sensors.from_frame(frame))
        if now >= self._next_stats:
            self._send(self._stats())
            self._next_stats += self.config.link_stats_s
            if self._next_stats <= now:  # after a stall: one report, then a fresh schedule
                self._next_stats = now + self.config.link_stats_s

    async def run(self) -> None:
        """Tick every ``cycle_ms`` on deadlines ``start + k·period`` (late ticks catch up)."""
        period = self.robot.cycle_ms / 1000.0
        start, k = self.clock.now(), 0
        while True:
            k += 1
            await self.clock.sleep(start + k * period - self.clock.now() - _DUE_EARLY_S)
            self.tick()
            if (self.clock.now() - (start + k * period)) / period > self.config.max_catch_up_cycles:
                self.overruns += 1
                start, k = self.clock.now(), 0
