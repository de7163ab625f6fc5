"""The paper's ASCII map: fields and the connections between them.

``S`` start, ``F`` finish (target), ``R`` the robot (elsewhere), ``O`` free
field, ``X`` occupied field,
``-`` / ``|`` free connection, ``x`` occupied connection, ``?`` undefined
connection.  Unknown fields are blank.  North is up; one character per field
and one per connection, so a W x H grid prints as (2W+1) x (2H+1) characters.
"""

from __future__ import annotations

from collections.abc import Callable, Collection

from pathfinder.types import Cell, EdgeState, Heading

EdgeFn = Callable[[Cell, Heading], EdgeState]
CellFn = Callable[[Cell], EdgeState]


def ascii_map(
    width: int,
    height: int,
    edge: EdgeFn,
    cell_state: CellFn,
    start: Cell | None,
    targets: Collection[Cell] = (),
    robot: Cell | None = None,
) -> str:
    rows = [[" "] * (2 * width + 1) for _ in range(2 * height + 1)]

    def row_of(y: int) -> int:
        return 2 * (height - 1 - y) + 1

    for y in range(height):
        for x in range(width):
            cell = (x, y)
            r, c = row_of(y), 2 * x + 1
            state = cell_state(cell)
            if cell == start:
                char = "S"
            elif cell in targets:
                char = "F"
            elif cell == robot:
                char = "R"
            elif state is EdgeState.FREE:
                char = "O"
            elif state is EdgeState.OCCUPIED:
                char = "X"
            else:
                char = " "
            rows[r][c] = char
            known = state is not EdgeState.UNDEFINED
            for side, (dr, dc) in (
                (Heading.N, (-1, 0)),
                (Heading.S, (1, 0)),
                (Heading.E, (0, 1)),
                (Heading.W, (0, -1)),
            ):
                e = edge(cell, side)
                if e is EdgeState.FREE:
                    ch = "|" if side in (Heading.N, Heading.S) else "-"
                elif e is EdgeState.OCCUPIED:
                    ch = "x"
                else:
                    ch = "?" if known else None
                if ch is not None and (ch != "?" or rows[r + dr][c + dc] == " "):
                    rows[r + dr][c + dc] = ch
    return "\n".join("".join(r).rstrip() for r in rows) + "\n"
