"""``/api/stream``: one WebSocket per browser tab carrying every telemetry message.

Each text frame is a JSON array of one or more messages, in publish order: a
client that wakes after a control cycle sends that cycle's sensors, arbiter
and motors messages in one frame, which keeps the per-client cost low enough
for twenty tabs not to disturb the control loop (benchmarks/bench_stream.py).

WebSocket rather than server-sent events: one full-duplex connection per tab
(SSE would hold one of the browser's six HTTP/1.1 connections per host open
per tab), and the browser's WebSocket can carry the token in a subprotocol,
whereas ``EventSource`` could only put it in the URL.  Control stays REST.

Each client gets its own bounded hub subscription, so a slow or frozen tab
only ever loses its *own* oldest messages (and is told so by ``skipped``);
the control loop publishes without waiting for anyone.  A client that connects
mid-run first receives ``hello`` (the state snapshot) and the retained last
``robot``, ``link``, ``map``, ``arbiter``, ``competition`` and ``summary``
messages of the current run (``robot`` first: it says which sensors to plot);
the retained map is the full map with every delta since merged into it.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from typing import Any

from starlette.websockets import WebSocket, WebSocketDisconnect

from pathfinder.runtime.map_delta import merge_map
from pathfinder.telemetry.encoding import EncodeCache
from pathfinder.telemetry.hub import Message, TelemetryHub
from pathfinder.web.auth import SUBPROTOCOL
from pathfinder.web.settings import StreamConfig

PROTOCOL_VERSION = 1
RETAINED = ("robot", "link", "map", "arbiter", "competition", "summary")
_RUN_SCOPED = frozenset({"robot", "map", "arbiter", "competition", "summary"})


class Retainer:
    """Keeps the last message of each retained type, so late joiners see the map at once."""

    def __init__(self, hub: TelemetryHub, buffer: int) -> None:
        self._sub = hub.subscribe(buffer, types={"state", *RETAINED})
        self._latest: dict[str, Message] = {}
        self._task: asyncio.Task[None] | None = None

    def start(self) -> None:
        self._task = asyncio.create_task(self._run(), name="stream-retainer")

    async def aclose(self) -> None:
        self._sub.close()
        if self._task is not None:
            await self._task

    async def _run(self) -> None:
        async for message in self._sub:
            kind = message["type"]
            if kind == "state":
                run_id = message.get("run_id")
                for key in _RUN_SCOPED:
                    held = self._latest.get(key)
                    if held is not None and held.get("run_id") != run_id:
                        del self._latest[key]
            elif kind == "map":  # deltas are merged, so a late joiner gets the whole map
                merged = merge_map(self._latest.get("map"), message)
                if merged is None:
                    self._latest.pop("map", None)  # lost a delta: wait for the next full map
                else:
                    self._latest["map"] = merged
            elif kind in RETAINED:
                self._latest[kind] = message

    def messages(self, run_id: object = None) -> list[Message]:
        """The retained messages; run-scoped ones only if they belong to ``run_id``."""
        out = []
        for kind in RETAINED:
            message = self._latest.get(kind)
            if message is None:
                continue
            if kind in _RUN_SCOPED and run_id is not None and message.get("run_id") != run_id:
                continue
            out.append(message)
        return out


class StreamServer:
    def __init__(self, hub: TelemetryHub, config: StreamConfig) -> None:
        self.hub = hub
        self.config = config
        self.cache = EncodeCache(config.encode_cache)
        self.retainer = Retainer(hub, config.client_buffer)
        self.clients = 0

    async def serve(self, websocket: WebSocket, hello: dict[str, Any]) -> None:
        offered = websocket.scope.get("subprotocols") or []
        sub = self.hub.subscribe(self.config.client_buffer)  # before hello: miss nothing
        try:
            await websocket.accept(subprotocol=SUBPROTOCOL if SUBPROTOCOL in offered else None)
            self.clients += 1
            run_id = hello.get("snapshot", {}).get("run_id")
            await self._send_batch(websocket, [hello, *self.retainer.messages(run_id)])
            sender = asyncio.create_task(self._send(websocket, sub))
            try:
                await self._drain_incoming(websocket)
            finally:
                sender.cancel()
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await sender
        except WebSocketDisconnect:
            pass
        finally:
            sub.close()
            self.clients = max(0, self.clients - 1)

    async def _send(self, websocket: WebSocket, sub: Any) -> None:
        while True:
            try:
                async with asyncio.timeout(self.config.heartbeat_s):
                    first = await sub.get()
            except TimeoutError:
                await self._send_batch(websocket, [{"type": "heartbeat", "wall": time.time()}])
                continue
            if self.config.batch_s:
                await asyncio.sleep(self.config.batch_s)  # let the control cycle finish first
            batch = [first]
            while len(batch) < self.config.max_batch:
                message = sub.get_nowait()
                if message is None:
                    break
                batch.append(message)
            await self._send_batch(websocket, batch)

    async def _send_batch(self, websocket: WebSocket, batch: list[Message]) -> None:
        """One frame, a JSON array of messages in order: one send per burst, not per message."""
        await websocket.send_text("[" + ",".join(self.cache.encode(m) for m in batch) + "]")

    @staticmethod
    async def _drain_incoming(websocket: WebSocket) -> None:
        """The stream is one-way; reading only notices the client going away."""
        while True:
            event = await websocket.receive()
            if event["type"] == "websocket.disconnect":
                return
