"""Shortest paths over the agent's map: home, to the nearest unexplored field, optimistic.

Dijkstra over (cell, heading) states, so a path's cost can include turns; with
no turn cost, turns still break ties, so among equally short routes the robot
takes the straightest.  ``optimistic`` counts UNDEFINED connections as open:
the micromouse proof that a route is the shortest is that its cost with
unknowns open equals its cost with unknowns closed.
"""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from enum import StrEnum

from pathfinder.agent.gridmap import GridMap
from pathfinder.types import Cell, EdgeState, Heading


class PathPurpose(StrEnum):
    """What a way on the blackboard is for: who drives it, and with which profile.

    The explorer drives its own way on (``EXPLORE``), so that it can extend it
    while moving; every other purpose is a path FollowPath drives.  Home and
    back to the target are known routes (``motion.known_route.purposes``).
    """

    NONE = ""  # no way set
    EXPLORE = "explore"  # the explorer's own way on, to the next field or the frontier
    CENTRE = "centre"  # to the centre of the cell the robot is in, before exploring on
    VERIFY = "verify"  # to a wall only glanced at, to look at it again
    PROVE = "prove"  # to a side the proof of the route home needs looked at
    TO_TARGET = "to target"  # back to the target, the route home proven
    HOME = "home"  # the route home

    @property
    def followed(self) -> bool:
        """Whether FollowPath drives a way with this purpose (the explorer drives its own)."""
        return self is not PathPurpose.EXPLORE and self is not PathPurpose.NONE


@dataclass(frozen=True)
class Path:
    cells: tuple[Cell, ...]  # from the source to the goal, both included
    cost: float
    turns: int

    @property
    def moves(self) -> int:
        return len(self.cells) - 1


def shortest_path(
    gmap: GridMap,
    sources: Iterable[Cell],
    is_goal: Callable[[Cell], bool],
    *,
    heading: Heading | None = None,
    optimistic: bool = False,
    turn_cost: float = 0.0,
    doubt_below: int = 0,
    goal_cost: Callable[[Cell, Heading | None], float] | None = None,
) -> Path | None:
    """Cheapest path from any source to any goal cell, or None if there is none.

    ``goal_cost`` adds what a goal still costs once reached with a heading (a
    turn to look at its unknown side): the cheapest goal is chosen with it.
    """
    counter = itertools.count()
    reached: set[tuple[Cell, Heading | None]] = set()  # goals whose cost has been added
    best: dict[tuple[Cell, Heading | None], tuple[float, int]] = {}
    parent: dict[tuple[Cell, Heading | None], tuple[Cell, Heading | None] | None] = {}
    queue: list[tuple[float, int, int, Cell, Heading | None]] = []
    for s in sources:
        key = (s, heading)
        best[key] = (0.0, 0)
        parent[key] = None
        heapq.heappush(queue, (0.0, 0, next(counter), s, heading))
    while queue:
        cost, turns, _, cell, h = heapq.heappop(queue)
        if best.get((cell, h), (float("inf"), 0)) < (cost, turns):
            continue
        if is_goal(cell):
            extra = 0.0 if goal_cost is None or (cell, h) in reached else goal_cost(cell, h)
            if extra <= 0:
                return _unwind(parent, (cell, h), cost, turns)
            reached.add((cell, h))  # popped again at its full cost; meanwhile search on
            best[(cell, h)] = (cost + extra, turns)
            heapq.heappush(queue, (cost + extra, turns, next(counter), cell, h))
        for side in Heading:
            if not gmap.passable(cell, side, optimistic, doubt_below):
                continue
            nxt = side.step(cell)
            if not gmap.contains(nxt):
                continue
            turned = 0 if h is None or h is side else (2 if h.opposite is side else 1)
            new = (cost + 1.0 + turn_cost * turned, turns + turned)
            key = (nxt, side)
            if key not in reached and new < best.get(key, (float("inf"), 0)):
                best[key] = new
                parent[key] = (cell, h)
                heapq.heappush(queue, (new[0], new[1], next(counter), nxt, side))
    return None


