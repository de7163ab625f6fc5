"""``map`` messages that carry what changed, and the merge that turns them back into a map.

A full 64 x 64 map is about 400 kB of JSON; sent on every change it streamed
megabytes a second to each tab and recorded about 10 MB a second.  The mapper
therefore sends a *full* map first, then *deltas* (only the cells whose state
or sides changed since its previous message, the newly visited cells, and the
small fields whole), and a full map again every ``map_full_every_s`` of robot
time so a reader that lost a message (a skipped stream batch, a recording
opened mid-way) is whole again soon.  Each delta names the ``base`` version it
applies to; a reader whose map is not at that version waits for the next full
one (or, in the browser, fetches ``/api/map``).

Message fields: ``full`` (bool), ``version``, ``base`` (deltas only), ``map``
(``frame``, ``origin``, ``width``, ``height``, ``start``, ``targets`` always;
``cells``: every cell, or the changed ones), ``visited`` (every visited cell, or
the new ones), ``path`` and ``phase`` (always whole).

Cells are in the map's frame.  A full message lists the agent's whole grid,
``width`` x ``height`` cells from ``origin`` (its south-west cell) row by row:
(0, 0) in the arena frame; in the start frame the grid is the (2W-1) x (2H-1)
cells around the start, so ``origin`` is (1-W, 1-H) and stays put while the
known extent grows, and a delta's cells always have a place in it.
"""

from __future__ import annotations

from pathfinder.agent.step import Agent
from pathfinder.telemetry.map_merge import merge_map  # the readers' half, beside the messages
from pathfinder.telemetry.messages import MapMessage
from pathfinder.types import Cell

__all__ = ["MapDeltas", "merge_map"]


def _path(agent: Agent) -> list[list[int]]:
    ctx = agent.ctx
    report = agent.map.report
    ahead, _purpose = ctx.shown_path()
    return [list(report(ctx.cell)), *[list(report(c)) for c in ahead]] if ahead else []


class MapDeltas:
    """Makes the mapper's messages for one run: full first, then deltas, full periodically."""

    def __init__(self, agent: Agent, run_id: int, full_every_s: float) -> None:
        self.agent = agent
        self.run_id = run_id
        self.full_every_s = full_every_s
        self._last_full_t: float | None = None
        self._version: int | None = None
        self._visited_sent: set[Cell] = set()
        self._trail_seen = 0

    def invalidate(self) -> None:
        """The next message is full (nobody heard the last ones)."""
        self._last_full_t = None

    def message(self, t: float) -> MapMessage:
        agent = self.agent
        gmap = agent.map
        full = self._last_full_t is None or t - self._last_full_t >= self.full_every_s
        changed, gmap.changed = gmap.changed, set()
        trail = agent.trail
        new_visited = []
        for cell in trail[self._trail_seen :]:
            if cell not in self._visited_sent:
                self._visited_sent.add(cell)
                new_visited.append(cell)
        self._trail_seen = len(trail)
        report = gmap.report
        if full:
            self._last_full_t = t
            cells = [gmap.cell_json(c) for c in gmap.grid_cells()]
            visited = [list(report(c)) for c in dict.fromkeys(trail)]
        else:
            cells = [gmap.cell_json(c) for c in sorted(changed, key=lambda c: (c[1], c[0]))]
            visited = [list(report(c)) for c in new_visited]
        message: MapMessage = {
            "type": "map",
            "run_id": self.run_id,
            "t": t,
            "version": gmap.version,
            "full": full,
            "map": {
                "frame": gmap.frame,
                "origin": list(report((0, 0))),
                "width": gmap.width,
                "height": gmap.height,
                "start": list(report(gmap.start)),
                "targets": [list(report(c)) for c in sorted(gmap.targets)],
                "cells": cells,
            },
            "path": _path(agent),
            "visited": visited,
            "phase": agent.ctx.phase.value,
        }
        if not full:
            message["base"] = self._version
        self._version = gmap.version
        return message
