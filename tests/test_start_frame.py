"""Issue 9 §3: a map that needs no start cell.

The agent is told only the arena's size: it maps on the grid that holds every
placement of the arena around its start, rules placements out as it visits
cells, and reports everything relative to its start cell.
"""

from __future__ import annotations

import itertools
import json
from typing import Any

import pytest

from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.planner import prove_route, shortest_path
from pathfinder.arena import Arena
from pathfinder.cli import main
from pathfinder.commands.sources import parse_arena
from pathfinder.maze.files import load_builtin
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze
from pathfinder.render import map_ascii, map_doc_ascii, map_svg
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.map_delta import merge_map
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.types import EdgeState, Heading, Pose

F, U, OCC = EdgeState.FREE, EdgeState.UNDEFINED, EdgeState.OCCUPIED
E, W, N, S = Heading.E, Heading.W, Heading.N, Heading.S

MAZES_8X8 = ["8x8-loops-a", "8x8-loops-b", "8x8-open", "8x8-tree-a", "8x8-tree-b", "lab-8x8"]


# -- the arena and the grid ------------------------------------------------------------


def test_a_start_frame_arena_is_the_grid_of_every_placement_around_the_start():
    arena = Arena.start_frame(3, 2, Heading.E)
    assert (arena.width, arena.height, arena.start) == (5, 3, (2, 1))
    assert arena.frame == "start" and arena.size == (3, 2) and arena.area_cells == 6
    assert arena.report((2, 1)) == (0, 0) and arena.report((0, 2)) == (-2, 1)
    assert all(arena.internal(arena.report(c)) == c for c in itertools.product(range(5), range(3)))
    assert arena.to_json() == {
        "width": 3,
        "height": 2,
        "start": [0, 0],
        "heading": "E",
        "frame": "start",
        "extent": [3, 2],
    }
    plain = Arena(3, 2, (1, 0), Heading.N)
    assert plain.report((2, 1)) == (2, 1) and plain.area_cells == 6
    assert plain.to_json()["frame"] == "arena"
    with pytest.raises(ValueError, match="around its start"):
        Arena(4, 3, (2, 1), Heading.N, frame="start", extent=(3, 2))


def test_no_start_on_the_command_line_means_the_start_frame():
    assert parse_arena("14x7", None, "N").frame == "start"
    assert parse_arena("14x7", None, "N").size == (14, 7)
    assert parse_arena("14x7", "3,2", "N").frame == "arena"


def test_every_placement_is_possible_until_visits_rule_some_out():
    m = GridMap.for_arena(Arena.start_frame(3, 2, Heading.N))  # grid 5 x 3, start (2, 1)
    assert all(m.contains(c) for c in m.grid_cells())
    assert m.connection((2, 1), W) is U  # the start may be on the west edge, or not
    m.visit((3, 1))
    # No 3-wide arena holds both x = 0 and x = 3: column 0 is out, column 1 is its west edge.
    assert not m.contains((0, 1)) and not m.contains((0, 0))
    assert m.contains((1, 1)) and m.contains((4, 1))
    assert m.connection((1, 0), W) is OCC and m.confidence((1, 0), W) == 99
    assert m.connection((2, 1), W) is U  # column 1 may still be inside
    m.visit((4, 1))  # three columns visited: the arena is exactly x = 2…4
    assert not m.contains((1, 1)) and m.connection((2, 1), W) is OCC
    assert m.possible == ((2, 0), (4, 2))
    m.visit((3, 2))  # two rows visited: the arena is y = 1…2
    assert m.possible == ((2, 1), (4, 2))
    assert not m.contains((3, 0)) and m.connection((3, 1), S) is OCC
    # The outer wall it found is as certain as an arena-frame boundary: no glance opens it.
    assert not m.set_connection((3, 1), S, F, confidence=3)
    assert sorted(m.cells()) == sorted(itertools.product(range(2, 5), range(1, 3)))
    m.visit((0, 0))  # a pose gone wrong: the map does not shrink to nothing
    assert m.possible == ((2, 1), (4, 2)) and m.known_extent == ((2, 1), (4, 2))