def _unwind(parent: dict, key: tuple, cost: float, turns: int) -> Path:
    cells: list[Cell] = []
    node = key
    while node is not None:
        cells.append(node[0])
        node = parent[node]
    cells.reverse()
    return Path(tuple(cells), cost, turns)


def path_between(
    gmap: GridMap,
    a: Cell,
    b: Cell | Iterable[Cell],
    *,
    heading: Heading | None = None,
    optimistic: bool = False,
    turn_cost: float = 0.0,
) -> Path | None:
    goals = {b} if isinstance(b, tuple) else set(b)
    return shortest_path(
        gmap, [a], goals.__contains__, heading=heading, optimistic=optimistic, turn_cost=turn_cost
    )


def path_home(
    gmap: GridMap, cell: Cell, *, heading: Heading | None = None, turn_cost: float = 0.0
) -> Path | None:
    """The shortest *known* way back to the start."""
    return path_between(gmap, cell, gmap.start, heading=heading, turn_cost=turn_cost)


def nearest_unexplored(
    gmap: GridMap,
    cell: Cell,
    *,
    heading: Heading | None = None,
    turn_cost: float = 0.0,
    exclude: Callable[[Cell], bool] | None = None,
) -> Path | None:
    """Path to the nearest visited field that still has an UNDEFINED connection."""

    def frontier(c: Cell) -> bool:
        if exclude is not None and exclude(c):
            return False
        return gmap.cell_state(c).value == "free" and bool(gmap.undefined_sides(c))

    return shortest_path(gmap, [cell], frontier, heading=heading, turn_cost=turn_cost)


@dataclass(frozen=True)
class Proof:
    """How far the known route between target and start is from provably shortest."""

    known: Path | None
    optimistic: Path | None

    @property
    def proven(self) -> bool:
        return (
            self.known is not None
            and self.optimistic is not None
            and self.known.cost <= self.optimistic.cost + 1e-9
        )


def prove_route(
    gmap: GridMap, targets: Iterable[Cell], *, turn_cost: float = 0.0, doubt_below: int = 0
) -> Proof:
    """Compare the route home from the target area with unknowns closed and open.

    With ``doubt_below``, walls seen with less confidence count as possibly
    open too, so a proof never rests on a glance that might have been wrong.
    """
    sources = list(targets)
    home = gmap.start.__eq__
    search = shortest_path if turn_cost else _breadth_first  # cells only: a plain BFS suffices
    # Only walls prove a route shortest: an obstacle standing on it for now does not count.
    blocks, gmap.ignore_blocks = gmap.ignore_blocks, True
    try:
        known = search(gmap, sources, home)
        optimistic = search(gmap, sources, home, optimistic=True, doubt_below=doubt_below)
    finally:
        gmap.ignore_blocks = blocks
    return Proof(known, optimistic)


def _breadth_first(
    gmap: GridMap,
    sources: Iterable[Cell],
    is_goal: Callable[[Cell], bool],
    *,
    optimistic: bool = False,
    doubt_below: int = 0,
) -> Path | None:
    """Fewest moves, no turn tie-break: what a proof compares, at a quarter of the states."""
    parent: dict[Cell, Cell | None] = {}
    queue: deque[Cell] = deque()
    for s in sources:
        parent[s] = None
        queue.append(s)
    while queue:
        cell = queue.popleft()
        if is_goal(cell):
            cells = [cell]
            while (prev := parent[cells[-1]]) is not None:
                cells.append(prev)
            cells.reverse()
            return Path(tuple(cells), float(len(cells) - 1), _turns(cells))
        for side in Heading:
            nxt = side.step(cell)
            if (
                nxt not in parent
                and gmap.passable(cell, side, optimistic, doubt_below)
                and gmap.contains(nxt)
            ):
                parent[nxt] = cell
                queue.append(nxt)
    return None


