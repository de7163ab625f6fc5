"""Byte endpoints for the robot side: a fresh pseudo-terminal, or an existing serial device.

The emulator and the relay sit on these.  Output is bounded like a UART's
FIFO: bytes nobody reads pile up only to ``tx_limit``, then whole writes are
dropped (``tx_dropped``) — a robot never blocks on a PC that is not
listening.

A pty endpoint holds the master side and also keeps the slave open itself, so
a client may close and reopen the slave path (a reconnect) without the master
seeing a hang-up.  The slave is put in raw mode so the line discipline never
rewrites bytes (no echo, no CR/LF translation).
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import tty
from collections.abc import Callable

import serial_asyncio_fast

DataCallback = Callable[[bytes], None]
_READ_CHUNK = 4096


class PtyEndpoint:
    """The master of a new pty; clients open ``path`` as if it were a serial port."""

    def __init__(self, on_data: DataCallback, tx_limit: int) -> None:
        self._on_data = on_data
        self._limit = tx_limit
        self._loop = asyncio.get_running_loop()
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.path = os.ttyname(self._slave)
        self._out = bytearray()
        self._writer = False
        self.tx_dropped = 0
        self._loop.add_reader(self._master, self._readable)

    @property
    def pending(self) -> int:
        """Bytes written but not yet taken by the kernel."""
        return len(self._out)

    def _readable(self) -> None:
        try:
            data = os.read(self._master, _READ_CHUNK)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:  # the pty went away under us
            self._loop.remove_reader(self._master)
            return
        if data:
            self._on_data(data)

    def write(self, data: bytes) -> None:
        if self._master < 0:
            return
        if len(self._out) + len(data) > self._limit:
            self.tx_dropped += 1
            return
        self._out += data
        self._flush()

    def _flush(self) -> None:
        try:
            written = os.write(self._master, self._out)
        except (BlockingIOError, InterruptedError):
            written = 0
        except OSError:
            written = len(self._out)  # nobody will ever read it
        del self._out[:written]
        if self._out and not self._writer:
            self._loop.add_writer(self._master, self._flush)
            self._writer = True
        elif not self._out and self._writer:
            self._loop.remove_writer(self._master)
            self._writer = False

    def close(self) -> None:
        if self._master < 0:
            return
        self._loop.remove_reader(self._master)
        if self._writer:
            self._loop.remove_writer(self._master)
        for fd in (self._master, self._slave):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._master = self._slave = -1


class _Protocol(asyncio.Protocol):
    def __init__(self, on_data: DataCallback) -> None:
        self._on_data = on_data

    def data_received(self, data: bytes) -> None:
        self._on_data(data)


class SerialEndpoint:
    """An existing serial device (a UART adapter wired to the PC, or another pty's slave)."""

    def __init__(self, transport: asyncio.Transport, path: str, tx_limit: int) -> None:
        self._transport = transport
        self._limit = tx_limit
        self.path = path
        self.tx_dropped = 0

    @classmethod
    async def open(
        cls, path: str, baud: int, on_data: DataCallback, tx_limit: int
    ) -> SerialEndpoint:
        loop = asyncio.get_running_loop()
        transport, _ = await serial_asyncio_fast.create_serial_connection(
            loop, lambda: _Protocol(on_data), path, baudrate=baud
        )
        return cls(transport, path, tx_limit)

    def write(self, data: bytes) -> None:
        if self._transport.is_closing():
            return
        if self._transport.get_write_buffer_size() + len(data) > self._limit:
            self.tx_dropped += 1
            return
        self._transport.write(data)

    def close(self) -> None:
        self._transport.close()
