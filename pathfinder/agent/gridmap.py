"""The agent's map: fields (cells) and connections, each FREE, UNDEFINED or OCCUPIED.

Unlike the paper's 128-field array the map is a full grid of any size; like
the paper, adding something that exists updates it.  Connections are stored
once per grid line, so the two cells on either side of a wall always agree.
Each connection remembers how it was seen (its confidence): a direct look
with the front sensor overrides a glance from the side sensors, never the
other way round.
"""

from __future__ import annotations

from collections.abc import Iterator

from pathfinder.maze.model import Maze
from pathfinder.types import Cell, EdgeState, Heading, JSONDict

_F, _U, _O = EdgeState.FREE, EdgeState.UNDEFINED, EdgeState.OCCUPIED
_N, _S, _E = Heading.N, Heading.S, Heading.E
_HEADINGS = tuple(Heading)  # N, E, S, W: iterating the enum class itself is slower


class GridMap:
    """What the robot knows.  ``version`` increases on every change."""

    def __init__(self, width: int, height: int, start: Cell) -> None:
        if width < 1 or height < 1:
            raise ValueError("a map needs at least one cell")
        self.width = width
        self.height = height
        self.start = start
        self.targets: set[Cell] = set()
        self.version = 0
        self.changed: set[Cell] = set()  # cells whose JSON changed; the viewer's delta drains it
        self._cells = [[_U] * width for _ in range(height)]
        # horizontal[y][x]: grid line y, below cell (x, y); vertical[y][x]: line x, left of (x, y)
        self._h = [
            [_O if y in (0, height) else _U for _ in range(width)] for y in range(height + 1)
        ]
        self._v = [[_O if x in (0, width) else _U for x in range(width + 1)] for _ in range(height)]
        self._hc = [
            [99 if y in (0, height) else 0 for _ in range(width)] for y in range(height + 1)
        ]
        self._vc = [[99 if x in (0, width) else 0 for x in range(width + 1)] for _ in range(height)]
        self.visit(start)

    # -- queries -------------------------------------------------------------

    def contains(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.width and 0 <= cell[1] < self.height

    def cells(self) -> Iterator[Cell]:
        for y in range(self.height):
            for x in range(self.width):
                yield (x, y)

    def cell_state(self, cell: Cell) -> EdgeState:
        return self._cells[cell[1]][cell[0]]

    def connection(self, cell: Cell, side: Heading) -> EdgeState:
        # The hottest query of the agent (rays, planner, survey): _slot inlined.
        x, y = cell
        if side is _N:
            return self._h[y + 1][x]
        if side is _S:
            return self._h[y][x]
        if side is _E:
            return self._v[y][x + 1]
        return self._v[y][x]

    def confidence(self, cell: Cell, side: Heading) -> int:
        x, y = cell  # _slot inlined, as in ``connection`` (the survey asks every cycle)
        if side is _N:
            return self._hc[y + 1][x]
        if side is _S:
            return self._hc[y][x]
        if side is _E:
            return self._vc[y][x + 1]
        return self._vc[y][x]

    def undefined_sides(self, cell: Cell) -> list[Heading]:
        connection = self.connection
        return [h for h in _HEADINGS if connection(cell, h) is _U]

    def passable(
        self, cell: Cell, side: Heading, optimistic: bool = False, doubt_below: int = 0
    ) -> bool:
        """Open as known; or, ``optimistic``, possibly open: unknown, or a wall seen with a
        confidence below ``doubt_below`` (a glance that might have been wrong)."""
        state = self.connection(cell, side)
        if state is _F or (optimistic and state is _U):
            return True
        return optimistic and state is _O and self.confidence(cell, side) < doubt_below

    def doubtful(self, cell: Cell, side: Heading, below: int) -> bool:
        """A wall, but seen only with a confidence below ``below``."""
        return self.connection(cell, side) is _O and self.confidence(cell, side) < below

    def visited(self) -> list[Cell]:
        return [c for c in self.cells() if self.cell_state(c) is _F]

    # -- updates -------------------------------------------------------------

    def visit(self, cell: Cell) -> bool:
        """The robot stood in ``cell``: the field is FREE."""
        if self._cells[cell[1]][cell[0]] is _F:
            return False
        self._cells[cell[1]][cell[0]] = _F
        self.version += 1
        self.changed.add(cell)
        return True

    def set_connection(
        self, cell: Cell, side: Heading, state: EdgeState, confidence: int = 1
    ) -> bool:
        """Record a sighting; returns True when the map changed.

        A sighting only replaces one of lower confidence, so a doubtful
        glance never undoes a careful look.
        """
        grid, (i, j) = self._slot(cell, side)
        states, confs = (self._h, self._hc) if grid == "h" else (self._v, self._vc)
        if confidence < confs[i][j] or (states[i][j] is state and confidence == confs[i][j]):
            return False
        changed = states[i][j] is not state
        states[i][j] = state
        confs[i][j] = confidence
        if changed:
            self.version += 1
            self.changed.add(cell)
            neighbour = side.step(cell)
            if self.contains(neighbour):
                self.changed.add(neighbour)
        return changed

    def mark_target(self, cell: Cell) -> None:
        if cell not in self.targets:
            self.targets.add(cell)
            self.version += 1
            self.changed.add(cell)

    def _slot(self, cell: Cell, side: Heading) -> tuple[str, tuple[int, int]]:
        x, y = cell
        if side is Heading.N:
            return "h", (y + 1, x)
        if side is Heading.S:
            return "h", (y, x)
        if side is Heading.E:
            return "v", (y, x + 1)
        return "v", (y, x)

    # -- comparison with the truth --------------------------------------------

    def errors_against(self, maze: Maze) -> list[str]:
        """Every known connection that disagrees with the true maze (for tests and benches)."""
        errors = []
        for cell in self.cells():
            for side in (Heading.N, Heading.E):
                state = self.connection(cell, side)
                if state is _U:
                    continue
                wall = maze.has_wall(cell, side)
                if (state is _O) != wall:
                    what = (
                        "a wall where there is none"
                        if state is _O
                        else "an opening where there is a wall"
                    )
                    errors.append(f"{cell} {side.name}: {what}")
        return errors

    def cell_json(self, cell: Cell) -> JSONDict:
        x, y = cell
        return {
            "x": x,
            "y": y,
            "state": self.cell_state(cell).value,
            **{h.name: self.connection(cell, h).value for h in Heading},
        }

    def to_json(self) -> JSONDict:
        return {
            "width": self.width,
            "height": self.height,
            "start": list(self.start),
            "targets": [list(t) for t in sorted(self.targets)],
            "cells": [
                {
                    "x": x,
                    "y": y,
                    "state": self.cell_state((x, y)).value,
                    **{h.name: self.connection((x, y), h).value for h in Heading},
                }
                for (x, y) in self.cells()
            ],
        }
