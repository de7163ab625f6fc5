"""Seeded random mazes for benchmarks and tests.

A randomized depth-first search (an explicit stack, so 64 x 64 and larger
need no deep recursion) carves a perfect maze: exactly one route between any
two cells.  Knocking out a fraction of the remaining interior walls then adds
loops, which is what makes "come home by the shortest path" differ from
"retrace the way you came".  Everything random comes from one
``random.Random(seed)``, so a seed names a maze.
"""

from __future__ import annotations

import random

from pathfinder.maze.model import Maze, MazeError
from pathfinder.types import Cell, Heading

Edge = tuple[Cell, Heading]
"""An interior wall named by its west or south cell and the side ``E`` or ``N``."""


def generate_maze(
    width: int,
    height: int,
    *,
    seed: int,
    loop_fraction: float = 0.0,
    start: Cell = (0, 0),
    target: Cell | None = None,
    name: str | None = None,
) -> Maze:
    """A ``width`` x ``height`` maze, the same for the same arguments.

    ``loop_fraction`` (0 … 1) is the share of the walls left after carving that
    is removed again; ``target`` defaults to the cell farthest from ``start``
    (ties go to the first in row-major order from the south-west).
    """
    if width < 1 or height < 1:
        raise MazeError(f"a generated maze is at least 1 x 1, not {width} x {height}")
    if not 0.0 <= loop_fraction <= 1.0:
        raise MazeError(f"loop_fraction must be between 0 and 1, not {loop_fraction}")
    rng = random.Random(seed)
    opened = _carve(width, height, start, rng)
    closed = sorted(set(_interior_edges(width, height)) - opened)
    opened |= set(rng.sample(closed, round(loop_fraction * len(closed))))
    walls = [edge for edge in _interior_edges(width, height) if edge not in opened]
    maze_name = name or f"gen-{width}x{height}-seed{seed}" + (
        f"-loops{loop_fraction:g}" if loop_fraction else ""
    )
    draft = Maze.from_walls(width, height, walls, start=start, name=maze_name)
    if target is None:
        distance = draft.distances_from([start])
        target = max(draft.cells(), key=lambda cell: distance[cell])
    return Maze.from_walls(width, height, walls, start=start, targets=[target], name=maze_name)


def _interior_edges(width: int, height: int) -> list[Edge]:
    edges: list[Edge] = []
    for y in range(height):
        for x in range(width):
            if x + 1 < width:
                edges.append(((x, y), Heading.E))
            if y + 1 < height:
                edges.append(((x, y), Heading.N))
    return edges


def _edge_between(a: Cell, b: Cell) -> Edge:
    """The canonical name of the wall between neighbours ``a`` and ``b``."""
    low, high = min(a, b, key=lambda c: (c[1], c[0])), max(a, b, key=lambda c: (c[1], c[0]))
    return (low, Heading.E if low[1] == high[1] else Heading.N)


def _carve(width: int, height: int, start: Cell, rng: random.Random) -> set[Edge]:
    """Randomized DFS from ``start``; returns the opened walls (a spanning tree)."""
    if not (0 <= start[0] < width and 0 <= start[1] < height):
        raise MazeError(f"start {start} lies outside the {width} x {height} maze")
    visited = {start}
    stack = [start]
    opened: set[Edge] = set()
    while stack:
        cell = stack[-1]
        fresh = [
            n
            for n in (h.step(cell) for h in Heading)
            if 0 <= n[0] < width and 0 <= n[1] < height and n not in visited
        ]
        if not fresh:
            stack.pop()
            continue
        nxt = rng.choice(fresh)
        opened.add(_edge_between(cell, nxt))
        visited.add(nxt)
        stack.append(nxt)
    return opened
