"""Reader and writer for CiberRato lab XML plus its grid file (see docs/maze-formats.md).

The XML is read by ``pathfinder/ciberrato_xml.py`` (expat, so an error names
the line; no DTD or entities), whose errors here are ``MazeError``s.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from pathfinder import ciberrato_xml
from pathfinder.ciberrato_xml import Element, number, whole
from pathfinder.limits import maze_size_problem
from pathfinder.maze.model import Maze, MazeError
from pathfinder.robots.ciberrato import TARGET_RADIUS, UNITS_PER_CELL
from pathfinder.types import Cell, Heading

GROUP = 3  # pattern characters per cell
_DIR_DEGREES = {0: Heading.E, 90: Heading.N, 180: Heading.W, 270: Heading.S}
_WRITE_DEGREES = {Heading.E: "0", Heading.N: "90", Heading.W: "180", Heading.S: "-90"}
_LAB_CHILDREN = frozenset({"Target", "Row", "Beacon"})


def read_elements(text: str, source: str) -> list[Element]:
    """Every element of a lab or grid file in document order; raises MazeError for malformed
    XML (``number`` and ``whole`` on them raise MazeError too)."""
    return ciberrato_xml.read_elements(text, source, MazeError)


def unit_cell(element: Element, source: str, width: int, height: int) -> Cell:
    """The cell containing an element's ``X``/``Y`` point in simulator units."""
    x = number(element, "X", source)
    y = number(element, "Y", source)
    cell = (math.floor(x / UNITS_PER_CELL), math.floor(y / UNITS_PER_CELL))
    if not (0 <= cell[0] < width and 0 <= cell[1] < height):
        raise MazeError(
            f"{element.label(source, 'X', 'Y')}: the point lies outside the "
            f"{width} x {height} cell lab"
        )
    return cell


def parse_grid(text: str, source: str, width: int, height: int) -> tuple[Cell, Heading]:
    """The start cell and heading from a grid file (its first ``<Position>``)."""
    elements = read_elements(text, source)
    if elements[0].tag != "Grid":
        raise MazeError(f"{elements[0].label(source)}: a grid file's root element is <Grid>")
    positions = [e for e in elements if e.tag == "Position" and e.depth == 1]
    if not positions:
        raise MazeError(f"{elements[0].label(source)}: no <Position> (the start) in the grid")
    position = positions[0]
    cell = unit_cell(position, source, width, height)
    degrees = number(position, "Dir", source)
    if degrees % 90:
        raise MazeError(
            f"{position.label(source, 'Dir')}: Dir must be a multiple of 90 degrees "
            f"(0 = east, 90 = north, 180 = west, -90 = south)"
        )
    return cell, _DIR_DEGREES[int(degrees) % 360]


def parse_lab(
    lab_text: str,
    grid_text: str | None,
    *,
    source: str,
    grid_source: str,
    name: str,
    require_target: bool = True,
) -> Maze:
    """Build a ``Maze`` from a lab file and its grid file (``None`` when it is missing).

    The lab is checked before the grid is demanded, so a file that is not a grid
    maze at all says so instead of complaining about a missing grid.
    """
    elements = read_elements(lab_text, source)
    root = elements[0]
    if root.tag == "Grid":
        raise MazeError(
            f"{root.label(source)}: this is a grid file, not a lab; give the lab file as the "
            f"maze and this one with --grid"
        )
    if root.tag != "Lab":
        raise MazeError(f"{root.label(source)}: a CiberRato lab's root element is <Lab>")
    width = whole(root, "Width", source, per=UNITS_PER_CELL)
    height = whole(root, "Height", source, per=UNITS_PER_CELL)
    if width < 1 or height < 1:
        raise MazeError(f"{root.label(source, 'Width', 'Height')}: a lab is at least one cell")
    problem = maze_size_problem(width, height, root.label(source, "Width", "Height"))
    if problem:
        raise MazeError(problem)
    walls: list[tuple[Cell, Heading]] = []
    targets: list[Cell] = []
    rows: dict[int, Element] = {}
    for element in elements[1:]:
        if element.depth != 1:
            continue
        if element.tag == "Wall":
            raise MazeError(
                f"{element.label(source)}: free-form <Wall> polygons are not a grid maze; "
                f"only labs drawn with <Row> patterns can be loaded"
            )
        if element.tag not in _LAB_CHILDREN:
            raise MazeError(
                f"{element.label(source)}: unexpected element in a <Lab> "
                f"(expected <Row>, <Target> or <Beacon>)"
            )
        if element.tag == "Target":
            targets.append(unit_cell(element, source, width, height))
        elif element.tag == "Row":
            pos = _row_pos(element, source, height, rows)
            walls.extend(_row_walls(element, pos, source, width))
    missing = [pos for pos in range(_rows(height)) if pos not in rows]
    if missing:
        raise MazeError(
            f'{root.label(source)}: no <Row Pos="{missing[0]}">; a {width} x {height} cell '
            f"lab has rows Pos=0 … {_rows(height) - 1}"
        )
    if require_target and not targets:
        raise MazeError(f"{root.label(source)}: no <Target>; a run needs a target area")
    if grid_text is None:
        raise MazeError(
            f"{source}: missing grid file: looked for {grid_source}; the start cell and "
            f"heading of a CiberRato lab come from its grid file: give one with --grid "
            f"GRIDFILE, or put it beside the lab under the first of those names"
        )
    start, heading = parse_grid(grid_text, grid_source, width, height)
    return Maze.from_walls(
        width, height, walls, start=start, heading=heading, targets=targets, name=name
    )


