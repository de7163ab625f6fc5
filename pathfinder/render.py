"""Map renderers: the paper's ASCII map, an SVG picture, and the JSON document.

The SVG is drawn in maze coordinates scaled to pixels with north up, so it can
be overlaid by the dashboard's own live drawing at the same scale.

A start-frame map (``pathfinder.arena``) lies somewhere on a grid four times
the arena; both pictures show only its known extent (the visited cells'
bounding box), with the start marked as usual.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass

from pathfinder.agent.gridmap import GridMap
from pathfinder.maze.model import Maze
from pathfinder.render_ascii import ascii_map
from pathfinder.types import Cell, EdgeState, Heading, Pose

PX = 40  # pixels per cell
_MARGIN = 10


@dataclass(frozen=True)
class _View:
    """The block of grid cells a picture shows: all of an arena-frame map, the known extent
    of a start-frame one."""

    x0: int
    y0: int
    width: int
    height: int

    @classmethod
    def of(cls, gmap: GridMap) -> _View:
        if gmap.extent is None:
            return cls(0, 0, gmap.width, gmap.height)
        (x0, y0), (x1, y1) = gmap.known_extent
        return cls(x0, y0, x1 - x0 + 1, y1 - y0 + 1)

    def cells(self) -> Iterator[Cell]:
        for y in range(self.y0, self.y0 + self.height):
            for x in range(self.x0, self.x0 + self.width):
                yield (x, y)


def map_ascii(gmap: GridMap, robot: Cell | None = None) -> str:
    if gmap.extent is None:
        return ascii_map(
            gmap.width,
            gmap.height,
            gmap.connection,
            gmap.cell_state,
            gmap.start,
            gmap.targets,
            robot,
        )
    view = _View.of(gmap)
    x0, y0 = view.x0, view.y0

    def on_grid(cell: Cell) -> Cell:
        return (cell[0] + x0, cell[1] + y0)

    def local(cell: Cell) -> Cell:
        return (cell[0] - x0, cell[1] - y0)

    return ascii_map(
        view.width,
        view.height,
        lambda c, s: gmap.connection(on_grid(c), s),
        lambda c: gmap.cell_state(on_grid(c)),
        local(gmap.start),
        {local(t) for t in gmap.targets},
        None if robot is None else local(robot),
    )


def maze_ascii(maze: Maze) -> str:
    def edge(cell: Cell, side: Heading) -> EdgeState:
        return EdgeState.OCCUPIED if maze.has_wall(cell, side) else EdgeState.FREE

    return ascii_map(
        maze.width, maze.height, edge, lambda _c: EdgeState.FREE, maze.start, maze.targets
    )


def map_doc_ascii(doc: Mapping[str, object], robot: Sequence[int] | None = None) -> str:
    """The ASCII map of a map JSON document (``GridMap.to_json``), as a replay holds it.

    A recording keeps the map as its JSON document, not a ``GridMap``; this draws
    the same picture ``map_ascii`` draws live, in the document's own (reported)
    coordinates, with ``robot`` the robot's reported cell.
    """
    ox, oy = (int(v) for v in doc["origin"])  # type: ignore[attr-defined]
    width, height = int(doc["width"]), int(doc["height"])  # type: ignore[call-overload]
    cells: dict[Cell, Mapping[str, str]] = {}
    for c in doc["cells"]:  # type: ignore[attr-defined]
        cells[(int(c["x"]) - ox, int(c["y"]) - oy)] = c

    def local(cell: object) -> Cell | None:
        if not isinstance(cell, Sequence) or len(cell) != 2:
            return None
        return (int(cell[0]) - ox, int(cell[1]) - oy)

    def edge(cell: Cell, side: Heading) -> EdgeState:
        c = cells.get(cell)
        return EdgeState(c.get(side.name, "undefined")) if c else EdgeState.UNDEFINED

    def state(cell: Cell) -> EdgeState:
        c = cells.get(cell)
        return EdgeState(c.get("state", "undefined")) if c else EdgeState.UNDEFINED

    targets = {t for t in map(local, doc.get("targets") or []) if t is not None}  # type: ignore[attr-defined]
    return ascii_map(width, height, edge, state, local(doc.get("start")), targets, local(robot))


def map_json(gmap: GridMap) -> dict[str, object]:
    return gmap.to_json()


def _xy(view: _View, x: float, y: float) -> tuple[float, float]:
    """Grid cell units (north up) to SVG pixels."""
    return (_MARGIN + (x - view.x0) * PX, _MARGIN + (view.y0 + view.height - y) * PX)


def map_svg(
    gmap: GridMap,
    *,
    pose: Pose | None = None,
    cell_m: float = 0.45,
    path: Sequence[Cell] = (),
    visited: Iterable[Cell] = (),
    truth: Maze | None = None,
    truth_shift: Cell = (0, 0),
) -> str:
    """``truth_shift``: the map's grid cell minus the maze's (non-zero in the start frame)."""
    view = _View.of(gmap)
    w = 2 * _MARGIN + view.width * PX
    h = 2 * _MARGIN + view.height * PX
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}">',
        f'<rect width="{w}" height="{h}" fill="#fff"/>',
    ]
    visited_set = set(visited)
    for cell in view.cells():
        x0, y0 = _xy(view, cell[0], cell[1] + 1)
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
        out.extend(_walls(view, _true_wall(truth, truth_shift)))
        out.append("</g>")
    out.append('<g class="unknown" stroke="#c8c8c8" stroke-width="1" stroke-dasharray="3,3">')
    out.extend(_walls(view, lambda c, s: gmap.connection(c, s) is EdgeState.UNDEFINED))
    out.append("</g>")
    out.append('<g class="walls" stroke="#222" stroke-width="3" stroke-linecap="square">')
    out.extend(_walls(view, lambda c, s: gmap.connection(c, s) is EdgeState.OCCUPIED))
    out.append("</g>")
    if len(path) > 1:
        pts = " ".join(
            f"{px:.1f},{py:.1f}" for px, py in (_xy(view, c[0] + 0.5, c[1] + 0.5) for c in path)
        )
        out.append(
            f'<polyline class="path" points="{pts}" fill="none" stroke="#2b7bff" stroke-width="3"/>'
        )
    if pose is not None:
        cx, cy = _xy(view, pose.x / cell_m, pose.y / cell_m)
        r = PX * 0.22
        hx, hy = cx + r * 1.6 * math.cos(pose.theta), cy - r * 1.6 * math.sin(pose.theta)
        out.append(
            f'<g class="robot"><circle cx="{cx:.1f}" cy="{cy:.1f}" r="{r:.1f}" fill="#e4572e"/>'
            f'<line x1="{cx:.1f}" y1="{cy:.1f}" x2="{hx:.1f}" y2="{hy:.1f}" '
            'stroke="#e4572e" stroke-width="3"/></g>'
        )
    out.append("</svg>")
    return "\n".join(out)


def _true_wall(truth: Maze, shift: Cell) -> Callable[[Cell, Heading], bool]:
    dx, dy = shift

    def wall(cell: Cell, side: Heading) -> bool:
        x, y = cell[0] - dx, cell[1] - dy
        return 0 <= x < truth.width and 0 <= y < truth.height and truth.has_wall((x, y), side)

    return wall


def _walls(view: _View, show: Callable[[Cell, Heading], bool]) -> list[str]:
    lines = []
    for cell in view.cells():
        x, y = cell
        sides = [Heading.N, Heading.E]
        if y == view.y0:
            sides.append(Heading.S)
        if x == view.x0:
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
            (x1, y1), (x2, y2) = _xy(view, *a), _xy(view, *b)
            lines.append(f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}"/>')
    return lines
