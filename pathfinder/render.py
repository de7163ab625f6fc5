"""Map renderers: the paper's ASCII map, an SVG picture, and the JSON document.

The SVG is drawn in maze coordinates scaled to pixels with north up, so it can
be overlaid by the dashboard's own live drawing at the same scale.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from pathfinder.agent.gridmap import GridMap
from pathfinder.maze.model import Maze
from pathfinder.render_ascii import ascii_map
from pathfinder.types import Cell, EdgeState, Heading, Pose

PX = 40  # pixels per cell
_MARGIN = 10


def map_ascii(gmap: GridMap, robot: Cell | None = None) -> str:
    return ascii_map(
        gmap.width, gmap.height, gmap.connection, gmap.cell_state, gmap.start, gmap.targets, robot
    )


def maze_ascii(maze: Maze) -> str:
    def edge(cell: Cell, side: Heading) -> EdgeState:
        return EdgeState.OCCUPIED if maze.has_wall(cell, side) else EdgeState.FREE

    return ascii_map(
        maze.width, maze.height, edge, lambda _c: EdgeState.FREE, maze.start, maze.targets
    )


def map_json(gmap: GridMap) -> dict[str, object]:
    return gmap.to_json()


def _xy(gmap: GridMap, x: float, y: float) -> tuple[float, float]:
    """Cell units (0…W, 0…H, north up) to SVG pixels."""
    return (_MARGIN + x * PX, _MARGIN + (gmap.height - y) * PX)


def map_svg(
    gmap: GridMap,
    *,
    pose: Pose | None = None,
    cell_m: float = 0.45,
    path: Sequence[Cell] = (),
    visited: Iterable[Cell] = (),
    truth: Maze | None = None,
) -> str:
    w = 2 * _MARGIN + gmap.width * PX
    h = 2 * _MARGIN + gmap.height * PX
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}">',
        f'<rect width="{w}" height="{h}" fill="#fff"/>',
    ]
    visited_set = set(visited)
    for cell in gmap.cells():
        x0, y0 = _xy(gmap, cell[0], cell[1] + 1)
        fill = None
        if cell == gmap.start:
            fill = "#cfe3ff"
        elif cell in gmap.targets:
            fill = "#ffd9a8"
        elif cell in visited_set or gmap.cell_state(cell) is EdgeState.FREE:
            fill = "#eef5ea"
        if fill:
            out.append(
                f'<rect class="cell" x="{x0}" y="{y0}" width="{PX}" height="{PX}" fill="{fill}"/>'
            )
    if truth is not None:
        out.append('<g class="truth" stroke="#f4a6a6" stroke-width="6" stroke-linecap="square">')
        out.extend(_walls(gmap, lambda c, s: truth.has_wall(c, s)))
        out.append("</g>")
    out.append('<g class="unknown" stroke="#c8c8c8" stroke-width="1" stroke-dasharray="3,3">')
    out.extend(_walls(gmap, lambda c, s: gmap.connection(c, s) is EdgeState.UNDEFINED))
    out.append("</g>")
    out.append('<g class="walls" stroke="#222" stroke-width="3" stroke-linecap="square">')
    out.extend(_walls(gmap, lambda c, s: gmap.connection(c, s) is EdgeState.OCCUPIED))
    out.append("</g>")
    if len(path) > 1:
        pts = " ".join(
            f"{px:.1f},{py:.1f}" for px, py in (_xy(gmap, c[0] + 0.5, c[1] + 0.5) for c in path)
        )
        out.append(
            f'<polyline class="path" points="{pts}" fill="none" stroke="#2b7bff" stroke-width="3"/>'
        )
    if pose is not None:
        cx, cy = _xy(gmap, pose.x / cell_m, pose.y / cell_m)
        r = PX * 0.22
        hx, hy = cx + r * 1.6 * math.cos(pose.theta), cy - r * 1.6 * math.sin(pose.theta)
        out.append(
            f'<g class="robot"><circle cx="{cx:.1f}" cy="{cy:.1f}" r="{r:.1f}" fill="#e4572e"/>'
            f'<line x1="{cx:.1f}" y1="{cy:.1f}" x2="{hx:.1f}" y2="{hy:.1f}" '
            'stroke="#e4572e" stroke-width="3"/></g>'
        )
    out.append("</svg>")
    return "\n".join(out)


def _walls(gmap: GridMap, show) -> list[str]:
    lines = []
    for cell in gmap.cells():
        x, y = cell
        sides = [Heading.N, Heading.E]
        if y == 0:
            sides.append(Heading.S)
        if x == 0:
            sides.append(Heading.W)
        for side in sides:
            if not show(cell, side):
                continue
            if side is Heading.N:
                a, b = (x, y + 1), (x + 1, y + 1)
            elif side is Heading.S:
                a, b = (x, y), (x + 1, y)
            elif side is Heading.E:
                a, b = (x + 1, y), (x + 1, y + 1)
            else:
                a, b = (x, y), (x, y + 1)
            (x1, y1), (x2, y2) = _xy(gmap, *a), _xy(gmap, *b)
            lines.append(f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}"/>')
    return lines
