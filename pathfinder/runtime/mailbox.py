"""Bounded single-consumer queues between actors that never block the sender.

A control loop must act on the newest reading, so when a mailbox is full the
*oldest* item is dropped and counted rather than the sender waiting.  Each
mailbox has exactly one reader (its actor), which keeps the hand-over to one
future per wake-up — cheaper than ``asyncio.Queue`` on the hot path.
"""

from __future__ import annotations

import asyncio
from collections import deque
from typing import Generic, TypeVar

T = TypeVar("T")


class Mailbox(Generic[T]):
    def __init__(self, maxsize: int, name: str) -> None:
        if maxsize < 1:
            raise ValueError("a mailbox holds at least one item")
        self.name = name
        self.maxsize = maxsize
        self._items: deque[T] = deque()
        self._waiter: asyncio.Future[None] | None = None
        self.dropped = 0

    def put(self, item: T) -> None:
        items = self._items
        if len(items) >= self.maxsize:
            items.popleft()
            self.dropped += 1
        items.append(item)
        waiter = self._waiter
        if waiter is not None:
            self._waiter = None
            if not waiter.done():
                waiter.set_result(None)

    async def get(self) -> T:
        items = self._items
        if items:  # the hot path: no future, no suspension
            return items.popleft()
        while not items:
            if self._waiter is not None:
                raise RuntimeError(f"mailbox {self.name!r} has a second reader")
            waiter = self._waiter = asyncio.get_running_loop().create_future()
            try:
                await waiter
            finally:
                self._waiter = None
        return items.popleft()

    def drain(self) -> list[T]:
        items = self._items
        if not items:  # most cycles: nothing to hand over
            return []
        out = list(items)
        items.clear()
        return out

    def __len__(self) -> int:
        return len(self._items)