def _turns(cells: list[Cell]) -> int:
    headings = [Heading.between(a, b) for a, b in itertools.pairwise(cells)]
    return sum(1 for a, b in itertools.pairwise(headings) if a is not b)


def turning_cells(cells: Sequence[Cell]) -> list[Cell]:
    """A path's first cell, every cell it turns in, and its last: the points a route drives.

    A path that doubles back ends at the cell it turns round in (a U-turn is a
    stop and a turn on the spot; the rest is a route of its own).
    """
    if not cells:
        return []
    corners = [cells[0]]
    headings = [Heading.between(a, b) for a, b in itertools.pairwise(cells)]
    end = len(cells) - 1
    for i in range(1, end):
        if headings[i] is headings[i - 1].opposite:
            end = i
            break
        if headings[i] is not headings[i - 1]:
            corners.append(cells[i])
    if end > 0:
        corners.append(cells[end])
    return corners


def open_to_look(gmap: GridMap, cell: Cell) -> list[Heading]:
    """The unknown sides of ``cell`` worth a look now: not those an obstacle stands behind."""
    sides = gmap.undefined_sides(cell)
    if sides and gmap.blocked:
        return [h for h in sides if not gmap.is_blocked(h.step(cell))]
    return sides


def frontier(gmap: GridMap) -> Callable[[Cell], bool]:
    """The goal test for the nearest field with something left to explore."""

    def is_frontier(c: Cell) -> bool:
        if gmap.is_blocked(c):
            return False
        return gmap.cell_state(c) is EdgeState.UNDEFINED or bool(open_to_look(gmap, c))

    return is_frontier


def look_turns(gmap: GridMap, per_turn: float) -> Callable[[Cell, Heading | None], float]:
    """``shortest_path``'s goal cost for a frontier: the turns to face its nearest unknown side.

    A visited cell with an unknown side is explored by a stop and a front look,
    after a turn unless that side lies straight ahead; a cell never visited is
    entered on the move, its sides read on the way in.
    """

    def cost(c: Cell, h: Heading | None) -> float:
        if h is None or gmap.cell_state(c) is not EdgeState.FREE:
            return 0.0
        sides = open_to_look(gmap, c)
        if not sides:
            return 0.0
        return per_turn * min(0 if s is h else 2 if s is h.opposite else 1 for s in sides)

    return cost


def prefer_order(heading: Heading) -> list[Heading]:
    """Straight on first, then left, right, back: fewest turns."""
    return [heading, heading.left, heading.right, heading.opposite]


def prefer(heading: Heading, sides: list[Heading]) -> Heading:
    """Of ``sides``, the one fewest turns away from ``heading`` (straight on first)."""
    order = prefer_order(heading)
    return min(sides, key=order.index)


def _reached_open(gmap: GridMap, outside: Cell, mouth: Cell) -> set[Cell]:
    """``mouth`` and what ``outside`` reaches through sides known open, not through ``mouth``."""
    reached = {mouth, outside}
    queue = deque([outside])
    while queue:
        cell = queue.popleft()
        for side in Heading:
            nxt = side.step(cell)
            if (
                nxt not in reached
                and gmap.contains(nxt)
                and gmap.connection(cell, side) is EdgeState.FREE
            ):
                reached.add(nxt)
                queue.append(nxt)
    return reached