def _row_pos(element: Element, source: str, height: int, rows: dict[int, Element]) -> int:
    pos = whole(element, "Pos", source)
    if pos > _rows(height) - 1:
        raise MazeError(
            f"{element.label(source, 'Pos')}: Pos must be 0 … {_rows(height) - 1} "
            f"in a lab {height} cells high"
        )
    if pos in rows:
        raise MazeError(
            f"{element.label(source, 'Pos')}: a second row with this Pos "
            f"(the first is on line {rows[pos].line})"
        )
    rows[pos] = element
    return pos


def _row_walls(element: Element, pos: int, source: str, width: int) -> list[tuple[Cell, Heading]]:
    """The walls a ``<Row>`` pattern draws; wall marks off their columns are refused."""
    pattern = element.attrs.get("Pattern")
    if pattern is None:
        raise MazeError(f"{element.label(source, 'Pos')}: missing attribute Pattern")
    y = pos // UNITS_PER_CELL
    cells_row = pos % UNITS_PER_CELL == 0  # a row through cell centres, else a wall line
    walls: list[tuple[Cell, Heading]] = []
    for column, char in enumerate(pattern):
        x, offset = divmod(column, GROUP)
        problem = None
        if column >= GROUP * width:
            if char != " ":
                problem = f"lies beyond the lab's {width} cells ({GROUP * width} columns)"
        elif cells_row and char == "|":
            if offset != GROUP - 1:
                problem = "is not on a cell's east side (columns 3, 6, 9, …)"
            elif x < width - 1:
                walls.append(((x, y), Heading.E))
        elif cells_row and char == "-":
            problem = "is in a row of cells (even Pos); horizontal walls go in odd rows"
        elif not cells_row and char == "-":
            if offset == 0:
                walls.append(((x, y), Heading.N))
            elif offset == 1 and pattern[column - 1] != "-":
                problem = f"is half a wall: column {column} (the wall's column) has no '-'"
        elif not cells_row and char == "|" and offset != GROUP - 1:
            problem = "is between two cells' corners; odd rows hold only '-' walls"
        if problem:
            raise MazeError(
                f"{element.label(source, 'Pos')}: {char!r} at column {column + 1} of the "
                f"Pattern {problem}"
            )
    return walls


def _rows(height: int) -> int:
    """How many ``<Row>``s a lab ``height`` cells high has: one per lab unit, less the border."""
    return UNITS_PER_CELL * height - 1


def _centre(cell: Cell) -> tuple[int, int]:
    """A cell's centre in lab units (whole numbers, as CiberRato writes them)."""
    half = UNITS_PER_CELL // 2
    return (UNITS_PER_CELL * cell[0] + half, UNITS_PER_CELL * cell[1] + half)


def to_lab_xml(maze: Maze) -> tuple[str, str]:
    """``(lab_xml, grid_xml)`` describing ``maze``, in the layout CiberRato writes."""
    lines = [
        f'<Lab Name={quoteattr(maze.name)} Width="{UNITS_PER_CELL * maze.width}" '
        f'Height="{UNITS_PER_CELL * maze.height}">'
    ]
    for x, y in maze.targets:
        cx, cy = _centre((x, y))
        lines.append(f'  <Target X="{cx}" Y="{cy}" Radius="{TARGET_RADIUS}"/>')
    for pos in range(_rows(maze.height) - 1, -1, -1):
        y = pos // UNITS_PER_CELL
        if pos % UNITS_PER_CELL == 0:
            groups = [
                "  |" if x < maze.width - 1 and maze.has_wall((x, y), Heading.E) else "   "
                for x in range(maze.width)
            ]
        else:
            groups = [
                "--+" if maze.has_wall((x, y), Heading.N) else "   " for x in range(maze.width)
            ]
        lines.append(f'  <Row Pos="{pos}" Pattern="{"".join(groups)}"/>')
    lines.append("</Lab>")
    sx, sy = _centre(maze.start)
    grid = (
        f'<Grid>\n  <Position X="{sx}" Y="{sy}" Dir="{_WRITE_DEGREES[maze.heading]}"/>\n</Grid>\n'
    )
    return "\n".join(lines) + "\n", grid
