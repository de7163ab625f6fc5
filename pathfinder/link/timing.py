"""Timeouts and back-off measured on an injected ``Clock``, not on wall time.

``asyncio.wait_for`` always counts wall seconds; the link's deadlines (HELLO
timeout, command resend, link loss, reconnect delay) must follow the clock the
caller injected so that a test with a ``ManualClock`` decides when they expire.
"""

from __future__ import annotations

import asyncio
import random
from collections.abc import Awaitable

from pathfinder.clock import Clock
from pathfinder.link.config import LinkConfig

_MAX_EXPONENT = 64  # far past any cap; keeps factor**n finite after days of retries


async def first_or_timeout(clock: Clock, seconds: float, *waitables: Awaitable[object]) -> bool:
    """Wait until one waitable finishes (True) or ``seconds`` pass on ``clock`` (False).

    Futures passed in are never cancelled (they belong to the caller); the
    helper tasks it makes for coroutines and the sleep are.
    """
    owned: list[asyncio.Future[object]] = []
    watched: list[asyncio.Future[object]] = []
    for w in waitables:
        if asyncio.isfuture(w):
            watched.append(w)
        else:
            fut = asyncio.ensure_future(w)
            owned.append(fut)
            watched.append(fut)
    sleeper = asyncio.ensure_future(clock.sleep(seconds))
    owned.append(sleeper)
    try:
        if any(w.done() for w in watched):
            return True
        await asyncio.wait([*watched, sleeper], return_when=asyncio.FIRST_COMPLETED)
        return any(w.done() for w in watched)
    finally:
        for fut in owned:
            fut.cancel()
        await asyncio.gather(*owned, return_exceptions=True)


class Backoff:
    """Exponential reconnect delays ``initial · factor^n`` capped at ``max``, with jitter.

    The jitter keeps several runtimes (or a runtime and a flapping USB hub) from
    retrying in lockstep; its random source is injectable for tests.
    """

    def __init__(self, config: LinkConfig, rng: random.Random) -> None:
        self._config = config
        self._rng = rng
        self.attempt = 0

    def reset(self) -> None:
        self.attempt = 0

    def next_delay(self) -> float:
        c = self._config
        growth = c.backoff_factor ** min(self.attempt, _MAX_EXPONENT)
        base = min(c.backoff_max_s, c.backoff_initial_s * growth)
        self.attempt += 1
        scale = 1.0 + c.backoff_jitter * (2.0 * self._rng.random() - 1.0)
        return min(c.backoff_max_s, max(c.backoff_initial_s, base * scale))
