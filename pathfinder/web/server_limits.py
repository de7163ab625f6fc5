"""Connection limits of ``pathfinder serve``: the e-stop must answer while strangers hold sockets.

Requests that never finish their headers cost nothing to send, and the token
cannot help against them (it is in the headers that never complete).  With
1,100 of them a 1024-file process could not accept the e-stop at all and wrote
98 MB of "Too many open files" log in 20 s.  Hence, without any timed loop of
our own:

* the process's open-file limit is raised to its hard limit at start;
* a connection must complete its request headers within ``header_timeout_s``
  (and again after each response), else it is closed;
* at most ``max_connections`` are open: a new one beyond that evicts the oldest
  connection that is not serving a request (half-open or idle keep-alive), so
  an attacker's pile of stale sockets never crowds out a fresh e-stop;
* the event loop's accept-error log is rate-limited;
* stream (WebSocket) connections, which leave that count when they upgrade,
  have a cap of their own, ``max_streams``: an upgrade beyond it is answered
  503 before any of the app runs (2,000 handshakes that never read used to
  delay the e-stop by up to 41 s and drop the control loop to half its rate);
* a stream client that stops reading is dropped: once the socket's buffer
  (``stream_socket_buffer_bytes``) and the transport's are full, a send that
  cannot go out within ``stream_send_timeout_s`` aborts the connection
  (``close`` would wait for a buffer that never drains, holding the file and
  the memory);
* the stream takes no compression (``permessage-deflate``): each of a client's
  frames of a few bytes could inflate to ``ws_max_message_bytes``, and uvicorn
  queues every frame of one read before it pauses, so a client sending 60 kB
  frames compressed to 100 bytes pushed the server past 400 MB; nor would the
  server's own frames be worth compressing once per client.

uvicorn's own ``limit_concurrency`` answers 503 once the count is reached,
which would refuse the e-stop too; it is therefore not used.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import resource
import socket
import time
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field
from uvicorn.protocols.http.h11_impl import H11Protocol
from uvicorn.protocols.utils import ClientDisconnected
from uvicorn.protocols.websockets.websockets_sansio_impl import WebSocketsSansIOProtocol

log = logging.getLogger(__name__)


class ServerLimits(BaseModel):
    """Connection and header limits of the HTTP server."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    max_connections: int = Field(
        256,
        ge=2,
        description="open connections at most (20 dashboard tabs use about 40); beyond it "
        "the oldest connection not serving a request is closed",
    )
    header_timeout_s: float = Field(
        5.0, gt=0, description="a connection must send complete request headers this soon"
    )
    keep_alive_s: float = Field(5.0, gt=0, description="idle keep-alive connections close after")
    max_header_bytes: int = Field(
        16 * 1024, ge=1024, description="largest request head (h11's incomplete-event limit)"
    )
    ws_max_message_bytes: int = Field(
        4 * 1024,
        ge=1024,
        description="largest message a stream client may send (the stream is one-way; "
        "the dashboard sends nothing); a bigger one closes the connection (1009)",
    )
    max_streams: int = Field(
        32,
        ge=1,
        description="open stream (WebSocket) connections at most: one per dashboard tab; "
        "an upgrade beyond it is answered 503",
    )
    stream_send_timeout_s: float = Field(
        5.0,
        gt=0,
        description="a stream client whose socket accepts nothing for this long is dropped",
    )
    stream_socket_buffer_bytes: int = Field(
        256 * 1024,
        ge=16 * 1024,
        description="kernel send buffer of a stream socket (SO_SNDBUF; Linux doubles it): "
        "about 10 s of telemetry at 1x; left to autotuning it grows to 4 MB, which a client "
        "that never reads takes half a minute to fill and holds in kernel memory",
    )
    accept_log_interval_s: float = Field(
        10.0, gt=0, description="at most one accept-error log line per interval"
    )


