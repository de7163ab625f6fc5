"""Reader for the classic micromouse text maze format (see docs/maze-formats.md).

The format has no redundancy a parser could cross-check (each wall is one
character), so a typo silently makes a different maze.  The reader is therefore
strict about shape: every character must sit where the grammar allows it, and
an error names the file, the 1-based line and column, and what was expected.
"""

from __future__ import annotations

from pathfinder.limits import maze_size_problem
from pathfinder.maze.model import Maze, MazeError
from pathfinder.types import Cell, Heading

POSTS = frozenset("o+")
WALL_SEGMENT = "---"
OPEN_SEGMENT = "   "
START_MARK = "S"
GOAL_MARK = "G"
CELL_PITCH = 4  # characters per cell horizontally: a post column plus three


def parse_text(text: str, *, source: str, name: str, require_target: bool = True) -> Maze:
    """Build a ``Maze`` from the text of a micromouse maze file.

    ``source`` is how errors name the file; ``require_target`` is False only for
    callers that merely display a maze, since a run without a goal is pointless.
    """
    lines = _lines(text, source)
    width = _width(lines[0], source)
    height = (len(lines) - 1) // 2
    problem = maze_size_problem(width, height, source)
    if problem:
        raise MazeError(problem)
    size = CELL_PITCH * width + 1
    walls: list[tuple[Cell, Heading]] = []
    starts: list[tuple[Cell, int]] = []
    goals: list[Cell] = []
    for index, raw in enumerate(lines):
        number = index + 1
        if len(raw) > size:
            raise MazeError(
                f"{source}, line {number}: {len(raw)} characters, but line 1 makes the maze "
                f"{width} cells wide, so lines have at most {size}"
            )
        line = raw.ljust(size)
        if index % 2 == 0:
            y = height - index // 2  # the grid line below row y
            for x in _post_line(line, len(raw), width, source, number):
                walls.append(((x, y), Heading.S) if y < height else ((x, y - 1), Heading.N))
        else:
            y = height - 1 - index // 2
            for x, char in _cell_line(line, width, source, number):
                if char == "|":
                    walls.append(((x, y), Heading.W) if x < width else ((x - 1, y), Heading.E))
                elif char == START_MARK:
                    starts.append(((x, y), number))
                elif char == GOAL_MARK:
                    goals.append((x, y))
    if len(lines) % 2 == 0:
        raise MazeError(
            f"{source}, line {len(lines)}: the file ends inside a row of cells; it looks "
            f"truncated (the last line must be the south wall, a line of posts)"
        )
    _check_boundary(lines, width, height, source)
    if len(starts) > 1:
        raise MazeError(
            f"{source}, line {starts[1][1]}: a second start 'S' at cell {starts[1][0]} "
            f"(the first is at {starts[0][0]} on line {starts[0][1]}); a maze has one start"
        )
    if require_target and not goals:
        raise MazeError(
            f"{source}: no goal cell; mark the target area with 'G' in the centre of its cells"
        )
    return Maze.from_walls(
        width,
        height,
        walls,
        start=starts[0][0] if starts else (0, 0),
        heading=Heading.N,
        targets=goals,
        name=name,
    )


def _lines(text: str, source: str) -> list[str]:
    """Split into lines, forgiving what editors add: a BOM, CRLF, trailing blanks."""
    lines = [line.rstrip() for line in text.removeprefix("\ufeff").splitlines()]
    while lines and not lines[-1]:
        lines.pop()
    if not lines:
        raise MazeError(f"{source}: the file is empty; a maze file has at least 3 lines")
    if len(lines) < 3:
        raise MazeError(
            f"{source}, line {len(lines)}: the file ends after {len(lines)} line(s); a maze "
            f"file has 2·H+1 lines (at least 3), so it looks truncated"
        )
    return lines


def _width(first: str, source: str) -> int:
    if len(first) < CELL_PITCH + 1 or (len(first) - 1) % CELL_PITCH:
        raise MazeError(
            f"{source}, line 1: the north wall line is {len(first)} characters long; it must "
            f"be 4·W+1 characters ('o---o---o' for W = 2) to give the maze width"
        )
    return (len(first) - 1) // CELL_PITCH


def _post_line(line: str, length: int, width: int, source: str, number: int) -> list[int]:
    """The ``x`` of each wall segment on a line of posts (``length`` before padding)."""
    walls = []
    for column in range(0, len(line), CELL_PITCH):
        if column >= length:
            raise MazeError(
                f"{source}, line {number}: the line stops at column {length}, before the post "
                f"due at column {column + 1}; the file looks truncated or misaligned"
            )
        if line[column] not in POSTS:
            raise MazeError(
                f"{source}, line {number}, column {column + 1}: expected a post ('o' or '+') "
                f"but found {line[column]!r}; every 4th character of this line is a post"
            )
    for x in range(width):
        segment = line[CELL_PITCH * x + 1 : CELL_PITCH * x + CELL_PITCH]
        if segment == WALL_SEGMENT:
            walls.append(x)
        elif segment != OPEN_SEGMENT:
            first = CELL_PITCH * x + 2
            raise MazeError(
                f"{source}, line {number}, columns {first}-{first + 2}: {segment!r} is neither "
                f"a wall ('---') nor an opening ('   ')"
            )
    return walls


def _cell_line(line: str, width: int, source: str, number: int) -> list[tuple[int, str]]:
    """``(x, char)`` for each wall (``x`` = grid line) and each mark (``x`` = cell)."""
    found = []
    for column, char in enumerate(line):
        x, offset = divmod(column, CELL_PITCH)
        if offset == 0:
            allowed = "| "
        elif offset == 2:
            allowed = f" {START_MARK}{GOAL_MARK}"
        else:
            allowed = " "
        if char not in allowed:
            where = {0: "a wall column ('|' or ' ')", 2: "a cell centre (' ', 'S' or 'G')"}
            raise MazeError(
                f"{source}, line {number}, column {column + 1}: unexpected {char!r} in "
                f"{where.get(offset, 'a cell (only spaces)')}; is a line missing or doubled?"
            )
        if char != " ":
            found.append((x, char))
    return found


def _check_boundary(lines: list[str], width: int, height: int, source: str) -> None:
    for number, side, y in ((1, "north", height - 1), (len(lines), "south", 0)):
        line = lines[number - 1]
        for x in range(width):
            if line[CELL_PITCH * x + 1 : CELL_PITCH * x + CELL_PITCH] != WALL_SEGMENT:
                raise MazeError(
                    f"{source}, line {number}: the outer boundary is open on the {side} side "
                    f"of cell ({x}, {y})"
                )
    for index in range(1, len(lines), 2):
        line = lines[index].ljust(CELL_PITCH * width + 1)
        y = height - 1 - index // 2
        for side, column, x in (("west", 0, 0), ("east", CELL_PITCH * width, width - 1)):
            if line[column] != "|":
                raise MazeError(
                    f"{source}, line {index + 1}: the outer boundary is open on the {side} "
                    f"side of cell ({x}, {y})"
                )
