"""Bounded queues between actors that never block the sender.

A control loop must act on the newest reading, so when a mailbox is full the
*oldest* item is dropped and counted rather than the sender waiting.
"""

from __future__ import annotations

import asyncio
from typing import Generic, TypeVar

T = TypeVar("T")


class Mailbox(Generic[T]):
    def __init__(self, maxsize: int, name: str) -> None:
        if maxsize < 1:
            raise ValueError("a mailbox holds at least one item")
        self.name = name
        self._queue: asyncio.Queue[T] = asyncio.Queue(maxsize)
        self.dropped = 0

    def put(self, item: T) -> None:
        if self._queue.full():
            self._queue.get_nowait()
            self.dropped += 1
        self._queue.put_nowait(item)

    async def get(self) -> T:
        return await self._queue.get()

    def drain(self) -> list[T]:
        items = []
        while not self._queue.empty():
            items.append(self._queue.get_nowait())
        return items

    def __len__(self) -> int:
        return self._queue.qsize()