def test_the_planner_and_the_proof_never_route_through_a_placement_ruled_out():
    # A 3 x 1 corridor, the robot has driven from the west end to the east end.
    m = GridMap.for_arena(Arena.start_frame(3, 1, Heading.E))  # grid 5 x 1, start (2, 0)
    for cell in ((2, 0), (3, 0)):
        m.set_connection(cell, E, F, confidence=3)
    m.visit((3, 0))
    # Before the third cell, a route west of the start could still exist (optimistically).
    reach_west = shortest_path(m, [(2, 0)], (1, 0).__eq__, optimistic=True)
    assert reach_west is not None
    m.visit((4, 0))
    m.mark_target((4, 0))
    assert shortest_path(m, [(2, 0)], (1, 0).__eq__, optimistic=True) is None
    proof = prove_route(m, m.targets)
    assert (
        proof.proven and proof.known is not None and proof.known.cells == ((4, 0), (3, 0), (2, 0))
    )


def test_an_arena_frame_map_is_unchanged_by_visits():
    m = GridMap(3, 2, (0, 0))
    m.visit((2, 1))
    assert m.possible == ((0, 0), (2, 1)) and m.contains((0, 1))
    assert m.connection((1, 1), N) is OCC and m.connection((1, 0), N) is U


# -- reports in the frame -------------------------------------------------------------


def _explored_corner() -> GridMap:
    """A 3 x 2 arena, the robot started in its south-west cell and visited the bottom row."""
    m = GridMap.for_arena(Arena.start_frame(3, 2, Heading.E))  # start (2, 1) on the grid
    m.set_connection((2, 1), E, F, confidence=3)
    m.set_connection((3, 1), E, F, confidence=3)
    m.set_connection((3, 1), N, OCC, confidence=3)
    m.visit((3, 1))
    m.visit((4, 1))
    m.mark_target((4, 1))
    return m


def test_the_json_map_is_relative_to_the_start_and_lists_the_known_extent():
    doc = _explored_corner().to_json()
    assert doc["frame"] == "start" and doc["extent"] == [3, 2]
    assert doc["start"] == [0, 0] and doc["targets"] == [[2, 0]]
    assert (doc["origin"], doc["width"], doc["height"]) == ([0, 0], 3, 1)
    assert doc["possible"] == [[0, -1], [2, 1]]
    assert [(c["x"], c["y"]) for c in doc["cells"]] == [(0, 0), (1, 0), (2, 0)]
    assert doc["cells"][1]["N"] == "occupied" and doc["cells"][0]["W"] == "occupied"
    assert json.loads(json.dumps(doc)) == doc


def test_map_errors_are_checked_against_the_truth_where_the_map_lies_on_it():
    maze = Maze.from_walls(3, 2, [((1, 0), N)], start=(0, 0), targets=[(2, 0)])
    m = _explored_corner()
    shift = (2, 1)  # the grid's start minus the maze's
    assert m.errors_against(maze, shift) == []
    m.set_connection((4, 1), N, OCC, confidence=3)  # there is no wall there
    assert m.errors_against(maze, shift) == ["(2, 0) N: a wall where there is none"]


def test_ascii_and_svg_show_only_the_known_extent_with_the_start():
    m = _explored_corner()
    # One row of three cells, not the 5 x 3 grid: north of it one wall seen, the rest
    # unknown; south of it nothing known yet; west and east the outer walls it pinned.
    assert map_ascii(m) == " ? x ?\nxS-O-Fx\n ? ? ?\n"
    assert map_ascii(m, robot=(3, 1)).splitlines()[1] == "xS-R-Fx"
    # A replay holds the JSON document only, in reported cells: the same picture from it.
    assert map_doc_ascii(m.to_json(), robot=m.report((3, 1))) == map_ascii(m, robot=(3, 1))
    assert map_doc_ascii(m.to_json()) == map_ascii(m)
    svg = map_svg(m, pose=Pose(2.5 * 0.45, 1.5 * 0.45, 0.0))
    assert 'viewBox="0 0 140 60"' in svg  # 3 x 1 cells of 40 px, margins of 10
    assert svg.count('class="cell"') == 3 and 'fill="#cfe3ff"' in svg  # the start is marked
    assert '<circle cx="30.0" cy="30.0"' in svg  # the robot in the start cell, top left


# -- whole runs ---------------------------------------------------------------------------


