"""The agent's map: fields (cells) and connections, each FREE, UNDEFINED or OCCUPIED.

Unlike the paper's 128-field array the map is a full grid of any size; like
the paper, adding something that exists updates it.  Connections are stored
once per grid line, so the two cells on either side of a wall always agree.
Each connection remembers how it was seen (its confidence): a direct look
with the front sensor overrides a glance from the side sensors, never the
other way round.

A map in the start frame (see ``pathfinder.arena``) is the (2W-1) x (2H-1)
grid around the start and knows the arena is only W x H: a cell that no
placement of a W x H arena around the visited cells could contain is outside
(``contains`` is false), and the line between such a cell and a possible one
is the arena's outer wall.  So the planner, the proof and exploration all stop
at what the arena can still be, exactly as they stop at the known outer walls
of an arena-frame map.  Only visited cells pin the extent: the robot stood
there, while a sighting of an opening could be wrong.
"""

from __future__ import annotations

from collections.abc import Iterator

from pathfinder.arena import Arena
from pathfinder.maze.model import Maze
from pathfinder.types import Cell, EdgeState, Heading, JSONDict

_F, _U, _O = EdgeState.FREE, EdgeState.UNDEFINED, EdgeState.OCCUPIED
_N, _S, _E = Heading.N, Heading.S, Heading.E
_HEADINGS = tuple(Heading)  # N, E, S, W: iterating the enum class itself is slower
_OUTER = OUTER = 99  # the confidence of an outer wall: certain, no sighting overrides it
DRIVEN = 3  # a connection the robot drove through: as sure as a front look, no glance undoes it


