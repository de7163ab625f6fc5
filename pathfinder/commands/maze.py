"""``pathfinder maze``: show a maze file the way the robot's map will look, or as JSON.

Checking a hand-written maze before a run is the point, so a maze without a
target is still shown (a run refuses it), and every file error exits with
status 2 through ``pathfinder.cli``.
"""

from __future__ import annotations

import argparse
import json
import sys

from pathfinder.maze.files import DEFAULT_MAZE, builtin_names, resolve_maze
from pathfinder.maze.model import Maze
from pathfinder.render_ascii import ascii_map
from pathfinder.types import Cell, EdgeState, Heading


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "maze",
        help="show a maze file or a built-in maze",
        description=(
            "Print a maze as the ASCII map the robot builds, or as JSON. The map's legend: "
            "S start, F target (finish), O a free cell, x a wall, - and | an open "
            "connection; in a robot's map (pathfinder run) also R the robot, X an occupied "
            "cell, ? a connection not yet known, and blank a cell not yet seen. "
            "See docs/maze-formats.md."
        ),
    )
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "maze",
        nargs="?",
        metavar="FILE",
        help=(
            "a micromouse .txt or CiberRato lab .xml file, or a built-in maze name "
            f"(default {DEFAULT_MAZE})"
        ),
    )
    which.add_argument("--list", action="store_true", help="print the built-in maze names")
    parser.add_argument(
        "--grid",
        metavar="GRIDFILE",
        help="the CiberRato grid file with the start (default: beside NAME.xml, NAME-grid.xml "
        "or the challenge's naming, pathGridEval1.xml for pathFinderEval1.xml and "
        "pathGrid0.xml for pathFinderDefault_lab.xml)",
    )
    parser.add_argument("--json", action="store_true", help="print the maze as JSON")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if args.list:
        names = builtin_names()
        sys.stdout.write(json.dumps(names) + "\n" if args.json else "\n".join(names) + "\n")
        return 0
    maze = resolve_maze(args.maze, args.grid, require_target=False)
    if args.json:
        sys.stdout.write(json.dumps(maze.to_json()) + "\n")
    else:
        sys.stdout.write(summary(maze) + "\n" + render(maze))
    return 0


def summary(maze: Maze) -> str:
    """One line a user can check the file against: size, start, heading, target."""
    if maze.targets:
        goal = "target " + ", ".join(f"({x}, {y})" for x, y in maze.targets)
    else:
        goal = "no target (a run needs one)"
    x, y = maze.start
    return (
        f"{maze.name}: {maze.width} x {maze.height} cells, start ({x}, {y}) facing "
        f"{maze.heading.name}, {goal}"
    )


def render(maze: Maze) -> str:
    """The paper's map of a fully known maze: every field free, every connection decided."""

    def edge(cell: Cell, side: Heading) -> EdgeState:
        return EdgeState.OCCUPIED if maze.has_wall(cell, side) else EdgeState.FREE

    def cell_state(cell: Cell) -> EdgeState:
        return EdgeState.FREE

    return ascii_map(maze.width, maze.height, edge, cell_state, maze.start, maze.targets)
