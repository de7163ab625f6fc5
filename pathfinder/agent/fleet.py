"""The fleet channel: Pathfinder robots in one lab say where they stand, and hear the others.

CiberRato relays a short text from each robot to every robot near it, one cycle
later (the connection hands it over as ``Observation.heard``; the agent does no
I/O).  Each robot says, every cycle, one ``PF1`` message (``encode``): its frame's
heading, its pose and cell in its own start frame, and a few of its decided sides
(walls and openings), round-robin.

A robot maps in its own start frame, so another robot's pose means nothing here
until the offset between the two frames is known.  With both frames compass-aligned
(the same ``--heading``) and starts at cell centres, that offset is a whole number
of cells, and it is learnt, never assumed:

* each hearing rules out every offset that would put the speaker farther than it
  can be heard from (``hear_cells``, plus slack for both poses' errors), and
* the speaker's sides are matched against this robot's own map at each offset
  left: one is taken only when at least ``align_sides`` of them are the same here,
  at most ``align_contradictions`` the other way (either map may hold a robot taken
  for a wall), and it beats every other offset by ``align_margin``.

Another robot's sides serve only that match: they never enter this map (the robot
returns "using only what it learned").  Once placed, a robot's body is known:
a wall verdict on a grid line it stands on is refused (``lines``: the survey treats
the line as suspect), and hearing anyone at all means company near.

A foreign or garbled message is dropped and counted.  A robot alone hears only
itself, which is ignored: alone, nothing changes.
"""

from __future__ import annotations

import math
import re
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from pathfinder.agent.config import FleetConfig
from pathfinder.agent.gridmap import OUTER, GridMap
from pathfinder.arena import Arena
from pathfinder.types import Cell, EdgeState, Heading, Pose

if TYPE_CHECKING:  # numpy is imported only when a match runs: a robot alone never loads it
    import numpy as np

PREFIX = "PF1"
SAY_LIMIT = 100  # characters a CiberRato Say carries

Line = tuple[Cell, Heading]  # a grid line, named from the cell to its south or west (N or E)
Side = tuple[Line, bool]  # a decided side: True for a wall, False for an opening

_COORD = r"-?\d{1,5}"
_SIDE = re.compile(r"(-?\d{1,3}),(-?\d{1,3})([NEne])")  # upper case: a wall; lower: open
_MESSAGE = re.compile(
    rf"PF1 ([NESW]) ({_COORD}) ({_COORD}) (-?\d{{1,3}}) (-?\d{{1,3}}) (-?\d{{1,3}})"
    r"(?: >([NESW.])(r?))?"  # where it is heading next ('.': nowhere), r: returning
    r"((?: -?\d{1,3},-?\d{1,3}[NEne]){0,8})"
)


@dataclass(frozen=True, slots=True)
class Said:
    """One robot's message: everything in its own frame (cells relative to its start)."""

    frame: Heading  # the frame's +x (the robot's ``--heading``): frames must share it
    x_cm: int  # pose in the report frame (origin at the start cell's south-west corner)
    y_cm: int
    theta_deg: int
    cell: Cell  # the cell it counts itself in
    sides: tuple[Side, ...] = ()  # decided sides: (line, True for a wall, False open)
    ahead: Heading | None = None  # the side of ``cell`` it drives out of next (None: none)
    returning: bool = False  # on its way home (it has the way over a robot still searching)


def _head(
    frame: Heading,
    x_cm: int,
    y_cm: int,
    theta_deg: int,
    cell: Cell,
    ahead: Heading | None = None,
    returning: bool = False,
) -> str:
    way = (ahead.name if ahead is not None else ".") + ("r" if returning else "")
    return f"{PREFIX} {frame.name} {x_cm} {y_cm} {theta_deg} {cell[0]} {cell[1]} >{way}"


def _sides(sides: list[Side] | tuple[Side, ...]) -> str:
    return "".join(
        f" {c[0]},{c[1]}{side.name if wall else side.name.lower()}" for (c, side), wall in sides
    )


def encode(said: Said) -> str:
    """``said`` as one Say: ``PF1 E x y θ cx cy`` then sides like ``3,-1N`` (a wall on the
    north side of (3, -1)) or ``3,-1e`` (its east side open)."""
    head = _head(
        said.frame, said.x_cm, said.y_cm, said.theta_deg, said.cell, said.ahead, said.returning
    )
    text = head + _sides(said.sides)
    if len(text) > SAY_LIMIT:
        raise ValueError(f"a fleet message of {len(text)} characters does not fit a Say")
    return text


