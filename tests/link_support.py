"""Shared pieces of the link tests: a scripted robot on a real pty, and bounded waits.

Waiting is always on a condition with a wall-time bound (real bytes cross a
real pty, which the kernel delivers asynchronously); protocol time is a
``ManualClock`` the test advances itself.
"""

from __future__ import annotations

import asyncio
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import pytest
from cobs import cobs

from pathfinder.connection import CommandResult
from pathfinder.link.codec import Decoder, crc16, encode
from pathfinder.link.emulator import Emulator
from pathfinder.link.endpoints import PtyEndpoint
from pathfinder.link.firmware_bridge import FirmwareEmulator, build_host_firmware
from pathfinder.link.wire_messages import CommandAck, CommandMsg, Hello, HelloAck, Message, Sensors

WAIT_S = 3.0
M = TypeVar("M")


async def wait_until(predicate: Callable[[], object], timeout: float = WAIT_S) -> None:
    """Poll ``predicate`` on the event loop until true; fail after ``timeout`` wall seconds."""
    async with asyncio.timeout(timeout):
        while not predicate():
            await asyncio.sleep(0.001)


async def settle(turns: int = 20) -> None:
    """Let pure-asyncio work that is already due run (no I/O involved), a fixed number of turns."""
    for _ in range(turns):
        await asyncio.sleep(0)


def sensors(t_ms: int = 40, **fields: int) -> Sensors:
    base = dict(
        t_ms=t_ms, ir_left=100, ir_front=200, ir_right=300, ground=0, x_mm=0, y_mm=0,
        theta_mrad=0, ticks_left=0, ticks_right=0, status=0, battery_dv=112,
    )  # fmt: skip
    base.update(fields)
    return Sensors(**base)


def raw_frame(type_: int, seq: int, payload: bytes) -> bytes:
    """A frame with a correct CRC around any type and payload (for unknown / wrong-length tests)."""
    head = bytes((type_, seq)) + payload
    return cobs.encode(head + crc16(head).to_bytes(2, "little")) + b"\x00"


class ScriptedRobot:
    """The robot's end of a real pty, played by the test.

    It records every byte and message the PC sends and, unless told otherwise,
    answers HELLO and COMMAND the way the protocol says.
    """

    def __init__(
        self,
        *,
        version: int = 1,
        boot_id: int = 0x1234ABCD,
        firmware: int = 7,
        cycle_ms: int = 40,
        answer_hello: bool = True,
        answer_commands: bool = True,
    ) -> None:
        self.version, self.boot_id, self.firmware, self.cycle_ms = (
            version,
            boot_id,
            firmware,
            cycle_ms,
        )
        self.answer_hello = answer_hello
        self.answer_commands = answer_commands
        self.ack_after: dict[int, int] = {}
        """cmd_id → how many copies to ignore before acknowledging."""
        self.decoder = Decoder()
        self.raw = bytearray()
        self.messages: list[Message] = []
        self.seq = 0
        self.endpoint = PtyEndpoint(self._on_data, tx_limit=1 << 20)
        self.path = self.endpoint.path

    def _on_data(self, data: bytes) -> None:
        self.raw += data
        for msg in self.decoder.feed(data):
            self.messages.append(msg)
            if isinstance(msg, Hello) and self.answer_hello:
                self.send(HelloAck(self.version, self.firmware, self.boot_id, self.cycle_ms))
            elif isinstance(msg, CommandMsg) and self.answer_commands:
                copies = sum(
                    1 for m in self.messages if isinstance(m, CommandMsg) and m.cmd_id == msg.cmd_id
                )
                if copies > self.ack_after.get(msg.cmd_id, 0):
                    self.send(CommandAck(msg.cmd_id, CommandResult.DONE))

    def of(self, cls: type[M]) -> list[M]:
        return [m for m in self.messages if isinstance(m, cls)]

    def send(self, msg: Message, seq: int | None = None, *, check: bool = True) -> bytes:
        if seq is None:
            seq, self.seq = self.seq, (self.seq + 1) & 0xFF
        data = encode(msg, seq, check=check)
        self.endpoint.write(data)
        return data

    def write(self, data: bytes) -> None:
        self.endpoint.write(data)

    def close(self) -> None:
        self.endpoint.close()


# -- the two robot sides: the Python emulator and the C firmware (firmware/) ---------------

ROBOT_SIDES = ("python", "c")
"""Parametrise a test over these to run it against both implementations of the robot side."""

_built: list[Path] = []


def c_firmware() -> Path:
    """The host build of the C firmware, built once per session (``make -C firmware host``).

    Skips only when no C toolchain is installed at all (``.ci/run`` installs one); a
    build that fails is a test failure.
    """
    if not _built:
        if shutil.which("make") is None or not any(map(shutil.which, ("cc", "gcc", "clang"))):
            pytest.skip("the C firmware tests need make and a C compiler (.ci/run installs them)")
        _built.append(build_host_firmware())
    return _built[0]


def emulator_for(side: str, *args: Any, **kwargs: Any) -> Emulator | FirmwareEmulator:
    """An ``Emulator`` (side "python") or a ``FirmwareEmulator`` running the C build ("c")."""
    if side == "python":
        return Emulator(*args, **kwargs)
    return FirmwareEmulator(*args, binary=c_firmware(), **kwargs)
