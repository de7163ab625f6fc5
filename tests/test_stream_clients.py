"""Issue 26, Major 1: stream clients are bounded (a real uvicorn serving the dashboard app).

2,000 WebSocket handshakes from loopback that never read used to leave the e-stop
answering after up to 41 s and the control loop at half its rate: upgraded
connections left the connection cap and nothing else bounded them.  Now there is a
stream cap (an upgrade beyond it is 503 before the app runs), a client that stops
reading is dropped once its socket accepts nothing for ``stream_send_timeout_s``,
and a client's own messages are small and uncompressed.  Waits poll the server with
a deadline; none stands in for a result."""

from __future__ import annotations

import base64
import json
import os
import socket
import threading
import time
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import uvicorn
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app
from pathfinder.web.server_limits import ServerLimits, uvicorn_options

DEADLINE_S = 15.0
LIMITS = ServerLimits(max_streams=4, stream_send_timeout_s=0.5)


def until(predicate: Callable[[], bool]) -> None:
    deadline = time.monotonic() + DEADLINE_S
    while not predicate():
        assert time.monotonic() < deadline, "the server did not act in time"
        time.sleep(0.02)


@pytest.fixture
def port(tmp_path: Path) -> Iterator[int]:
    controller = Controller(
        SimSource(load_builtin("16x16-loops"), seed=1, mode="realtime", speed=4.0)
    )
    app = create_app(controller, runs_dir=tmp_path / "runs", stamp="T")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    config = uvicorn.Config(
        app, host="127.0.0.1", port=free, log_level="warning", **uvicorn_options(LIMITS)
    )
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    until(lambda: server.started)
    try:
        yield free
    finally:
        server.should_exit = True
        thread.join(DEADLINE_S)


def post(port: int, path: str) -> int:
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", method="POST")
    with urllib.request.urlopen(req, timeout=DEADLINE_S) as response:
        return int(response.status)


def handshake(port: int, *, rcvbuf: int | None = None, extra: str = "") -> socket.socket:
    """A WebSocket upgrade whose answer is left unread (as the attack did)."""
    sock = socket.socket()
    if rcvbuf is not None:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    sock.connect(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall(
        (
            f"GET /api/stream HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
            f"Sec-WebSocket-Protocol: pathfinder.v1\r\n{extra}\r\n"
        ).encode()
    )
    return sock


def stream_clients(port: int) -> int:
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/state", timeout=5) as r:
        return int(json.loads(r.read())["stream_clients"])


def status_of(sock: socket.socket) -> bytes:
    sock.settimeout(DEADLINE_S)
    return sock.recv(12)


def gone(sock: socket.socket) -> bool:
    """Whether the server closed or reset the connection (reading what is buffered)."""
    sock.setblocking(False)
    try:
        while True:
            chunk = sock.recv(1 << 20)
            if not chunk:
                return True
    except BlockingIOError:
        return False
    except OSError:
        return True


def test_upgrades_beyond_the_stream_cap_are_503_and_the_estop_answers(port: int) -> None:
    assert post(port, "/api/run/start") == 200
    socks = [handshake(port) for _ in range(60)]
    answers = [status_of(s) for s in socks]
    assert answers.count(b"HTTP/1.1 101") == LIMITS.max_streams
    assert answers.count(b"HTTP/1.1 503") == 60 - LIMITS.max_streams
    assert post(port, "/api/estop") == 200
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/state", timeout=5) as r:
        state = json.loads(r.read())
    assert state["state"] == "estopped" and state["stream_clients"] <= LIMITS.max_streams
    for s in socks:
        s.close()


def test_a_client_that_never_reads_is_dropped_and_frees_its_place(port: int) -> None:
    assert post(port, "/api/run/start") == 200
    stalled = [handshake(port, rcvbuf=4096) for _ in range(LIMITS.max_streams)]
    assert all(status_of(s) == b"HTTP/1.1 101" for s in stalled)
    refused = handshake(port)
    assert status_of(refused) == b"HTTP/1.1 503"
    refused.close()
    # They read nothing more: once their buffers are full they are cut off...
    until(lambda: stream_clients(port) == 0)
    # (the count drops when the server lets a stream go; its close reaches the socket after)
    until(lambda: all(gone(s) for s in stalled))
    # ...and a dashboard that reads gets a place again.
    with connect(f"ws://127.0.0.1:{port}/api/stream", subprotocols=["pathfinder.v1"]) as ws:  # type: ignore[list-item]
        assert json.loads(ws.recv(timeout=DEADLINE_S))[0]["type"] == "hello"
    post(port, "/api/estop")
    for s in stalled:
        s.close()


def test_a_big_client_message_closes_that_stream_and_nothing_is_compressed(port: int) -> None:
    probe = handshake(port, extra="Sec-WebSocket-Extensions: permessage-deflate\r\n")
    probe.settimeout(DEADLINE_S)
    head = probe.recv(4096)
    assert head.startswith(b"HTTP/1.1 101") and b"permessage-deflate" not in head.lower()
    probe.close()
    with connect(
        f"ws://127.0.0.1:{port}/api/stream",
        subprotocols=["pathfinder.v1"],  # type: ignore[list-item]
        compression=None,
    ) as ws:
        ws.recv(timeout=DEADLINE_S)  # hello
        ws.send("x" * 60_000)
        with pytest.raises(ConnectionClosed) as closed:
            while True:
                ws.recv(timeout=DEADLINE_S)
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009
