"""Injectable clocks, so that time-dependent code runs in tests without wall time.

Everything in the runtime asks a ``Clock`` for the time and for sleeps.  A run
against the lockstep simulator uses a ``ManualClock`` that the simulator moves
forward exactly one robot cycle at a time; a live run uses ``MonotonicClock``.
"""

from __future__ import annotations

import asyncio
import heapq
import itertools
import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float:
        """Seconds on this clock's own monotonic time line."""
        ...

    async def sleep(self, seconds: float) -> None:
        """Suspend until ``now()`` has advanced by ``seconds``."""
        ...


class MonotonicClock:
    """Wall time, for real robots and the real-time simulator."""

    def now(self) -> float:
        return time.monotonic()

    async def sleep(self, seconds: float) -> None:
        await asyncio.sleep(max(0.0, seconds))


class ManualClock:
    """A clock that only moves when told to; sleepers wake as it passes their deadline."""

    def __init__(self, start: float = 0.0) -> None:
        self._now = start
        self._sleepers: list[tuple[float, int, asyncio.Future[None]]] = []
        self._order = itertools.count()

    def now(self) -> float:
        return self._now

    async def sleep(self, seconds: float) -> None:
        if seconds <= 0:
            await asyncio.sleep(0)
            return
        future: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        heapq.heappush(self._sleepers, (self._now + seconds, next(self._order), future))
        await future

    def advance(self, seconds: float) -> None:
        """Move time forward and wake every sleeper whose deadline has passed."""
        self.set(self._now + seconds)

    def set(self, now: float) -> None:
        if now < self._now:
            raise ValueError("a clock never runs backwards")
        self._now = now
        while self._sleepers and self._sleepers[0][0] <= now + 1e-12:
            _, _, future = heapq.heappop(self._sleepers)
            if not future.done():
                future.set_result(None)

    def next_deadline(self) -> float | None:
        return self._sleepers[0][0] if self._sleepers else None