class GridMap:
    """What the robot knows.  ``version`` increases on every change."""

    def __init__(
        self, width: int, height: int, start: Cell, extent: tuple[int, int] | None = None
    ) -> None:
        if width < 1 or height < 1:
            raise ValueError("a map needs at least one cell")
        self.width = width
        self.height = height
        self.start = start
        self.extent = extent  # the arena's W x H when it may lie anywhere on this grid
        # The cells the arena can still cover, inclusive: all of the grid until visits pin it.
        self._x0, self._y0, self._x1, self._y1 = 0, 0, width - 1, height - 1
        self._seen = (start[0], start[1], start[0], start[1])  # visited cells' bounding box
        self.targets: set[Cell] = set()
        self.version = 0
        self.changed: set[Cell] = set()  # cells whose JSON changed; the viewer's delta drains it
        # Cells an obstacle (not a wall) stands in, until when: routes avoid them for a while.
        self._blocked: dict[Cell, float] = {}
        self._blocked_since: dict[Cell, float] = {}  # when the obstacle there was seen
        self._times_blocked: dict[Cell, int] = {}  # kept after a block lifts: see block_count
        self.ignore_blocks = False  # set while a proof compares routes: obstacles prove nothing
        # Walls read while company was near (see ``doubt``), by grid line, and since when.
        self._doubted: dict[tuple[Cell, Heading], float] = {}
        self._cells = [[_U] * width for _ in range(height)]
        # horizontal[y][x]: grid line y, below cell (x, y); vertical[y][x]: line x, left of (x, y)
        self._h = [
            [_O if y in (0, height) else _U for _ in range(width)] for y in range(height + 1)
        ]
        self._v = [[_O if x in (0, width) else _U for x in range(width + 1)] for _ in range(height)]
        self._hc = [
            [_OUTER if y in (0, height) else 0 for _ in range(width)] for y in range(height + 1)
        ]
        self._vc = [
            [_OUTER if x in (0, width) else 0 for x in range(width + 1)] for _ in range(height)
        ]
        self.visit(start)

    # -- queries -------------------------------------------------------------

    def contains(self, cell: Cell) -> bool:
        """On the grid and, in the start frame, inside some placement the arena can still have."""
        return self._x0 <= cell[0] <= self._x1 and self._y0 <= cell[1] <= self._y1

    def cells(self) -> Iterator[Cell]:
        """Every cell the arena can still cover (the whole grid in the arena frame)."""
        for y in range(self._y0, self._y1 + 1):
            for x in range(self._x0, self._x1 + 1):
                yield (x, y)

    def grid_cells(self) -> Iterator[Cell]:
        """Every cell of the grid, possible or not."""
        for y in range(self.height):
            for x in range(self.width):
                yield (x, y)

    @property
    def possible(self) -> tuple[Cell, Cell]:
        """South-west and north-east cells of what the arena can still cover."""
        return (self._x0, self._y0), (self._x1, self._y1)

    @property
    def known_extent(self) -> tuple[Cell, Cell]:
        """South-west and north-east cells of the visited cells' bounding box."""
        x0, y0, x1, y1 = self._seen
        return (x0, y0), (x1, y1)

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

    @property
    def line_states(self) -> tuple[list[list[EdgeState]], list[list[EdgeState]]]:
        """Every connection's state by grid line: ``(horizontal, vertical)``, read only.

        ``horizontal[y][x]`` is line y below cell (x, y), ``vertical[y][x]`` line x
        left of it (what ``connection`` reads).  For the localiser's ray walk,
        which asks once per line it crosses: indexing beats a call per crossing.
        """
        return self._h, self._v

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
        if self._blocked and not self.ignore_blocks and side.step(cell) in self._blocked:
            return False  # an obstacle stands there for now: not a wall, but no way either
        if state is _F or (optimistic and state is _U):
            return True
        return (
            optimistic
            and state is _O
            and (self.confidence(cell, side) < doubt_below or self.doubted(cell, side))
        )

    def doubtful(self, cell: Cell, side: Heading, below: int) -> bool:
        """A wall, but seen only with a confidence below ``below``, or read with company near."""
        return self.connection(cell, side) is _O and (
            self.confidence(cell, side) < below or self.doubted(cell, side)
        )

    # -- walls read with company near: doubtful until looked at again ------------

    def doubt(self, cell: Cell, side: Heading, since: float) -> None:
        """The wall on ``side`` of ``cell`` was read while company was near: it may be a robot.

        It stays a wall for driving, but every proof and the last look before
        "target not found" count it as possibly open, so it is looked at again
        whenever it decides a route; only a later look confirms it (``confirm``).
        """
        if self.connection(cell, side) is _O:
            self._doubted.setdefault(_line(cell, side), since)

    def doubt_later(self, cell: Cell, side: Heading, since: float) -> bool:
        """A wall read a while ago is doubted now (something was seen near it since): as
        ``doubt``, and the map's JSON of both cells changes with it."""
        if self.connection(cell, side) is not _O or self.doubted(cell, side):
            return False
        if self.confidence(cell, side) >= _OUTER:
            return False  # the arena's outer wall, known now: no robot stands in it
        self._doubted[_line(cell, side)] = since
        self.version += 1
        self.changed.add(cell)
        neighbour = side.step(cell)
        if self.contains(neighbour):
            self.changed.add(neighbour)
        return True

    def doubted(self, cell: Cell, side: Heading) -> bool:
        return bool(self._doubted) and _line(cell, side) in self._doubted

    def known(self, cell: Cell, side: Heading) -> EdgeState:
        """The connection as the map holds it known: a doubted wall is undecided.

        Every wall vote a doubted side has came while another robot was seen near its
        line, so the map does not hold it as a wall: driving keeps off it (as off an
        obstacle, ``connection`` still reads it a wall), every proof counts it as possibly
        open, and only a look with nothing near (``confirm``) makes it a wall.  What the
        map reports (``cell_json``) and is checked against (``errors_against``) is this.
        On the real simulator every phantom wall of the last stop's two tries was such a
        side, left doubted to the end: it lay off every route, and the return was proven
        without it.
        """
        state = self.connection(cell, side)
        if state is _O and self._doubted and _line(cell, side) in self._doubted:
            return _U
        return state

    def doubted_since(self, cell: Cell, side: Heading) -> float | None:
        return self._doubted.get(_line(cell, side)) if self._doubted else None

    def confirm(self, cell: Cell, side: Heading) -> bool:
        """A later look read the doubted wall as a wall again, with nothing near: it is one."""
        if self._doubted.pop(_line(cell, side), None) is None:
            return False
        self.version += 1
        self.changed.add(cell)
        neighbour = side.step(cell)
        if self.contains(neighbour):  # its JSON lists the same line from the other side
            self.changed.add(neighbour)
        return True

    @property
    def doubted_walls(self) -> list[tuple[Cell, Heading]]:
        return list(self._doubted)

    # -- obstacles: blocked for a while, never closed ---------------------------

    @property
    def blocked(self) -> dict[Cell, float]:
        """Cells an obstacle was found in, and until when (agent seconds) routes avoid them."""
        return self._blocked

    def is_blocked(self, cell: Cell) -> bool:
        return cell in self._blocked

    def block_count(self, cell: Cell) -> int:
        """How many times an obstacle was found in ``cell`` so far this run.

        Something found there try after try is not about to move (a robot that
        is home stays where it stopped, in both simulators): the agent blocks
        such a cell for longer each time, without ever making it a wall.
        """
        return self._times_blocked.get(cell, 0)

    def block(self, cell: Cell, until: float, since: float | None = None) -> bool:
        """An obstacle holds ``cell`` (seen at ``since``): routes avoid it until ``until``.
        Walls are untouched."""
        if not self.contains(cell):
            return False
        known = self._blocked.get(cell)
        if known is None:
            self._times_blocked[cell] = self._times_blocked.get(cell, 0) + 1
        self._blocked[cell] = until if known is None else max(known, until)
        self._blocked_since[cell] = since if since is not None else until
        if known is None:
            self.version += 1
            self.changed.add(cell)
        return known is None

    def blocked_since(self, cell: Cell) -> float | None:
        """When the obstacle of a blocked cell was seen, None if the cell is not blocked."""
        return self._blocked_since.get(cell) if cell in self._blocked else None

    def unblock(self, cell: Cell) -> bool:
        if self._blocked.pop(cell, None) is None:
            return False
        self._blocked_since.pop(cell, None)
        self.version += 1
        self.changed.add(cell)
        return True

    def expire_blocks(self, now: float) -> bool:
        """Lift every block whose time is up; True if any was."""
        done = [c for c, until in self._blocked.items() if until <= now]
        for cell in done:
            self.unblock(cell)
        return bool(done)

    def lift_blocks_seen_before(self, before: float) -> bool:
        """Lift every block whose obstacle was seen at or before ``before``; True if any was.

        For a robot with nothing else to do: a block made long (what stood there was
        found there again and again) keeps it waiting while the thing may have gone.
        """
        done = [c for c, since in self._blocked_since.items() if since <= before]
        for cell in done:
            self.unblock(cell)
        return bool(done)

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
        if self.extent is not None:
            self._pin(cell)
        return True

    def _pin(self, cell: Cell) -> None:
        """A visit may narrow where the arena can lie; the lines it narrows to are outer walls.

        A visit to a cell already ruled out (a pose gone wrong: the agent only
        enters cells the map contains) narrows nothing, so the map stays whole.
        """
        if not self.contains(cell):
            return
        x, y = cell
        sx0, sy0, sx1, sy1 = self._seen
        sx0, sy0, sx1, sy1 = min(sx0, x), min(sy0, y), max(sx1, x), max(sy1, y)
        self._seen = (sx0, sy0, sx1, sy1)
        w, h = self.extent  # type: ignore[misc]  # only called with an extent
        bounds = (
            max(self._x0, sx1 - w + 1),
            max(self._y0, sy1 - h + 1),
            min(self._x1, sx0 + w - 1),
            min(self._y1, sy0 + h - 1),
        )
        if bounds == (self._x0, self._y0, self._x1, self._y1):
            return
        self._x0, self._y0, self._x1, self._y1 = bounds
        x0, y0, x1, y1 = bounds
        for yy in range(y0, y1 + 1):
            self._seal((x0, yy), Heading.W)
            self._seal((x1, yy), Heading.E)
        for xx in range(x0, x1 + 1):
            self._seal((xx, y0), Heading.S)
            self._seal((xx, y1), Heading.N)

    def _seal(self, cell: Cell, side: Heading) -> None:
        grid, (i, j) = self._slot(cell, side)
        states, confs = (self._h, self._hc) if grid == "h" else (self._v, self._vc)
        if states[i][j] is _O and confs[i][j] >= _OUTER:
            return
        states[i][j] = _O
        confs[i][j] = _OUTER
        self.version += 1
        self.changed.add(cell)
        # the cell beyond shares the side: a map delta must carry it too (it is on the
        # grid, though no longer a cell the arena can have)
        nx, ny = side.step(cell)
        if 0 <= nx < self.width and 0 <= ny < self.height:
            self.changed.add((nx, ny))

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
        if changed and self._doubted and state is not _O:
            self._doubted.pop(_line(cell, side), None)  # no wall there now: nothing to doubt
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

    # -- frames ----------------------------------------------------------------

    @classmethod
    def for_arena(cls, arena: Arena) -> GridMap:
        """The empty map the agent starts an ``arena`` with."""
        return cls(arena.width, arena.height, arena.start, arena.extent)

    @property
    def frame(self) -> str:
        return "arena" if self.extent is None else "start"

    def report(self, cell: Cell) -> Cell:
        """A grid cell in the frame's coordinates (the start frame: relative to the start)."""
        if self.extent is None:
            return cell
        return (cell[0] - self.start[0], cell[1] - self.start[1])

    # -- comparison with the truth --------------------------------------------

    def errors_against(self, maze: Maze, shift: Cell = (0, 0)) -> list[str]:
        """Every known connection that disagrees with the true maze (for tests and benches).

        ``shift`` is this grid's cell minus the maze's (a start-frame map's start
        minus the maze's start).  Each true cell is checked north and east, and
        the outer row and column south and west too: a start-frame map does not
        know where the outer walls are.
        """
        errors = []
        dx, dy = shift
        for y in range(maze.height):
            for x in range(maze.width):
                cell = (x + dx, y + dy)
                sides = [Heading.N, Heading.E]
                if y == 0:
                    sides.append(Heading.S)
                if x == 0:
                    sides.append(Heading.W)
                for side in sides:
                    state = self.known(cell, side)
                    if state is _U:
                        continue
                    wall = maze.has_wall((x, y), side)
                    if (state is _O) != wall:
                        what = (
                            "a wall where there is none"
                            if state is _O
                            else "an opening where there is a wall"
                        )
                        errors.append(f"{self.report(cell)} {side.name}: {what}")
        return errors

    def cell_json(self, cell: Cell) -> JSONDict:
        x, y = self.report(cell)
        doc: JSONDict = {
            "x": x,
            "y": y,
            "state": self.cell_state(cell).value,
            **{h.name: self.known(cell, h).value for h in Heading},
        }
        if self._doubted:
            doubted = [h.name for h in Heading if self.doubted(cell, h)]
            if doubted:  # walls read with company near: maybe a robot, looked at again
                doc["doubted"] = doubted
        until = self._blocked.get(cell)
        if until is not None:  # an obstacle, not a wall: routes avoid it for now
            since = self._blocked_since.get(cell, until)
            doc["blocked"] = {"since": round(since, 2), "until": round(until, 2)}
        return doc

    def to_json(self) -> JSONDict:
        """The map in its frame's coordinates.

        An arena-frame map lists every cell; a start-frame one the visited
        cells' bounding box (what is known), from ``origin`` (its south-west
        cell, relative to the start) row by row, with the arena's ``extent``
        and the cells it can still cover (``possible``).
        """
        if self.extent is None:
            (x0, y0), (x1, y1) = (0, 0), (self.width - 1, self.height - 1)
        else:
            (x0, y0), (x1, y1) = self.known_extent
        doc: JSONDict = {
            "frame": self.frame,
            "width": x1 - x0 + 1,
            "height": y1 - y0 + 1,
            "origin": list(self.report((x0, y0))),
            "start": list(self.report(self.start)),
            "targets": [list(self.report(t)) for t in sorted(self.targets)],
        }
        if self.extent is not None:
            low, high = self.possible
            doc["extent"] = list(self.extent)
            doc["possible"] = [list(self.report(low)), list(self.report(high))]
        doc["cells"] = [
            self.cell_json((x, y)) for y in range(y0, y1 + 1) for x in range(x0, x1 + 1)
        ]
        return doc


def _line(cell: Cell, side: Heading) -> tuple[Cell, Heading]:
    """One key per grid line segment, whichever of its two cells it is named from."""
    if side is Heading.S or side is Heading.W:
        return side.step(cell), side.opposite
    return cell, side


line_key = _line