def decode(text: str, cell_m: float) -> Said:
    """A ``PF1`` message, strictly: ValueError for anything else, or a cell that is not
    where the pose is (within a cell)."""
    m = _MESSAGE.fullmatch(text)
    if m is None:
        raise ValueError(f"not a {PREFIX} message: {text[:40]!r}")
    frame, x, y, theta, cx, cy, ahead, returning, sides = m.groups()
    said = Said(
        Heading[frame],
        int(x),
        int(y),
        int(theta),
        (int(cx), int(cy)),
        tuple(
            (((int(a), int(b)), Heading[s.upper()]), s.isupper())
            for a, b, s in _SIDE.findall(sides)
        ),
        Heading[ahead] if ahead and ahead != "." else None,
        returning == "r",
    )
    if not -180 <= said.theta_deg <= 180:
        raise ValueError(f"heading {said.theta_deg}° out of range")
    px, py = said.x_cm / 100.0 / cell_m, said.y_cm / 100.0 / cell_m
    if abs(px - (said.cell[0] + 0.5)) > 1.5 or abs(py - (said.cell[1] + 0.5)) > 1.5:
        raise ValueError(f"cell {said.cell} is not where the pose ({x}, {y}) cm is")
    return said


def _side_value(gmap: GridMap, cell: Cell, side: Heading) -> int:
    """A side as the match reads it: 1 a wall this robot saw (not the grid's edge, nor one
    a visit inferred), -1 open, 0 not known."""
    state = gmap.connection(cell, side)
    if state is EdgeState.FREE:
        return -1
    if state is EdgeState.OCCUPIED and gmap.confidence(cell, side) < OUTER:
        return 1
    return 0


def line_key(cell: Cell, side: Heading) -> Line:
    """One name per grid line, whichever cell names it (N or E of the south/west cell)."""
    if side is Heading.S or side is Heading.W:
        return side.step(cell), side.opposite
    return cell, side


@dataclass
class Peer:
    """Another robot heard: what it said last, its sides, and where its frame sits in ours."""

    robot: int  # its id, as the simulator names it
    said: Said
    heard_at: float
    sides: dict[Line, bool] = field(default_factory=dict)  # its frame: True for a wall
    candidates: set[Cell] | None = None  # offsets the hearings still allow (None: none yet)
    offset: Cell | None = None  # its report cell + offset = ours
    matched_at: float = -math.inf
    matched_key: tuple[int, int] = (-1, -1)  # (our map version, its sides) last matched
    seen: dict[Cell, int] = field(default_factory=dict)  # offset → sightings that fit it
    seen_from: tuple[float, float] | None = None  # its report pose (cells) at the last vote


