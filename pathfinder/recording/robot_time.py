"""Records in robot time: what both exports (MCAP, Rerun) put on a viewer's timeline.

A run's robot time starts at its first control cycle (a real robot's clock
counts from its boot, the simulator's from 0), so every record is given its
robot time since then: its own ``t`` when it has one, else the time of the
record before it (``state``, ``link``, ``robot`` carry none), never earlier
than the record before.  Records before the first control cycle (the header,
the link's handshake, the mapper's first map) are held until it comes, then
given 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

from pathfinder.recording.reader import Record

PER_CYCLE = frozenset({"sensors", "arbiter", "motors"})


def robot_t(msg: dict[str, Any]) -> float | None:
    """A message's own robot time, if it has a finite one."""
    t = msg.get("t")
    if isinstance(t, int | float) and not isinstance(t, bool) and t == t:
        return float(t)
    return None


def robot_timed(records: Iterable[Record]) -> Iterator[tuple[float, Record]]:
    """``(robot seconds since the first control cycle, record)`` in file order."""
    origin: float | None = None
    now = 0.0
    held: list[Record] = []
    for record in records:
        t = robot_t(record.msg)
        if origin is None:
            if record.msg.get("type") not in PER_CYCLE or t is None:
                held.append(record)
                continue
            origin = t
            for early in held:
                yield 0.0, early
            held.clear()
        if t is not None:
            now = max(now, t - origin)
        yield now, record
    for early in held:  # no control cycle at all: everything at 0
        yield 0.0, early
