"""An open serial port as the link sees it: bytes in through a callback, bytes out, a bounded close.

Opening goes through an ``Opener`` so tests and tools can substitute their own
transport; the default opens any path pyserial accepts (a USB CDC device, a
UART, or the slave side of a pseudo-terminal) with ``serial_asyncio_fast``,
which runs the blocking ``open``/``close`` calls in the default executor and
the reads and writes on the event loop.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Awaitable, Callable

import serial_asyncio_fast

ProtocolFactory = Callable[[], asyncio.Protocol]
Opener = Callable[[str, int, ProtocolFactory], Awaitable[tuple[asyncio.BaseTransport, object]]]


async def open_serial(
    path: str, baud: int, factory: ProtocolFactory
) -> tuple[asyncio.BaseTransport, object]:
    """The default opener: a raw 8N1 serial port at ``baud``."""
    loop = asyncio.get_running_loop()
    return await serial_asyncio_fast.create_serial_connection(loop, factory, path, baudrate=baud)


class _Protocol(asyncio.Protocol):
    def __init__(
        self, on_data: Callable[[bytes], None], closed: asyncio.Future[Exception | None]
    ) -> None:
        self._on_data = on_data
        self._closed = closed

    def data_received(self, data: bytes) -> None:
        self._on_data(data)

    def connection_lost(self, exc: Exception | None) -> None:
        if not self._closed.done():
            self._closed.set_result(exc)


class Port:
    """One opening of the port; a reconnect makes a new ``Port``."""

    def __init__(
        self, transport: asyncio.BaseTransport, closed: asyncio.Future[Exception | None]
    ) -> None:
        self._transport = transport
        self.closed = closed
        """Resolves with the error (or None) once the port is gone, whoever closed it."""

    @classmethod
    async def open(
        cls, opener: Opener, path: str, baud: int, on_data: Callable[[bytes], None]
    ) -> Port:
        closed: asyncio.Future[Exception | None] = asyncio.get_running_loop().create_future()
        transport, _ = await opener(path, baud, lambda: _Protocol(on_data, closed))
        return cls(transport, closed)

    @property
    def is_open(self) -> bool:
        return not self.closed.done() and not self._transport.is_closing()

    def write(self, data: bytes) -> bool:
        """Queue bytes for the wire; False (nothing written) once the port is closing."""
        if not self.is_open:
            return False
        self._transport.write(data)  # type: ignore[attr-defined]
        return True

    async def close(self, timeout_s: float) -> None:
        """Close and wait (wall time, bounded) for the OS to release the port.

        A port whose peer stopped reading may never flush; after ``timeout_s``
        it is aborted, dropping what was still queued.
        """
        if not self._transport.is_closing():
            self._transport.close()
        try:
            await asyncio.wait_for(asyncio.shield(self.closed), timeout_s)
        except TimeoutError:
            with contextlib.suppress(Exception):
                self._transport.abort()  # type: ignore[attr-defined]