class Fleet:
    """What this robot says, and what it makes of the others (see the module docstring)."""

    def __init__(self, config: FleetConfig, arena: Arena, own_id: int = 0) -> None:
        self.config = config
        self.arena = arena
        self.cell_m = arena.geometry.cell_m
        self.own_id = own_id
        self.peers: dict[int, Peer] = {}
        self.garbled = 0  # messages that were not PF1, or not strictly
        self.foreign = 0  # PF1 messages from a frame with another heading
        self.placed = 0  # offsets taken
        self.dropped = 0  # offsets given up again (the sides stopped agreeing)
        self._said: deque[str] = deque(maxlen=8)  # our own last words, to know them when heard
        self._sides: list[Side] = []
        self._sides_version = -1
        self._sides_at = -math.inf
        self._next_side = 0
        self._matched_in: float | None = None  # the cycle a match last ran (one per cycle)
        self._heard_now: list[Peer] = []  # the peers heard this cycle
        self._grid: np.ndarray | None = None  # ``_states`` of our map…
        self._grid_version = -1  # …at this version
        self._now = 0.0
        self.news: list[str] = []  # what the agent logs: offsets taken and given up
        self._gave_way: dict[tuple[Cell, int], float] = {}  # (our cell, its id) → when
        self._holding: tuple[tuple[int, Cell], float] | None = None  # (its id, cell), since

    # -- hearing -------------------------------------------------------------------

    def listen(
        self, heard: tuple[tuple[int, str], ...], now: float, pose: Pose, gmap: GridMap
    ) -> None:
        """Take in this cycle's messages; ``pose`` is ours (internal frame, metres)."""
        self._now = now
        self._heard_now = []
        if not self.config.enabled:
            return
        for speaker, text in heard:
            if (self.own_id and speaker == self.own_id) or text in self._said:
                continue  # our own words, relayed back
            try:
                said = decode(text, self.cell_m)
            except ValueError:
                self.garbled += 1
                continue
            if said.frame is not self.arena.heading:
                self.foreign += 1
                continue
            self._heard(speaker, said, now, pose, gmap)

    def _heard(self, speaker: int, said: Said, now: float, pose: Pose, gmap: GridMap) -> None:
        peer = self.peers.get(speaker)
        if peer is None:
            peer = self.peers[speaker] = Peer(speaker, said, now)
        peer.said, peer.heard_at = said, now
        peer.sides.update(said.sides)
        self._heard_now.append(peer)
        # Heard: it is within hear_cells of us, so only offsets that put it there remain.
        me = self._report(pose)
        sx, sy = said.x_cm / 100.0 / self.cell_m, said.y_cm / 100.0 / self.cell_m
        reach = self.config.hear_cells + self.config.hear_slack_cells
        ox, oy = me[0] - sx, me[1] - sy  # the offset that would put it exactly on us
        near = {
            (dx, dy)
            for dx in range(math.floor(ox - reach), math.ceil(ox + reach) + 1)
            for dy in range(math.floor(oy - reach), math.ceil(oy + reach) + 1)
            if math.hypot(dx - ox, dy - oy) <= reach
        }
        peer.candidates = near if peer.candidates is None else peer.candidates & near
        if peer.offset is not None and peer.offset not in peer.candidates:
            self._drop(peer)
        key = (gmap.version, len(peer.sides))
        if (
            key != peer.matched_key
            and now - peer.matched_at >= self.config.align_every_s
            and self._matched_in != now  # one match a cycle: it costs a few ms
        ):
            peer.matched_at, peer.matched_key, self._matched_in = now, key, now
            self._match(peer, gmap)

    def _report(self, pose: Pose) -> tuple[float, float]:
        """Our pose in the report frame, in cells (origin at the start cell's SW corner)."""
        start = self.arena.offset
        return pose.x / self.cell_m - start[0], pose.y / self.cell_m - start[1]

    def _match(self, peer: Peer, gmap: GridMap) -> None:
        """Score every offset left by the speaker's sides on our map; take a clear winner."""
        cfg = self.config
        if peer.offset is not None:
            # Placed: only kept while its sides stay as on our map there (cheap, every match).
            if self._score(peer, peer.offset, gmap)[1] > cfg.align_contradictions:
                self._drop(peer)
            return
        offsets = sorted(peer.candidates or ())
        if not offsets or not peer.sides:
            return
        agrees, contras = self._scores(peer, offsets, gmap)
        # a side the other way weighs more than one the same: in a maze about half the
        # sides are open, so a wrong offset agrees on many by chance, but rarely on all
        weight = self.config.contradiction_weight
        scores = [
            (int(a) - weight * int(c), int(c), o)
            for a, c, o in zip(agrees, contras, offsets, strict=True)
        ]
        if not scores:
            return
        scores.sort(key=lambda s: (-s[0], s[1], s[2]))
        best, contra, offset = scores[0]
        runner_up = scores[1][0] if len(scores) > 1 else 0
        if (
            contra <= cfg.align_contradictions
            and best >= cfg.align_sides
            and best - runner_up >= cfg.align_margin
        ):
            peer.offset = offset
            self.placed += 1
            self.news.append(
                f"fleet: robot {peer.robot}'s frame is ours moved by {offset} "
                f"({best} sides agree, next best {runner_up})"
            )

    def _scores(
        self, peer: Peer, offsets: list[Cell], gmap: GridMap
    ) -> tuple[np.ndarray, np.ndarray]:
        """``_score`` for many offsets at once (an array gather: a match of 60 offsets by
        200 sides took 20 ms a side at a time, too long for a 10 ms cycle)."""
        import numpy as np  # here: only a robot that hears company pays for the import

        grid = self._grid
        if grid is None or self._grid_version != gmap.version:
            self._grid_version = gmap.version
            grid = self._grid = self._states(gmap)
        start = self.arena.offset
        items = list(peer.sides.items())
        px = np.array([c[0] for (c, _h), _w in items]) + start[0]
        py = np.array([c[1] for (c, _h), _w in items]) + start[1]
        ph = np.array([0 if h is Heading.N else 1 for (_c, h), _w in items])
        pw = np.array([1 if w else -1 for _l, w in items], dtype=np.int8)
        o = np.array(offsets)
        x = px[None, :] + o[:, 0:1]
        y = py[None, :] + o[:, 1:2]
        inside = (x >= 0) & (x < grid.shape[1]) & (y >= 0) & (y < grid.shape[2])
        values = grid[
            ph[None, :], np.clip(x, 0, grid.shape[1] - 1), np.clip(y, 0, grid.shape[2] - 1)
        ]
        product = np.where(inside, values, 0) * pw[None, :]
        return (product > 0).sum(axis=1), (product < 0).sum(axis=1)

    @staticmethod
    def _states(gmap: GridMap) -> np.ndarray:
        """Our sides as [N or E][x][y]: 1 a wall we saw, −1 open, 0 not known (or only the
        grid's edge, or an outer wall a visit inferred)."""
        import numpy as np

        grid = np.zeros((2, gmap.width, gmap.height), dtype=np.int8)
        for cell in gmap.cells():
            for k, side in enumerate((Heading.N, Heading.E)):
                grid[k, cell[0], cell[1]] = _side_value(gmap, cell, side)
        return grid

    def _score(self, peer: Peer, offset: Cell, gmap: GridMap) -> tuple[int, int]:
        """(the speaker's sides that are the same on our map at ``offset``, those that are
        the other way)."""
        start = self.arena.offset
        agree = contra = 0
        for ((cx, cy), side), wall in peer.sides.items():
            cell = (cx + offset[0] + start[0], cy + offset[1] + start[1])
            if not gmap.contains(cell):
                continue
            value = _side_value(gmap, cell, side) * (1 if wall else -1)
            agree += value > 0
            contra += value < 0
        return agree, contra

    def sighted(self, points: list[tuple[float, float]], gmap: GridMap) -> None:
        """Obstacles our IR sees now (internal frame, metres): each votes, for every robot
        heard this cycle and not yet placed, for the offset that would put that robot there.

        Only votes from a robot that moved since its last vote count (a quarter cell, by
        its own pose): two robots standing still would otherwise pile up votes for the
        offset that puts one where the other is.  An offset is taken on ``sight_votes``
        votes, three times as many as any other's, allowed by the hearings, and with the
        sides there agreeing more than they contradict (``contradiction_weight``, at
        most ``align_contradictions``)."""
        cfg = self.config
        if not points or not cfg.enabled or cfg.sight_votes == 0:
            return
        start = self.arena.offset
        c = self.cell_m
        explained = self.bodies()
        reach = cfg.body_cells * c + cfg.body_margin_m + cfg.sight_m
        points = [
            (x, y)
            for x, y in points
            if all(math.hypot(x - bx, y - by) > reach for bx, by in explained)
        ]
        for peer in self._heard_now:
            if peer.offset is not None or not points:
                continue
            sx, sy = peer.said.x_cm / 100.0 / c, peer.said.y_cm / 100.0 / c
            if (
                peer.seen_from is not None
                and math.hypot(sx - peer.seen_from[0], sy - peer.seen_from[1]) < 0.25
            ):
                continue
            voted = False
            for x, y in points:
                ox, oy = x / c - start[0] - sx, y / c - start[1] - sy
                o = (round(ox), round(oy))
                # the hit is on the body's near face: up to its radius short of its centre
                if math.hypot(ox - o[0], oy - o[1]) * c <= cfg.body_cells * c + cfg.sight_m:
                    peer.seen[o] = peer.seen.get(o, 0) + 1
                    voted = True
            if voted:
                peer.seen_from = (sx, sy)
                self._by_sight(peer, gmap)

    def _by_sight(self, peer: Peer, gmap: GridMap) -> None:
        cfg = self.config
        ranked = sorted(peer.seen.items(), key=lambda kv: (-kv[1], kv[0]))
        offset, votes = ranked[0]
        second = ranked[1][1] if len(ranked) > 1 else 0
        agree, contra = self._score(peer, offset, gmap)
        if (
            votes >= cfg.sight_votes
            and votes >= 3 * second
            and (peer.candidates is None or offset in peer.candidates)
            and contra <= cfg.align_contradictions
            and agree >= cfg.contradiction_weight * contra
        ):
            peer.offset = offset
            self.placed += 1
            self.news.append(
                f"fleet: robot {peer.robot}'s frame is ours moved by {offset} "
                f"({votes} sightings fit, next best {second})"
            )

    def _drop(self, peer: Peer) -> None:
        self.news.append(f"fleet: robot {peer.robot}'s frame offset {peer.offset} given up")
        peer.offset = None
        self.dropped += 1

    # -- what it means ---------------------------------------------------------------

    def company(self) -> bool:
        """Whether another robot was heard lately: company near, placed or not."""
        horizon = self._now - self.config.company_s
        return any(p.heard_at >= horizon for p in self.peers.values())

    def bodies(self) -> list[tuple[float, float]]:
        """Where placed robots heard lately stand, in our internal frame (metres)."""
        horizon = self._now - self.config.fresh_s
        start = self.arena.offset
        c = self.cell_m
        return [
            (
                p.said.x_cm / 100.0 + (p.offset[0] + start[0]) * c,
                p.said.y_cm / 100.0 + (p.offset[1] + start[1]) * c,
            )
            for p in self.peers.values()
            if p.offset is not None and p.heard_at >= horizon
        ]

    def lines(self) -> frozenset[Line]:
        """The grid lines a placed robot's body stands on now (with ``body_margin_m``): a
        wall read there is that robot."""
        bodies = self.bodies()
        if not bodies:
            return frozenset()
        c = self.cell_m
        reach = self.config.body_cells * c + self.config.body_margin_m
        found: set[Line] = set()
        for x, y in bodies:
            i, j = math.floor(x / c), math.floor(y / c)
            for ci in range(i - 1, i + 2):
                for cj in range(j - 1, j + 2):
                    # N side: y = (cj+1)c, x in [ci c, (ci+1) c]; E side: x = (ci+1)c.
                    if _to_segment(x, y, ci * c, (cj + 1) * c, (ci + 1) * c, (cj + 1) * c) <= reach:
                        found.add(((ci, cj), Heading.N))
                    if _to_segment(x, y, (ci + 1) * c, cj * c, (ci + 1) * c, (cj + 1) * c) <= reach:
                        found.add(((ci, cj), Heading.E))
        return frozenset(found)

    # -- the traffic rule ------------------------------------------------------------

    def conflicts(self, here: Cell, ahead: Cell | None, returning: bool) -> list[Conflict]:
        """Placed robots heard lately whose way crosses ours now (our internal cells).

        * head-on: it drives into our cell, and we into its cell or nowhere;
        * same cell: we both drive into one cell next.

        A robot standing in our way with nowhere to go is no conflict here: from its side
        we drive into its cell (head-on), and it is the one to know whether it yields.
        """
        if not self.config.enabled or not self.config.traffic or self.own_id <= 0:
            return []
        horizon = self._now - self.config.fresh_s
        start = self.arena.offset
        found: list[Conflict] = []
        for robot, peer in self.peers.items():
            if peer.offset is None or peer.heard_at < horizon:
                continue
            said = peer.said
            there = (
                said.cell[0] + peer.offset[0] + start[0],
                said.cell[1] + peer.offset[1] + start[1],
            )
            wants = said.ahead.step(there) if said.ahead is not None else None
            if wants == here and ahead in (there, None) and there != here:
                kind = "head-on"
            elif ahead is not None and wants == ahead and ahead not in (here, there):
                kind = "same cell"
            else:
                continue
            # The rule both compute alike, from what both said: a robot on its way home has
            # the way over one still searching (it knows its route; a searcher has others
            # to try); otherwise the lower id (the lower CiberRato grid position).
            yields = (said.returning, -robot) > (returning, -self.own_id)
            found.append(Conflict(robot, there, wants, kind, yields))
        return found

    def traffic(self, here: Cell, ahead: Cell | None, returning: bool) -> tuple[Cell | None, bool]:
        """What the rule asks of this robot now: (the cell of a robot to give way to, by
        backing off to the nearest place to pass; whether to hold still).

        Head-on, the robot that yields gives way (``ctx.give_way``); wanting the same
        cell, it holds still until the other has gone in (it then comes on head-on, or
        goes elsewhere).  A hold lasts ``hold_s`` at most, and a robot gives way to the
        same robot from the same cell once in ``yield_again_s``, holding meanwhile: what
        the rule cannot settle the obstacles' own patience does, no deadlock."""
        cfg = self.config
        now = self._now
        mine = [c for c in self.conflicts(here, ahead, returning) if c.yields]
        if not mine:
            self._holding = None
            return None, False
        c = mine[0]
        start = self.arena.offset
        at = (c.at[0] - start[0], c.at[1] - start[1])
        if c.kind == "head-on" and now - self._gave_way.get((here, c.robot), -math.inf) >= (
            cfg.yield_again_s
        ):
            self._gave_way[(here, c.robot)] = now
            self._holding = None
            self.news.append(f"fleet: robot {c.robot} at {at} comes head-on and has the way")
            return c.at, False
        key = (c.robot, c.wants)
        if self._holding is None or self._holding[0] != key:
            self._holding = (key, now)
            self.news.append(f"fleet: robot {c.robot} at {at} has the way ({c.kind}); holding")
        return None, now - self._holding[1] < cfg.hold_s

    # -- saying ----------------------------------------------------------------------

    def speak(
        self,
        pose: Pose,
        cell: Cell,
        gmap: GridMap,
        ahead: Cell | None = None,
        returning: bool = False,
    ) -> str:
        """This cycle's message (our internal pose and cell, in our report frame); ``ahead``
        the cell we drive into next, if any."""
        if not self.config.enabled:
            return ""
        start = self.arena.offset
        c = self.cell_m
        if (
            gmap.version != self._sides_version
            and self._now - self._sides_at >= self.config.align_every_s
        ):  # a millisecond a time: not on every change of the map
            self._sides_version, self._sides_at = gmap.version, self._now
            self._sides = self._decided(gmap)
        sides: list[Side] = []
        for _ in range(min(self.config.sides_per_say, len(self._sides))):
            self._next_side %= len(self._sides)
            sides.append(self._sides[self._next_side])
            self._next_side += 1
        x_cm = round((pose.x - start[0] * c) * 100.0)
        y_cm = round((pose.y - start[1] * c) * 100.0)
        theta = round(math.degrees(math.remainder(pose.theta, math.tau)))
        report = (cell[0] - start[0], cell[1] - start[1])
        way = _towards(cell, ahead)
        while True:  # as many sides as fit one Say
            head = _head(self.arena.heading, x_cm, y_cm, theta, report, way, returning)
            text = head + _sides(sides)
            if len(text) <= SAY_LIMIT or not sides:
                break
            sides.pop()
        self._said.append(text)
        return text

    def _decided(self, gmap: GridMap) -> list[Side]:
        """Our decided sides in the report frame: walls seen (not the grid's edge, nor the
        outer walls a visit inferred) and not doubted, and openings: what we would stake."""
        start = self.arena.offset
        out: list[Side] = []
        for cell in gmap.cells():
            for side in (Heading.N, Heading.E):
                state = gmap.connection(cell, side)
                if state is EdgeState.FREE:
                    wall = False
                elif (
                    state is EdgeState.OCCUPIED
                    and gmap.confidence(cell, side) < OUTER
                    and not gmap.doubted(cell, side)
                ):
                    wall = True
                else:
                    continue
                out.append((((cell[0] - start[0], cell[1] - start[1]), side), wall))
        return out


@dataclass(frozen=True, slots=True)
class Conflict:
    """Another placed robot's next cell and ours conflict (``Fleet.conflicts``)."""

    robot: int  # its id
    at: Cell  # where it stands (our internal cells)
    wants: Cell  # the cell it drives into next
    kind: str  # "head-on" or "same cell"
    yields: bool  # whether this robot is the one to give way (the other drives on)


def _towards(cell: Cell, ahead: Cell | None) -> Heading | None:
    """The side of ``cell`` that ``ahead`` lies beyond (None: no next cell, or not beside)."""
    if ahead is None or ahead == cell:
        return None
    try:
        return Heading.between(cell, ahead)
    except ValueError:
        return None


def _to_segment(x: float, y: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance from (x, y) to the segment a–b."""
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(x - ax - t * dx, y - ay - t * dy)
