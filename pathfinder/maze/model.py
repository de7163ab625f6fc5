"""The in-memory maze: the ground truth the simulator builds its arena from.

Walls are stored once per grid line, not once per cell side, so two
neighbouring cells can never disagree about the wall between them; the file
parsers check the files for such disagreements before they build a ``Maze``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

from pathfinder.limits import maze_size_problem
from pathfinder.types import Cell, Heading, JSONDict


class MazeError(ValueError):
    """A maze file or maze description is unusable; the message says where and why."""


@dataclass(frozen=True)
class Maze:
    """A rectangular grid maze with a closed outer boundary.

    ``horizontal[y][x]`` is the wall on grid line ``y`` below cell ``(x, y)``
    (so ``y`` runs ``0 … height``); ``vertical[y][x]`` is the wall on grid line
    ``x`` left of cell ``(x, y)`` (``x`` runs ``0 … width``).
    """

    width: int
    height: int
    horizontal: tuple[tuple[bool, ...], ...]
    vertical: tuple[tuple[bool, ...], ...]
    start: Cell = (0, 0)
    heading: Heading = Heading.N
    targets: tuple[Cell, ...] = ()
    name: str = "maze"
    _open_cache: dict[Cell, tuple[Cell, ...]] = field(
        default_factory=dict, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise MazeError(
                f"{self.name}: size must be at least 1 x 1, not {self.width} x {self.height}"
            )
        if len(self.horizontal) != self.height + 1 or any(
            len(row) != self.width for row in self.horizontal
        ):
            raise MazeError(f"{self.name}: horizontal wall grid has the wrong shape")
        if len(self.vertical) != self.height or any(
            len(row) != self.width + 1 for row in self.vertical
        ):
            raise MazeError(f"{self.name}: vertical wall grid has the wrong shape")
        for cell in (self.start, *self.targets):
            if not self.contains(cell):
                raise MazeError(
                    f"{self.name}: cell {cell} lies outside the {self.width} x {self.height} maze"
                )

    # -- construction -----------------------------------------------------

    @classmethod
    def from_walls(
        cls,
        width: int,
        height: int,
        walls: Iterable[tuple[Cell, Heading]],
        *,
        start: Cell = (0, 0),
        heading: Heading = Heading.N,
        targets: Iterable[Cell] = (),
        name: str = "maze",
    ) -> Maze:
        """Build a maze from cell sides; the outer boundary is always closed."""
        problem = maze_size_problem(width, height, name)
        if problem:
            raise MazeError(problem)
        horizontal = [[y in (0, height) for _ in range(width)] for y in range(height + 1)]
        vertical = [[x in (0, width) for x in range(width + 1)] for _ in range(height)]
        for (x, y), side in walls:
            if side is Heading.N:
                horizontal[y + 1][x] = True
            elif side is Heading.S:
                horizontal[y][x] = True
            elif side is Heading.E:
                vertical[y][x + 1] = True
            else:
                vertical[y][x] = True
        return cls(
            width,
            height,
            tuple(tuple(r) for r in horizontal),
            tuple(tuple(r) for r in vertical),
            start=start,
            heading=heading,
            targets=tuple(sorted(set(targets))),
            name=name,
        )

    # -- queries ----------------------------------------------------------

    def contains(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.width and 0 <= cell[1] < self.height

    def cells(self) -> Iterator[Cell]:
        for y in range(self.height):
            for x in range(self.width):
                yield (x, y)

    def has_wall(self, cell: Cell, side: Heading) -> bool:
        x, y = cell
        if side is Heading.N:
            return self.horizontal[y + 1][x]
        if side is Heading.S:
            return self.horizontal[y][x]
        if side is Heading.E:
            return self.vertical[y][x + 1]
        return self.vertical[y][x]

    def open_neighbours(self, cell: Cell) -> tuple[Cell, ...]:
        cached = self._open_cache.get(cell)
        if cached is None:
            cached = tuple(h.step(cell) for h in Heading if not self.has_wall(cell, h))
            self._open_cache[cell] = cached
        return cached

    def distances_from(self, sources: Iterable[Cell]) -> dict[Cell, int]:
        """Breadth-first cell-to-cell distances from the nearest of ``sources``."""
        dist: dict[Cell, int] = {}
        queue: deque[Cell] = deque()
        for s in sources:
            dist[s] = 0
            queue.append(s)
        while queue:
            cell = queue.popleft()
            for n in self.open_neighbours(cell):
                if n not in dist:
                    dist[n] = dist[cell] + 1
                    queue.append(n)
        return dist

    def shortest_return_length(self) -> int | None:
        """True shortest number of moves from the target area to the start, or None."""
        if not self.targets:
            return None
        return self.distances_from(self.targets).get(self.start)

    # -- output -----------------------------------------------------------

    def to_json(self) -> JSONDict:
        """The ``pathfinder maze --json`` document (see docs/maze-formats.md)."""
        return {
            "width": self.width,
            "height": self.height,
            "start": list(self.start),
            "heading": self.heading.name,
            "targets": [list(t) for t in self.targets],
            "cells": [
                {
                    "x": x,
                    "y": y,
                    **{h.name: "occupied" if self.has_wall((x, y), h) else "free" for h in Heading},
                }
                for (x, y) in self.cells()
            ],
        }

    def to_text(self) -> str:
        """The classic micromouse text format, so a maze can be written back to a file."""
        lines: list[str] = []
        for y in range(self.height, -1, -1):
            row = "o"
            for x in range(self.width):
                row += ("---" if self.horizontal[y][x] else "   ") + "o"
            lines.append(row)
            if y == 0:
                break
            cy = y - 1
            row = ""
            for x in range(self.width + 1):
                row += "|" if self.vertical[cy][x] else " "
                if x < self.width:
                    row += f" {self._text_mark((x, cy))} "
            lines.append(row.rstrip())
        return "\n".join(lines) + "\n"

    def _text_mark(self, cell: Cell) -> str:
        """``S``, ``G`` or blank; a start at ``(0, 0)`` inside the goal is written ``G``.

        The text format has one mark per cell and an unmarked start means
        ``(0, 0)``, so that case survives a round trip; a start elsewhere inside
        the goal area cannot be written and keeps ``S``.
        """
        in_goal = cell in self.targets
        if cell == self.start and not (in_goal and cell == (0, 0)):
            return "S"
        return "G" if in_goal else " "