def raise_open_file_limit() -> tuple[int, int]:
    """Soft RLIMIT_NOFILE up to the hard limit; returns ``(soft, hard)`` afterwards."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard == resource.RLIM_INFINITY or soft < hard:
        target = hard if hard != resource.RLIM_INFINITY else max(soft, 1 << 20)
        try:
            resource.setrlimit(resource.RLIMIT_NOFILE, (target, hard))
        except (ValueError, OSError) as exc:  # e.g. macOS caps at OPEN_MAX
            log.warning("cannot raise the open-file limit from %d: %s", soft, exc)
    return resource.getrlimit(resource.RLIMIT_NOFILE)


class RateLimitedAcceptLog(logging.Filter):
    """Lets one accept-error record through per interval and counts the rest into it."""

    def __init__(self, interval_s: float, clock: Any = time.monotonic) -> None:
        super().__init__()
        self.interval_s = interval_s
        self._clock = clock
        self._last: float | None = None
        self.suppressed = 0

    @staticmethod
    def _is_accept_error(record: logging.LogRecord) -> bool:
        text = str(record.msg)
        if "accept" in text:
            return True
        exc = record.exc_info[1] if record.exc_info else None
        return isinstance(exc, OSError) and exc.errno in (23, 24)  # ENFILE, EMFILE

    def filter(self, record: logging.LogRecord) -> bool:
        if not self._is_accept_error(record):
            return True
        now = self._clock()
        if self._last is not None and now - self._last < self.interval_s:
            self.suppressed += 1
            return False
        self._last = now
        if self.suppressed:
            record.msg = f"{record.msg} ({self.suppressed} similar messages suppressed)"
            self.suppressed = 0
        record.exc_info = None  # one line, not a traceback per refused socket
        record.exc_text = None
        return True


def install_accept_log_filter(limits: ServerLimits) -> RateLimitedAcceptLog:
    flt = RateLimitedAcceptLog(limits.accept_log_interval_s)
    logging.getLogger("asyncio").addFilter(flt)
    return flt


class GuardedH11Protocol(H11Protocol):
    """uvicorn's h11 protocol with a header deadline and a connection cap that evicts.

    ``_open`` holds this server's connections oldest first (a dict keeps insertion
    order), so the cap costs O(1) per connection even during a flood.
    """

    limits: ClassVar[ServerLimits] = ServerLimits()
    _open: ClassVar[dict[GuardedH11Protocol, None]] = {}
    _streams: ClassVar[set[asyncio.Protocol]] = set()  # live upgraded connections

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._header_timer: asyncio.TimerHandle | None = None
        self._upgraded = False
        self._arm_header_timer()
        self._open[self] = None
        if len(self._open) > self.limits.max_connections:
            self._evict()

    def _serving(self) -> bool:
        cycle = self.cycle
        return self._upgraded or (cycle is not None and not cycle.response_complete)

    def _evict(self) -> None:
        victim = self
        for connection in self._open:  # oldest first; usually the first one will do
            if connection is not self and not connection._serving():
                victim = connection
                break
        victim._close("too many connections")

    def _arm_header_timer(self) -> None:
        if self._header_timer is None:
            self._header_timer = self.loop.call_later(
                self.limits.header_timeout_s, self._close, "request headers too slow"
            )

    def _cancel_header_timer(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def _close(self, why: str) -> None:
        self._cancel_header_timer()
        self._open.pop(self, None)
        if not self.transport.is_closing():
            log.debug("closing a connection from %s: %s", self.client, why)
            self.transport.close()

    def data_received(self, data: bytes) -> None:
        if not self._serving():
            self._arm_header_timer()  # bytes of a next request: its headers are on the clock
        super().data_received(data)

    def handle_events(self) -> None:
        before = self.cycle
        super().handle_events()
        if self.cycle is not before and self.cycle is not None:
            self._cancel_header_timer()  # a request's headers are complete

    def handle_websocket_upgrade(self, event: Any) -> None:
        # The stream lives on in uvicorn's WebSocket protocol, which takes over the
        # transport (this object never sees connection_lost): it leaves the count here.
        self._cancel_header_timer()
        self._upgraded = True
        self._open.pop(self, None)
        if len(self._streams) >= self.limits.max_streams:
            self._refuse_stream()
            return
        super().handle_websocket_upgrade(event)

    def _refuse_stream(self) -> None:
        """503 from here, before the app runs: a refusal must cost next to nothing."""
        body = (
            b'{"detail":"too many stream connections (%d); close a dashboard tab"}'
            % self.limits.max_streams
        )
        head = (
            b"HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\n"
            b"connection: close\r\nretry-after: 5\r\ncontent-length: %d\r\n\r\n" % len(body)
        )
        self.transport.write(head + body)
        self._close("too many streams")

    def connection_lost(self, exc: Exception | None) -> None:
        self._cancel_header_timer()
        self._open.pop(self, None)
        super().connection_lost(exc)


class GuardedWebSocketProtocol(WebSocketsSansIOProtocol):
    """uvicorn's WebSocket protocol, counted in ``_streams`` and dropping a client that stalls."""

    limits: ClassVar[ServerLimits] = ServerLimits()
    _streams: ClassVar[set[asyncio.Protocol]] = set()

    def connection_made(self, transport: Any) -> None:
        super().connection_made(transport)
        self._streams.add(self)
        sock = transport.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(
                    socket.SOL_SOCKET, socket.SO_SNDBUF, self.limits.stream_socket_buffer_bytes
                )

    def connection_lost(self, exc: Exception | None) -> None:
        self._streams.discard(self)
        super().connection_lost(exc)

    async def send(self, message: Any) -> None:
        if not self.writable.is_set():  # the client's buffer is full: it is not reading
            try:
                await asyncio.wait_for(self.writable.wait(), self.limits.stream_send_timeout_s)
            except TimeoutError:
                log.info("dropping a stream client that stopped reading: %s", self.client)
                self._streams.discard(self)
                self.transport.abort()
                raise ClientDisconnected from None
        await super().send(message)


def guarded_protocol(limits: ServerLimits) -> type[GuardedH11Protocol]:
    """A protocol class bound to ``limits`` (uvicorn instantiates it per connection)."""
    streams: set[asyncio.Protocol] = set()
    return type(
        "GuardedH11Protocol",
        (GuardedH11Protocol,),
        {"limits": limits, "_open": {}, "_streams": streams},
    )


def guarded_ws_protocol(http: type[GuardedH11Protocol]) -> type[GuardedWebSocketProtocol]:
    """The WebSocket protocol sharing ``http``'s limits and stream count."""
    return type(
        "GuardedWebSocketProtocol",
        (GuardedWebSocketProtocol,),
        {"limits": http.limits, "_streams": http._streams},
    )


def uvicorn_options(limits: ServerLimits) -> dict[str, Any]:
    """The ``uvicorn.Config`` keyword arguments that apply ``limits``."""
    http = guarded_protocol(limits)
    return {
        "http": http,
        "ws": guarded_ws_protocol(http),
        "timeout_keep_alive": limits.keep_alive_s,
        "h11_max_incomplete_event_size": limits.max_header_bytes,
        "ws_max_size": limits.ws_max_message_bytes,
        "ws_per_message_deflate": False,
    }
