"""The merge that turns ``map`` messages (a full map, then deltas) back into a whole map.

It belongs to whoever *reads* map messages — the stream's retainer, the
recording's replay index and exports, the browser's copy in
``static/js/mapdelta.js`` — while ``runtime/map_delta.py`` makes them.
"""

from __future__ import annotations

from typing import Any


def merge_map(held: dict[str, Any] | None, message: dict[str, Any]) -> dict[str, Any] | None:
    """``held`` (a full map message) updated by ``message``; None when it cannot be.

    A full message replaces what is held; a delta applies only on top of its
    ``base`` version of the same run, else the result is None (wait for a full).
    """
    if message.get("full", True):
        return message
    if (
        held is None
        or held.get("run_id") != message.get("run_id")
        or held.get("version") != message.get("base")
    ):
        return None
    merged = dict(held)
    merged_map = dict(held["map"])
    width, height = merged_map["width"], merged_map["height"]
    ox, oy = merged_map.get("origin", (0, 0))
    cells = list(merged_map["cells"])  # a full map lists cells row by row, south to north
    if len(cells) != width * height:
        return None
    for cell in message["map"]["cells"]:
        x, y = cell["x"] - ox, cell["y"] - oy
        if not (0 <= x < width and 0 <= y < height):
            return None
        cells[y * width + x] = cell
    merged_map["cells"] = cells
    merged_map["targets"] = message["map"]["targets"]
    visited = list(held.get("visited", []))
    visited.extend(message.get("visited", []))
    merged.update(
        {
            "t": message["t"],
            "version": message["version"],
            "map": merged_map,
            "path": message["path"],
            "visited": visited,
            "phase": message["phase"],
            "full": True,
        }
    )
    merged.pop("base", None)
    return merged