def pocket_behind(gmap: GridMap, mouth: Cell, outside: Cell) -> frozenset[Cell]:
    """The cells next to ``mouth`` whose only known way to ``outside`` runs through it.

    ``outside`` reaches what it reaches through sides known open, not through ``mouth``;
    a neighbour of ``mouth`` not among them, on a side not known a wall, opens onto a part
    of the lab that ``mouth`` may close off: a robot standing there for good shuts in
    whatever is in there.  Blocks do not count (a cell held for now is still a cell).
    Empty when ``mouth`` is ``outside`` or every way out of it is known to go round.
    """
    if mouth == outside:
        return frozenset()
    reached = _reached_open(gmap, outside, mouth)
    return frozenset(
        side.step(mouth)
        for side in Heading
        if gmap.contains(side.step(mouth))
        and gmap.connection(mouth, side) is not EdgeState.OCCUPIED
        and side.step(mouth) not in reached
    )


def pocket_cells(gmap: GridMap, mouth: Cell, outside: Cell, near: int = 0) -> frozenset[Cell]:
    """Where a robot shut in by ``mouth`` may be: behind it, and within ``near`` moves of it.

    Behind: the cells reached from ``pocket_behind``'s neighbours through sides not known
    walls, neither through ``mouth`` nor into what ``outside`` reaches through sides known
    open.  Near: ``mouth`` and the cells within ``near`` moves of it through sides not known
    walls (what is seen there may be on its way in).  Empty when nothing is behind.
    """
    behind = pocket_behind(gmap, mouth, outside)
    if not behind:
        return frozenset()
    reached = _reached_open(gmap, outside, mouth)
    cells = set(behind)
    queue = deque(behind)
    while queue:
        cell = queue.popleft()
        for side in Heading:
            nxt = side.step(cell)
            if (
                nxt not in cells
                and nxt not in reached
                and gmap.contains(nxt)
                and gmap.connection(cell, side) is not EdgeState.OCCUPIED
            ):
                cells.add(nxt)
                queue.append(nxt)
    ring: dict[Cell, int] = {mouth: 0}
    queue = deque([mouth])
    while queue:
        cell = queue.popleft()
        if ring[cell] >= near:
            continue
        for side in Heading:
            nxt = side.step(cell)
            if (
                nxt not in ring
                and gmap.contains(nxt)
                and gmap.connection(cell, side) is not EdgeState.OCCUPIED
            ):
                ring[nxt] = ring[cell] + 1
                queue.append(nxt)
    return frozenset(cells | ring.keys())


def way_to_a_branch(
    gmap: GridMap, source: Cell, aside: Callable[[Cell], bool], *, seen_sides: bool = False
) -> tuple[Cell, ...] | None:
    """The fewest moves from ``source`` to a cell ``aside`` entered from a junction.

    A junction is a cell with at least three sides not known walls: what drives on
    through it has another way to go than into the cell beside it.  A cell off a line
    reached round a bend (the corridor turning) is not: what comes along the corridor
    follows it there.  Moves go through sides known open, round every cell blocked now,
    as the planner's do.  None: no such cell (or ``source`` is one).  ``seen_sides``:
    a cell the robot has been in counts only its sides known open.
    """

    def junction(cell: Cell) -> bool:
        # With ``seen_sides``, a cell the robot has been in counts only the sides it knows
        # open: one it stood in and left undecided was most likely read with company near
        # (a wall doubted), not a way.
        been = seen_sides and gmap.cell_state(cell) is EdgeState.FREE
        ways = 0
        for side in Heading:
            if not gmap.contains(side.step(cell)):
                continue
            state = gmap.connection(cell, side)
            if state is EdgeState.FREE or (state is not EdgeState.OCCUPIED and not been):
                ways += 1
        return ways >= 3

    parent: dict[Cell, Cell | None] = {source: None}
    queue: deque[Cell] = deque([source])
    while queue:
        cell = queue.popleft()
        before = parent[cell]
        if before is not None and aside(cell) and junction(before):
            cells = [cell]
            while (prev := parent[cells[-1]]) is not None:
                cells.append(prev)
            return tuple(reversed(cells))
        for side in Heading:
            nxt = side.step(cell)
            if nxt not in parent and gmap.contains(nxt) and gmap.passable(cell, side):
                parent[nxt] = cell
                queue.append(nxt)
    return None
