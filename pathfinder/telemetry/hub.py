"""The telemetry hub: any number of listeners, none of which can slow the control loop.

``publish`` never awaits and never blocks: each subscriber has its own bounded
queue, and when a slow subscriber's queue is full the *oldest* message is
dropped.  The subscriber is told how many it missed by a ``skipped`` message
placed before the next one it receives, so a dashboard can say it fell behind.
"""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import AsyncIterator
from typing import Any

from pathfinder.telemetry.messages import SkippedMessage

Message = dict[str, Any]


class Subscription:
    """One listener's bounded mailbox; use as an async iterator or call ``get``."""

    def __init__(self, hub: TelemetryHub, maxsize: int, types: frozenset[str] | None) -> None:
        self._hub = hub
        self._queue: deque[Message] = deque()
        self._maxsize = maxsize
        self._types = types
        self._ready = asyncio.Event()
        self._closed = False
        self.dropped = 0
        self.received = 0
        self._unreported = 0

    def offer(self, message: Message) -> None:
        if self._closed or (self._types is not None and message.get("type") not in self._types):
            return
        if len(self._queue) >= self._maxsize:
            self._queue.popleft()
            self.dropped += 1
            self._unreported += 1
        self._queue.append(message)
        self._ready.set()

    def get_nowait(self) -> Message | None:
        if self._unreported:
            count, self._unreported = self._unreported, 0
            skipped: SkippedMessage = {"type": "skipped", "count": count}
            return skipped  # type: ignore[return-value]
        if not self._queue:
            self._ready.clear()
            return None
        self.received += 1
        return self._queue.popleft()

    async def get(self) -> Message:
        while True:
            message = self.get_nowait()
            if message is not None:
                return message
            if self._closed:
                raise StopAsyncIteration
            await self._ready.wait()

    def pending(self) -> int:
        return len(self._queue)

    def close(self) -> None:
        self._closed = True
        self._ready.set()
        self._hub._remove(self)

    def __aiter__(self) -> AsyncIterator[Message]:
        return self

    async def __anext__(self) -> Message:
        return await self.get()

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class TelemetryHub:
    """Fan-out of telemetry messages (plain JSON-able dicts with a ``type`` key)."""

    def __init__(self) -> None:
        self._subscribers: list[Subscription] = []
        self.published = 0

    def publish(self, message: Message) -> None:
        self.published += 1
        for sub in self._subscribers:
            sub.offer(message)

    def subscribe(self, maxsize: int = 256, types: set[str] | None = None) -> Subscription:
        """A new subscription; ``types`` limits it to some message types."""
        sub = Subscription(self, maxsize, frozenset(types) if types is not None else None)
        self._subscribers.append(sub)
        return sub

    @property
    def subscriber_count(self) -> int:
        return len(self._subscribers)

    def _remove(self, sub: Subscription) -> None:
        if sub in self._subscribers:
            self._subscribers.remove(sub)
