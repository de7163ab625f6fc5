"""Issue 11, Major 3: connection limits of ``pathfinder serve`` (a real uvicorn on loopback).

Waiting here is for the server to act on sockets (polled with a deadline), never a sleep
standing in for a result."""

from __future__ import annotations

import logging
import resource
import socket
import threading
import time
from collections.abc import Iterator

import pytest
import uvicorn

from pathfinder.web.server_limits import (
    RateLimitedAcceptLog,
    ServerLimits,
    raise_open_file_limit,
    uvicorn_options,
)

DEADLINE_S = 10.0


async def hello_app(scope, receive, send):  # type: ignore[no-untyped-def]
    if scope["type"] != "http":
        return
    await send({"type": "http.response.start", "status": 200, "headers": []})
    await send({"type": "http.response.body", "body": b"ok"})


OPEN: dict[int, dict[object, None]] = {}  # port -> that server's open-connection registry


def serve(limits: ServerLimits) -> Iterator[int]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    options = uvicorn_options(limits)
    OPEN[port] = options["http"]._open
    config = uvicorn.Config(
        hello_app, host="127.0.0.1", port=port, log_level="warning", lifespan="off", **options
    )
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    until(lambda: server.started)
    try:
        yield port
    finally:
        server.should_exit = True
        thread.join(DEADLINE_S)


def until(predicate) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + DEADLINE_S
    while not predicate():
        assert time.monotonic() < deadline, "the server did not act in time"
        time.sleep(0.01)


def closed_by_server(sock: socket.socket) -> bool:
    sock.setblocking(False)
    try:
        return sock.recv(1) == b""
    except BlockingIOError:
        return False
    except OSError:
        return True


def half_open(port: int, count: int) -> list[socket.socket]:
    socks = []
    for _ in range(count):
        s = socket.create_connection(("127.0.0.1", port))
        s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\n")  # the headers never end
        socks.append(s)
    return socks


def get(port: int) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=DEADLINE_S) as s:
        s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        return s.recv(1000)


@pytest.fixture
def capped() -> Iterator[int]:
    yield from serve(ServerLimits(max_connections=20, header_timeout_s=60))


def test_beyond_the_cap_the_oldest_half_open_connections_are_closed(capped: int) -> None:
    socks = half_open(capped, 50)
    until(lambda: sum(closed_by_server(s) for s in socks) >= 30)
    assert not any(closed_by_server(s) for s in socks[-20:])  # the newest are kept
    assert get(capped).startswith(b"HTTP/1.1 200")  # a fresh request is still served
    for s in socks:
        s.close()


@pytest.fixture
def impatient() -> Iterator[int]:
    yield from serve(ServerLimits(header_timeout_s=0.2))


def test_a_finished_request_leaves_the_count(capped: int) -> None:
    for _ in range(60):  # three times the cap, one after the other
        assert get(capped).startswith(b"HTTP/1.1 200")
    until(lambda: not OPEN[capped])  # each closed connection left the registry
    socks = half_open(capped, 19)
    assert get(capped).startswith(b"HTTP/1.1 200")  # 19 + 1 fit: nothing stale is counted
    assert not any(closed_by_server(s) for s in socks)
    for s in socks:
        s.close()


def test_headers_that_never_complete_are_dropped(impatient: int) -> None:
    [sock] = half_open(impatient, 1)
    until(lambda: closed_by_server(sock))
    assert get(impatient).startswith(b"HTTP/1.1 200")  # a complete request is not affected
    sock.close()


def test_the_open_file_limit_is_raised_to_the_hard_limit() -> None:
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard != resource.RLIM_INFINITY and hard <= 256:
        pytest.skip("the hard limit leaves nothing to raise")
    try:
        resource.setrlimit(resource.RLIMIT_NOFILE, (256, hard))
        new_soft, new_hard = raise_open_file_limit()
        assert new_hard == hard and new_soft > 256
        assert hard == resource.RLIM_INFINITY or new_soft == hard
    finally:
        resource.setrlimit(resource.RLIMIT_NOFILE, (soft, hard))


def test_accept_errors_are_logged_once_per_interval() -> None:
    now = [0.0]
    flt = RateLimitedAcceptLog(10.0, clock=lambda: now[0])

    def record(msg: str, exc: BaseException | None = None) -> logging.LogRecord:
        info = (type(exc), exc, None) if exc else None
        return logging.LogRecord("asyncio", logging.ERROR, "", 0, msg, (), info)

    emfile = OSError(24, "Too many open files")
    passed = [
        flt.filter(record("socket.accept() out of system resource", emfile)) for _ in range(500)
    ]
    assert passed.count(True) == 1
    assert flt.filter(record("something else")) is True  # other errors are untouched
    now[0] = 10.5
    again = record("socket.accept() out of system resource", emfile)
    assert flt.filter(again) is True
    assert "(499 similar messages suppressed)" in again.getMessage() and again.exc_info is None


def test_serve_configures_uvicorn_with_the_limits() -> None:
    options = uvicorn_options(ServerLimits())
    config = uvicorn.Config(hello_app, **options)
    assert config.timeout_keep_alive == ServerLimits().keep_alive_s
    assert config.h11_max_incomplete_event_size == ServerLimits().max_header_bytes
    assert config.limit_concurrency is None  # 503s would refuse the e-stop as well
