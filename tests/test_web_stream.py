"""The live stream: what a tab receives, and what a slow tab is told it missed."""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.encoding import EncodeCache, encode
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.web.app import create_app
from pathfinder.web.auth import SUBPROTOCOL
from pathfinder.web.settings import StreamConfig, WebConfig
from pathfinder.web.stream import StreamServer


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    source = SimSource(load_builtin("5x5-small"), seed=2, mode="realtime", speed=20.0)
    config = WebConfig(stream=StreamConfig(heartbeat_s=0.05))
    app = create_app(Controller(source), runs_dir=tmp_path, config=config)
    with TestClient(app) as c:
        yield c


def frame(ws: Any) -> list[dict[str, Any]]:
    """One WebSocket frame: a JSON array of messages."""
    batch = json.loads(ws.receive_text())
    assert isinstance(batch, list) and batch, "a frame is a non-empty JSON array"
    return batch


def receive_until(ws: Any, wanted: set[str], limit: int = 2000) -> dict[str, dict[str, Any]]:
    seen: dict[str, dict[str, Any]] = {}
    for _ in range(limit):
        for message in frame(ws):
            seen.setdefault(message["type"], message)
        if wanted <= set(seen):
            return seen
    raise AssertionError(f"never saw {wanted - set(seen)} (saw {sorted(seen)})")


def test_stream_carries_every_telemetry_type(client: TestClient) -> None:
    with client.websocket_connect("/api/stream", subprotocols=[SUBPROTOCOL]) as ws:
        assert ws.accepted_subprotocol == SUBPROTOCOL
        hello = frame(ws)[0]
        assert hello["type"] == "hello" and hello["snapshot"]["state"] == "idle"
        assert hello["truth_available"] is True and hello["cell_m"] == pytest.approx(0.45)
        client.post("/api/run/start")
        seen = receive_until(ws, {"state", "link", "map", "sensors", "arbiter", "motors"})
    assert seen["state"]["state"] == "running"
    sensors = seen["sensors"]
    assert {"ir_left", "ir_front", "ir_right", "ground", "x_mm"} <= set(sensors["raw"])
    assert {"ir_cm", "ground", "odometry"} <= set(sensors["filtered"])
    assert len(seen["motors"]["target"]) == 2 and len(seen["motors"]["command"]) == 2
    assert seen["arbiter"]["active"] in seen["arbiter"]["list"]


def test_late_joiner_gets_the_current_map_at_once(client: TestClient) -> None:
    client.post("/api/run/start")
    with client.websocket_connect("/api/stream") as ws:  # let the run publish its first map
        receive_until(ws, {"map", "arbiter"})
    with client.websocket_connect("/api/stream") as ws:
        first = [m["type"] for m in frame(ws)]  # hello and the retained messages, one frame
    assert first[0] == "hello" and "map" in first[1:] and "link" in first[1:]


def test_reset_forgets_the_old_runs_map(client: TestClient) -> None:
    client.post("/api/run/start")
    with client.websocket_connect("/api/stream") as ws:
        receive_until(ws, {"map"})
        client.post("/api/run/stop")
        client.post("/api/run/reset")
    with client.websocket_connect("/api/stream") as ws:
        hello, *retained = frame(ws)
    assert hello["snapshot"]["run_id"] == 2
    assert [m["type"] for m in retained] == ["link"]  # the old run's map is not replayed


def test_idle_stream_sends_heartbeats(client: TestClient) -> None:
    with client.websocket_connect("/api/stream") as ws:
        assert frame(ws)[0]["type"] == "hello"
        assert frame(ws) == [{"type": "heartbeat", "wall": pytest.approx(time.time(), abs=5)}]


class FrozenSocket:
    """A client that stops reading after a few messages until released."""

    def __init__(self, read_before_freezing: int) -> None:
        self.scope: dict[str, Any] = {"subprotocols": []}
        self.sent: list[dict[str, Any]] = []
        self.budget = read_before_freezing
        self.thawed = asyncio.Event()
        self.frozen = asyncio.Event()
        self.closed = asyncio.Event()
        self.greeted = asyncio.Event()

    async def accept(self, subprotocol: str | None = None) -> None:
        return None

    async def send_text(self, text: str) -> None:
        if self.budget == 0:
            await self.thawed.wait()
        self.budget -= 1
        self.sent.extend(json.loads(text))
        self.greeted.set()
        if self.budget == 0:
            self.frozen.set()  # from now on this client reads nothing

    async def receive(self) -> dict[str, Any]:
        await self.closed.wait()
        return {"type": "websocket.disconnect"}


async def test_a_frozen_client_loses_its_oldest_messages_and_is_told() -> None:
    hub = TelemetryHub()
    server = StreamServer(hub, StreamConfig(client_buffer=10, heartbeat_s=60))
    socket = FrozenSocket(read_before_freezing=2)
    listeners = hub.subscriber_count
    task = asyncio.create_task(server.serve(socket, {"type": "hello"}))  # type: ignore[arg-type]
    await socket.greeted.wait()  # subscribed: from here on nothing published is unaccounted for
    hub.publish({"type": "sensors", "n": 0})
    await socket.frozen.wait()
    for n in range(1, 101):  # the control loop goes on; publish never waits for the client
        hub.publish({"type": "sensors", "n": n})
    socket.budget = 1000
    socket.thawed.set()
    while not socket.sent or socket.sent[-1].get("n") != 100:
        await asyncio.sleep(0)
    socket.closed.set()
    await task
    kinds = [m["type"] for m in socket.sent]
    assert kinds[:2] == ["hello", "sensors"]
    skipped = [m for m in socket.sent if m["type"] == "skipped"]
    assert skipped == [{"type": "skipped", "count": 90}]
    numbers = [m["n"] for m in socket.sent if m["type"] == "sensors"]
    assert numbers == [0, *range(91, 101)]  # the newest ten survive, in order
    assert hub.subscriber_count == listeners  # the subscription went with the client


def test_encoding_turns_non_finite_numbers_into_null() -> None:
    message = {"type": "sensors", "v": [1.5, math.nan], "w": {"x": math.inf}}
    assert json.loads(encode(message)) == {"type": "sensors", "v": [1.5, None], "w": {"x": None}}


def test_one_encoding_per_message_however_many_clients() -> None:
    cache = EncodeCache(4)
    message = {"type": "motors", "target": [1, 2]}
    assert cache.encode(message) is cache.encode(message)
    assert cache.hits == 1
    for n in range(10):
        cache.encode({"type": "x", "n": n})
    assert cache.encode(message) == encode(message)  # evicted, encoded again, same text
