"""The event loop headless runs use: uvloop where installed (a dependency except on Windows).

A headless run is a few hundred thousand hand-overs between actors; uvloop
makes each loop turn cheaper (``benchmarks/bench_runtime.py`` measures both
side by side).  The run's results do not depend on the loop: lockstep time
comes from the simulator, and the actors wake in the same order on either.
``PATHFINDER_EVENT_LOOP=asyncio`` keeps the standard loop.
"""

from __future__ import annotations

import asyncio
import importlib.util
import os

from pathfinder.errors import UsageError

ENV_VAR = "PATHFINDER_EVENT_LOOP"


def use_fast_loop() -> str:
    """Make ``asyncio.run`` use uvloop when it is installed and not refused; the loop's name."""
    wanted = os.environ.get(ENV_VAR, "auto").strip().lower()
    if wanted not in ("auto", "uvloop", "asyncio"):
        raise UsageError(f"{ENV_VAR} must be auto, uvloop or asyncio, not {wanted!r}")
    if wanted == "asyncio" or importlib.util.find_spec("uvloop") is None:
        if wanted == "uvloop":
            raise UsageError(f"{ENV_VAR}=uvloop but uvloop is not installed (pip install uvloop)")
        asyncio.set_event_loop_policy(None)  # the standard loop, whatever was set before
        return "asyncio"
    import uvloop

    asyncio.set_event_loop_policy(uvloop.EventLoopPolicy())
    return "uvloop"