def _check_start_frame_run(summary: dict[str, Any], maze: Maze) -> None:
    assert summary["outcome"] == "home", summary.get("error")
    assert summary["frame"] == "start" and summary["map"]["frame"] == "start"
    assert summary["source"]["arena"]["frame"] == "start"
    assert summary["map_errors"] == []
    assert summary["collisions"] == 0
    sx, sy = maze.start
    path = [(x + sx, y + sy) for x, y in summary["return_path"]]  # back in maze cells
    assert summary["return_path"][-1] == [0, 0]
    assert path[0] in maze.targets and path[-1] == maze.start
    assert summary["target"] == summary["return_path"][0]
    for a, b in itertools.pairwise(path):
        assert not maze.has_wall(a, Heading.between(a, b)), f"return crossed a wall {a}→{b}"
    assert summary["return_cells"] == len(path) - 1 == maze.shortest_return_length()


@pytest.mark.slow
@pytest.mark.parametrize("name", MAZES_8X8)
async def test_a_start_frame_run_comes_home_by_the_true_shortest_path(name):
    maze = load_builtin(name)
    summary = await headless_run(SimSource(maze, seed=1, frame="start"), RunConfig())
    _check_start_frame_run(summary, maze)


@pytest.mark.slow
async def test_a_start_frame_run_on_a_generated_maze_and_the_same_seed_repeats():
    maze = generate_maze(8, 8, seed=4, loop_fraction=0.15, start=(5, 2))
    first = await headless_run(SimSource(maze, seed=2, frame="start"), RunConfig())
    _check_start_frame_run(first, maze)
    again = await headless_run(SimSource(maze, seed=2, frame="start"), RunConfig())
    for key in ("return_path", "sim_time_s", "cycles", "explore_cells", "prove_cells", "map"):
        assert again[key] == first[key], key


async def test_the_live_map_and_poses_are_in_the_start_frame_too():
    maze = load_builtin("tiny-3x2")
    maze = Maze.from_walls(
        maze.width,
        maze.height,
        [],
        start=(2, 1),
        targets=[(0, 0)],
        name="tiny-open-from-the-north-east",
    )
    hub = TelemetryHub()
    feed = hub.subscribe(10**6, types={"map", "arbiter"})
    summary = await headless_run(SimSource(maze, seed=1, frame="start"), RunConfig(), hub)
    maps, poses = [], []
    while (m := feed.get_nowait()) is not None:
        (maps if m["type"] == "map" else poses).append(m)
    first = maps[0]["map"]
    assert first["frame"] == "start" and first["origin"] == [-2, -1]
    assert (first["width"], first["height"]) == (5, 3) and first["start"] == [0, 0]
    held = None
    for m in maps:
        held = merge_map(held, m)
        assert held is not None, "a delta did not apply to the map before it"
    by_xy = {(c["x"], c["y"]): c for c in held["map"]["cells"]}
    for cell in summary["map"]["cells"]:
        assert by_xy[(cell["x"], cell["y"])] == cell
    assert held["map"]["targets"] == summary["map"]["targets"] == [[-2, -1]]
    # The estimate and the truth are published in one frame: at the start both sit in the
    # middle of cell (0, 0).
    cell_m = 0.45
    start = poses[0]
    for pose in (start["pose"], start["true_pose"]):
        assert pose["x"] == pytest.approx(0.5 * cell_m, abs=0.03)
        assert pose["y"] == pytest.approx(0.5 * cell_m, abs=0.03)
    assert start["cell"] == [0, 0]
    assert all(p["cell"][0] <= 0 and p["cell"][1] <= 0 for p in poses)


def test_pathfinder_run_frame_start_says_so(capsys):
    assert main(["run", "--maze", "tiny-3x2", "--frame", "start", "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # --json: stdout is the one document
    assert summary["frame"] == "start" and summary["return_path"][-1] == [0, 0]
    assert summary["map_errors"] == [] and summary["return_path"][0] == [2, 1]
    assert "S" in captured.err  # the map, on stderr


def test_a_sealed_outer_side_reaches_the_cell_beyond_too():
    """Map deltas carry every cell whose side changed: the one outside the arena as well."""
    gmap = GridMap.for_arena(Arena.start_frame(2, 1, Heading.N))
    sx, sy = gmap.start
    gmap.changed.clear()
    gmap.visit((sx + 1, sy))  # two columns seen: the arena is these two, walls either side
    assert (sx - 1, sy) in gmap.changed  # beyond the sealed west side of the start
    assert gmap.connection((sx - 1, sy), Heading.E) is EdgeState.OCCUPIED
