"""Issue 11, Major 1: ``map`` messages carry what changed, so a 64 x 64 run records well under
1 MB of map a minute, and the merged deltas (Python retainer and dashboard JS) are the map."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

from pathfinder.maze.files import load_builtin
from pathfinder.maze.generate import generate_maze
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.map_delta import merge_map
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.encoding import encode
from pathfinder.telemetry.hub import TelemetryHub

STATIC = Path(__file__).resolve().parent.parent / "static" / "js"


async def map_messages(source: SimSource, sim_time_s: float | None = None) -> list[dict[str, Any]]:
    config = RunConfig()
    if sim_time_s is not None:
        runtime = config.runtime.model_copy(update={"max_sim_time_s": sim_time_s})
        config = config.model_copy(update={"runtime": runtime})
    hub = TelemetryHub()
    maps = hub.subscribe(10**6, types={"map"})
    summary = await headless_run(source, config, hub)
    out = []
    while (m := maps.get_nowait()) is not None:
        out.append(m)
    out.append({"final": summary["map"]})
    return out


def merged(messages: list[dict[str, Any]]) -> dict[str, Any] | None:
    held = None
    for m in messages:
        held = merge_map(held, m)
        assert held is not None, "a delta did not apply to the map before it"
    return held


async def test_deltas_merge_into_the_final_map() -> None:
    *messages, final = await map_messages(SimSource(load_builtin("8x8-loops-a"), seed=1))
    assert messages[0]["full"] and not all(m["full"] for m in messages)
    deltas = [m for m in messages if not m["full"]]
    assert all(len(m["map"]["cells"]) < 64 for m in deltas)
    held = merged(messages)
    assert held is not None
    assert held["map"]["cells"] == final["final"]["cells"]
    assert held["map"]["targets"] == final["final"]["targets"]


async def test_the_way_the_explorer_drives_itself_is_on_the_map_while_searching() -> None:
    # It drives its own routes (FollowPath's path stays empty): the map shows them anyway,
    # the robot's cell first, as it shows FollowPath's.
    *messages, _ = await map_messages(SimSource(load_builtin("8x8-loops-a"), seed=1))
    searching = [m for m in messages if m["phase"] == "searching"]
    ways = [m["path"] for m in searching if m["path"]]
    assert len(ways) > len(searching) / 3
    assert all(len(w) >= 2 for w in ways)
    assert any(len(w) >= 4 for w in ways)  # the look-ahead drives on: more than one cell


async def test_a_64_by_64_run_records_well_under_a_megabyte_of_map_a_minute() -> None:
    maze = generate_maze(64, 64, seed=3, loop_fraction=0.1, name="big")
    *messages, _ = await map_messages(SimSource(maze, seed=1, mode="lockstep"), sim_time_s=60.0)
    size = sum(len(encode(m)) for m in messages)
    assert size < 600_000, f"{size} bytes of map messages in one robot minute"


def test_a_lost_delta_is_not_applied() -> None:
    full = {"type": "map", "run_id": 1, "version": 3, "full": True, "t": 0.0,
            "map": {"width": 1, "height": 1, "start": [0, 0], "targets": [], "cells": [{}]},
            "path": [], "visited": [], "phase": "searching"}  # fmt: skip
    delta = {**full, "full": False, "base": 4, "version": 5}
    assert merge_map(full, delta) is None  # version 4 never arrived
    assert merge_map(full, {**delta, "run_id": 2, "base": 3}) is None  # another run


@pytest.mark.skipif(shutil.which("node") is None, reason="needs node to run the dashboard JS")
async def test_the_dashboard_merges_the_deltas_like_the_server() -> None:
    *messages, _ = await map_messages(SimSource(load_builtin("8x8-loops-a"), seed=2))
    script = (
        f"import {{ mergeMap }} from {json.dumps((STATIC / 'mapdelta.js').as_uri())};\n"
        "let held = null, data = '';\n"
        "process.stdin.on('data', (c) => { data += c; });\n"
        "process.stdin.on('end', () => {\n"
        "  for (const m of JSON.parse(data)) { held = mergeMap(held, m);"
        "    if (!held) { console.log('null'); return; } }\n"
        "  console.log(JSON.stringify(held));\n"
        "});\n"
    )
    result = subprocess.run(
        ["node", "--input-type=module", "-e", script],
        input=json.dumps(messages),
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    from_js = json.loads(result.stdout)
    from_py = merged(messages)
    assert from_py is not None and from_js is not None
    assert from_js["map"] == from_py["map"] and from_js["visited"] == from_py["visited"]


def run_js(script: str, data: object) -> Any:
    """``script`` reads JSON ``data`` from stdin as ``data`` and prints its answer as JSON."""
    result = subprocess.run(
        ["node", "--input-type=module", "-e", script],
        input=json.dumps(data),
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    return json.loads(result.stdout)


def js_import(names: str, module: str) -> str:
    return f"import {{ {names} }} from {json.dumps((STATIC / module).as_uri())};\n"


READ_STDIN = (
    "let raw = '';\n"
    "process.stdin.on('data', (c) => { raw += c; });\n"
    "process.stdin.on('end', () => { const data = JSON.parse(raw); main(data); });\n"
)


@pytest.mark.skipif(shutil.which("node") is None, reason="needs node to run the dashboard JS")
async def test_the_dashboard_merges_a_start_frame_run_and_knows_where_the_arena_can_be() -> None:
    # 8x8-tree-b starts in its north-east corner: every cell the robot visits is west or
    # south of the start, at negative coordinates of the start frame.  After 20 s the
    # visits have not yet pinned where the 8 x 8 arena lies.
    maze = load_builtin("8x8-tree-b")
    source = SimSource(maze, seed=2, frame="start")
    *messages, final = await map_messages(source, sim_time_s=20.0)
    rest = final["final"]
    assert rest["frame"] == "start" and rest["origin"] != [0, 0]
    (px0, py0), (px1, py1) = rest["possible"]
    assert (px1 - px0 + 1, py1 - py0 + 1) != (8, 8)
    script = (
        js_import("mergeMap, fromRest", "mapdelta.js")
        + js_import("possibleOf", "mapframe.js")
        + "function main({ messages, rest }) {\n"
        "  let held = null;\n"
        "  for (const m of messages) { held = mergeMap(held, m); if (!held) break; }\n"
        "  const last = messages[messages.length - 1];\n"
        "  const repaired = fromRest(rest, { ...last, full: false }, held);\n"
        "  const possible = held && possibleOf(held.map, held.visited);\n"
        "  const repairedPossible = possibleOf(repaired.map, []);\n"
        "  console.log(JSON.stringify({ held, possible, repaired, repairedPossible }));\n"
        "}\n" + READ_STDIN
    )
    out = run_js(script, {"messages": messages, "rest": rest})
    from_py = merged(messages)
    assert from_py is not None and out["held"] is not None
    assert out["held"]["map"] == from_py["map"] and out["held"]["visited"] == from_py["visited"]
    # what the arena can still cover, worked out from the visits as the agent's map does
    assert out["possible"] == rest["possible"]
    visited = out["held"]["visited"]
    assert min(x for x, _ in visited) < 0 and min(y for _, y in visited) < 0

    # A tab that lost a delta fetches the REST map (only the known extent) and lays it into
    # the whole grid again, so later deltas apply; the known cells are the agent's.
    w, h = rest["extent"]
    repaired = out["repaired"]["map"]
    assert repaired["origin"] == [1 - w, 1 - h]
    assert (repaired["width"], repaired["height"]) == (2 * w - 1, 2 * h - 1)
    live = {(c["x"], c["y"]): c for c in from_py["map"]["cells"]}
    sealed = 0
    known = {(c["x"], c["y"]): c for c in rest["cells"]}
    for cell in repaired["cells"]:
        key = (cell["x"], cell["y"])
        if key in known:
            assert cell == known[key] == live[key]
        elif px0 <= key[0] <= px1 and py0 <= key[1] <= py1:  # drawn: unknown, but the
            assert cell["state"] == "undefined"  # arena's known limits stay walls
            walls = {side for side in "NESW" if cell[side] == "occupied"}
            assert walls <= {side for side in "NESW" if live[key][side] == "occupied"}, key
            sealed += len(walls)
    assert sealed > 0
    assert out["repairedPossible"] == rest["possible"]
