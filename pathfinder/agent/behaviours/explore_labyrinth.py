"""ExploreLabyrinth: the paper's explorer, with its three internal states.

* ``moving`` — to the next field, one cell ahead through a known opening;
  the surveyor reads its side walls and far wall on the way in.
* ``finding`` — the next unexplored field: look at an unknown side of this
  cell if it has one, step into an unvisited neighbour, or hand FollowPath
  the way to the nearest field with something left to explore.
* ``discovering`` — turn to face an unknown side, stand still until the
  buffer is fresh, and let the front look decide it.

While *searching*, anything unexplored is worth a look.  While *proving*
(the default strategy, once the target is found) only what lies on the
optimistic route between target and start is: the proof (``agent/proof.py``)
says what to look at next, and the explorer looks there or drives there.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.gridmap import OUTER, GridMap, line_key
from pathfinder.agent.motion import STOP, Motion, WheelTargets, rotate_in_place
from pathfinder.agent.planner import (
    Path,
    PathPurpose,
    frontier,
    look_turns,
    open_to_look,
    prefer,
    prefer_order,
    shortest_path,
)
from pathfinder.agent.proof import RouteProof
from pathfinder.agent.route import RouteDriver, first_blocked
from pathfinder.agent.survey import (
    FRONT,
    grid_heading,
    looking_at,
    stopped_obstacle,
    stopped_wall_cm,
)
from pathfinder.types import Cell, EdgeState, Heading


class ExploreLabyrinth(Behaviour):
    name = "ExploreLabyrinth"
    description = "Explores and maps the robot's surroundings"

    class State(StrEnum):
        FINDING = "finding"  # choosing the next field, side or route
        MOVING = "moving"  # through a known opening, on through cells it can see are open
        DISCOVERING = "discovering"  # facing an unknown side until a look decides it
        EXHAUSTED = "exhausted"  # nothing reachable left to explore

    initial = State.FINDING

    def __init__(self) -> None:
        super().__init__()
        self.next_cell: Cell | None = None
        self.side: Heading | None = None
        self.looks = 0
        self.settled = 0
        self.route: RouteDriver | None = None
        self.cells: list[Cell] = []  # the cells the route drives through, from where it set off
        self._open_at = -1  # the map version the route was last checked open at
        self._known_until = 0  # cells[:this] are driven with the known-route profile
        self._short = False  # the route ends short of a dead end's centre
        self._ahead_at: tuple[int, Cell] | None = None  # (map version, cell) last proved ahead
        self._unlooked: tuple[Cell, Heading] | None = None  # the start's way out, taken unlooked
        self.direction: Heading | None = None
        self._looked_last: set[tuple[Cell, Heading]] = set()  # walls looked at once more
        self._rechecked: set[tuple[tuple[Cell, Heading], float]] = set()  # (line, doubt since)
        self._look_from = 0.0  # when the look at ``side`` began (robot time)
        self._made_room: tuple[Cell, float | None] | None = None  # for which block, since when
        self._waiting_for: Cell | None = None  # the block being waited for
        self.proof = RouteProof()

    def reset(self) -> None:
        self.__init__()  # type: ignore[misc]

    def test(self, ctx: Context) -> bool:
        return not ctx.phase.finished

    def terminate(self, ctx: Context) -> None:
        self.route = None
        ctx.show_route([])
        # whatever interrupted us moved the robot: decide afresh
        self.state = self.State.FINDING

    # -- the three states ---------------------------------------------------------

    def execute(self, ctx: Context) -> WheelTargets:
        if self.state is self.State.MOVING:
            return self._moving(ctx)
        if self.state is self.State.DISCOVERING:
            return self._discovering(ctx)
        return self._finding(ctx)

    def _moving(self, ctx: Context) -> WheelTargets:
        assert self.next_cell is not None and self.cells
        if self.route is None:
            self.route = RouteDriver.through(
                self.cells,
                ctx.centre,
                ctx.geometry.cell_m / 2,
                start=ctx.pose,
                rejoin_m=ctx.config.motion.rejoin_m,
            )
        else:
            if not self._still_open(ctx):
                self.route = None
                self.state = self.State.FINDING
                ctx.show_route([])
                return STOP
            if ctx.phase is Phase.SEARCHING:
                self._look_ahead(ctx)
            elif ctx.phase is Phase.PROVING and ctx.config.behaviours.proof_on_the_move:
                self._prove_ahead(ctx)
        targets = self.route.step(
            ctx.pose,
            self._motion(ctx),
            wheel_base_m=ctx.config.robot.wheel_base_m,
            omega=ctx.omega,
            speed_mps=ctx.speed,
        )
        if self.route.arrived:
            self.route = None
            self.state = self.State.FINDING
            ctx.show_route([])
            return STOP
        cells, here = self.cells, ctx.cell
        ctx.show_route(cells[cells.index(here) + 1 :] if here in cells else cells[1:])
        return targets

    def _motion(self, ctx: Context) -> Motion:
        """The known-route profile through the known cells of a route to the frontier.

        Through every cell but the last two every side on the way is mapped:
        nothing there needs the exploring margins.  In the last but one the robot
        reads the sides of the frontier cell as it approaches: exploring speed.
        """
        here, cells = ctx.cell, self.cells
        if self._known_until > 0 and here in cells and cells.index(here) < self._known_until:
            return ctx.known_motion
        return ctx.motion

    def _look_ahead(self, ctx: Context) -> None:
        """Drive on from the cell being entered when a stop there would only pick the next cell.

        Stopped at ``next_cell``, finding would first look at its unknown
        sides and then step into an unvisited neighbour: straight on first,
        then left, then right.  Once the looks on the approach have decided
        every side, that choice is already known, so the route is extended
        (straight on) or given a corner, taken on the half-cell arc
        (``behaviours.explore_corners``), while the robot still has room for
        it.  A dead end, a U-turn or a route elsewhere still stops there.
        """
        assert self.next_cell is not None and self.route is not None
        gmap, nxt = ctx.map, self.next_cell
        direction = self.direction
        assert direction is not None
        behaviours = ctx.config.behaviours
        unknown = gmap.undefined_sides(nxt)
        # Drive on past the cell's unknown sides, or decide once already in it (not past
        # its centre): stopped there, finding would look at its sides and then still go
        # straight on if it can, and side sensors read those sides on the way through.
        past = behaviours.explore_past_sides and self.route.before_end(ctx.pose)
        if unknown:
            if not past or not set(unknown) <= {direction.left, direction.right}:
                return  # a look is needed there: decide when stopped
            sides: tuple[Heading, ...] = (direction,)
        elif ctx.cell == nxt and not self.route.before_end(ctx.pose):
            return  # past its centre already: decide when stopped
        elif behaviours.explore_corners:
            sides = (direction, direction.left, direction.right)
        else:
            sides = (direction,)
        if not unknown and self._dead_end(ctx, nxt, direction):
            return
        for side in sides:
            step = side.step(nxt)
            if not (
                gmap.passable(nxt, side)
                and gmap.contains(step)
                and gmap.cell_state(step) is EdgeState.UNDEFINED
            ):
                continue
            room, radius = self._room(ctx, direction, side)
            if not room:
                return  # too late for the way a stop would choose: decide when stopped
            self.route.append(ctx.centre(step), radius)
            self.cells.append(step)
            self.next_cell, self.direction = step, side
            return
        if not unknown and behaviours.explore_corners:
            self._on_to_frontier(ctx, nxt, direction)

    def _room(self, ctx: Context, direction: Heading, side: Heading) -> tuple[bool, float | None]:
        """Whether the way on towards ``side`` can still be taken, and on which arc.

        Straight on always; a corner while there is room for an arc, on the
        radius ``RouteDriver.corner_radius`` finds (None: the half-cell arc).
        """
        if side is direction:
            return True, None
        assert self.route is not None
        radius = self.route.corner_radius(
            ctx.pose,
            ctx.motion,
            ctx.config.robot.wheel_base_m,
            ctx.speed,
            ctx.omega,
            turn=1 if side is direction.left else -1,
        )
        return radius is not None, radius

    def _on_to_frontier(self, ctx: Context, nxt: Cell, direction: Heading) -> None:
        """Nothing new next to ``nxt``: drive on to the nearest frontier without stopping there.

        Stopped at ``nxt``, finding would head for the nearest field with something
        left to explore, through cells already known: the same route, chosen now,
        taken on from here (straight on, or round a corner while there is room).
        """
        assert self.route is not None
        gmap = ctx.map
        is_frontier = frontier(gmap)
        route = shortest_path(
            gmap,
            [nxt],
            lambda c: c != nxt and is_frontier(c),  # nxt is as good as visited: it is entered
            heading=direction,
            turn_cost=ctx.config.behaviours.explore_turn_cost,
            goal_cost=_look_cost(ctx),
        )
        if route is None or route.moves == 0:
            return
        self._take_on(ctx, direction, route.cells)

    def _prove_ahead(self, ctx: Context) -> None:
        """Proving: drive on along the proof's next leg when a stop in the cell entered would
        only choose it (the sides the proof needs there are known already)."""
        assert self.next_cell is not None and self.direction is not None
        assert self.route is not None
        nxt = self.next_cell
        key = (ctx.map.version, nxt)
        if key == self._ahead_at:
            return  # nothing changed since the last try
        if ctx.cell == nxt and not self.route.before_end(ctx.pose):
            return  # past its centre already: decide when stopped
        self._ahead_at = key
        leg = self.proof.ahead(ctx, nxt, self.direction)
        if leg is not None:
            self._take_on(ctx, self.direction, leg)

    def _take_on(self, ctx: Context, direction: Heading, cells: tuple[Cell, ...]) -> None:
        """Extend the route being driven (towards ``direction``) by the way ``cells`` on from
        its last cell: straight on, or round a corner while there is room; never a U-turn."""
        assert self.route is not None
        first = Heading.between(cells[0], cells[1])
        if first is direction.opposite:
            return  # a U-turn: a stop there
        room, radius = self._room(ctx, direction, first)
        if not room:
            return
        self.route.append(ctx.centre(cells[1]), radius)
        for cell in cells[2:]:
            self.route.append(ctx.centre(cell))
        self.cells.extend(cells[1:])
        self.next_cell, self.direction = cells[-1], Heading.between(cells[-2], cells[-1])
        known = ctx.config.motion.known_route
        if known.enabled and known.frontier:
            self._known_until = len(self.cells) - 2

    def _dead_end(self, ctx: Context, cell: Cell, entry: Heading) -> bool:
        """Whether ``cell`` is a dead end: the route then ends short of its centre.

        Its floor (is it the target?) is seen from there, and driving on to the
        centre only to turn round there and drive back costs about a second.
        """
        gmap = ctx.map
        if any(gmap.passable(cell, h) for h in (entry, entry.left, entry.right)):
            return False
        if not self._short:
            assert self.route is not None
            self.route.end_short(dead_end_short_m(ctx))
            self._short = True
        return True

    def _still_open(self, ctx: Context) -> bool:
        """Whether the rest of the route is still open (a look on the way may shut it)."""
        gmap = ctx.map
        if gmap.version == self._open_at:
            return True
        here, cells = ctx.cell, self.cells
        # off the route (pushed aside): the whole of it, from where it set off
        at = cells.index(here) if here in cells else 0
        unlooked = self._unlooked
        if (
            unlooked is not None
            and cells[at] == unlooked[0]
            and len(cells) > at + 1
            and cells[at + 1] == unlooked[1].step(unlooked[0])
            and gmap.connection(*unlooked) is EdgeState.UNDEFINED
        ):
            at += 1  # the start's way out, not looked at yet: open until a look says not
        shut = first_blocked(gmap, cells[at], cells[at + 1 :])
        if shut is not None:
            a, b = shut
            ctx.log(f"ExploreLabyrinth: {gmap.report(a)}→{gmap.report(b)} is blocked now")
            return False
        self._open_at = gmap.version
        return True

    def _discovering(self, ctx: Context) -> WheelTargets:
        assert self.side is not None
        cell = ctx.cell
        state = ctx.map.connection(cell, self.side)
        if state is EdgeState.FREE or (
            state is EdgeState.OCCUPIED
            and (not ctx.map.doubtful(cell, self.side, FRONT) or self._doubted_now(ctx, cell))
        ):
            self.state = self.State.FINDING  # known for sure now (a glanced-at wall is looked at)
            return STOP
        survey = ctx.config.survey
        # A side or back sensor that looks squarely at that side already: stand and look
        # with it (a turn would cost time and change which way "straight on" is).
        facing = grid_heading(ctx.pose, survey.on_axis_rad)
        seeing = None
        if facing is not None and facing is not self.side:
            seeing = looking_at(ctx.config.robot.ir_sensors, facing, self.side)
        if seeing is None:
            targets, aligned = rotate_in_place(
                ctx.pose.theta, self.side.angle, ctx.motion, ctx.omega
            )
            if not aligned:
                self.settled = 0
                return targets
        self.settled += 1
        if self.settled > survey.look_cycles:
            self.looks += 1
            self.settled = 0
            if self.looks >= survey.max_front_looks and ctx.perception is not None:
                front = ctx.perception.front_cm if seeing is None else ctx.perception.ir_cm[seeing]
                sensor = ctx.config.robot.ir_sensors[seeing if seeing is not None else _front(ctx)]
                # where the wall would read from where the robot stands, not from the centre:
                # a robot 7 cm short of it read its dead end's walls as obstacles beyond,
                # and came back to look again and again
                cx, cy = ctx.centre(cell)
                side = self.side
                short_m = (cx - ctx.pose.x) * side.dx + (cy - ctx.pose.y) * side.dy
                wall_cm = stopped_wall_cm(ctx.geometry, sensor) + max(0.0, short_m) * 100.0
                # nearer than even that (past the centre: nearer still) is something pressed
                # against the robot
                near_wall_cm = stopped_wall_cm(ctx.geometry, sensor) + short_m * 100.0
                mid = (survey.front_wall_cm + survey.front_free_cm) / 2
                suspect = (
                    front < mid
                    and ctx.config.obstacles.enabled
                    and ctx.wall_suspect(cell, self.side)
                )
                if suspect or stopped_obstacle(
                    front, wall_cm, survey, ctx.config.obstacles, near_wall_cm, ctx.company
                ):
                    # Something that is no wall stands there: look elsewhere for now.  A wall
                    # only glanced at there (or read with company near) was that thing: the
                    # side is unknown again, and looked at once the thing has gone.
                    if ctx.map.doubtful(cell, self.side, FRONT):
                        known = ctx.map.confidence(cell, self.side)
                        ctx.map.set_connection(cell, self.side, EdgeState.UNDEFINED, known)
                    ctx.block(self.side.step(cell))
                    ctx.log(
                        f"ExploreLabyrinth: an obstacle ({front:.0f} cm) beyond "
                        f"{ctx.map.report(cell)} "
                        f"{self.side.name}; looking elsewhere for now"
                    )
                    self.state = self.State.FINDING
                    return STOP
                mid = (survey.front_wall_cm + survey.front_free_cm) / 2
                state = EdgeState.OCCUPIED if front < mid else EdgeState.FREE
                if state is EdgeState.OCCUPIED and self._confirms(ctx, cell):
                    ctx.map.confirm(cell, self.side)  # looked at again, later: a wall
                if ctx.map.set_connection(cell, self.side, state, FRONT) and (
                    state is EdgeState.OCCUPIED and ctx.wall_doubt(cell, self.side)
                ):
                    ctx.map.doubt(cell, self.side, ctx.elapsed)
                ctx.log(
                    f"ExploreLabyrinth: undecided look at {ctx.map.report(cell)} {self.side.name} "
                    f"({front:.0f} cm) settled as {state.value}"
                )
        return STOP

    def _finding(self, ctx: Context) -> WheelTargets:
        gmap = ctx.map
        here = ctx.cell
        if ctx.phase is Phase.PROVING:
            return self._proving(ctx)
        unknown = open_to_look(gmap, here)
        if unknown:
            out = self._way_out(ctx, here, unknown)
            if out is not None:
                self._unlooked = (here, out)
                return self._move(ctx, here, out.step(here))
            return self._discover(ctx, prefer(ctx.heading, unknown))
        recheck = self._rechecks(ctx)
        mine = [h for c, h in recheck if c == here]
        if mine:
            side = prefer(ctx.heading, mine)
            self._rechecked.add((line_key(here, side), gmap.doubted_since(here, side) or 0.0))
            ctx.log(f"ExploreLabyrinth: looking again at doubted {gmap.report(here)} {side.name}")
            return self._discover(ctx, side)
        step = self._unvisited_neighbour(ctx, here)
        if step is not None:
            return self._move(ctx, here, step)
        is_frontier = frontier(gmap)
        cells = {c for c, _h in recheck}
        route = shortest_path(
            gmap,
            [here],
            (lambda c: is_frontier(c) or c in cells) if cells else is_frontier,
            heading=ctx.heading,
            turn_cost=ctx.config.behaviours.explore_turn_cost,  # nearest in time, not in cells
            goal_cost=_look_cost(ctx),
        )
        near = self._worth_waiting_for(ctx, route)
        if near is not None:
            return self._wait_near(ctx, near)
        self._waiting_for = None
        if route is None:
            # Before giving up, look again at every wall only glanced at on the move that
            # shuts off cells never visited: one misread wall must not end the search.
            doubt = self._doubtful_walls(ctx) or self._last_looks(ctx)
            if doubt:
                mine = [h for (c, h) in doubt if c == here]
                if mine:
                    return self._discover(ctx, prefer(ctx.heading, mine))
                cells = {c for (c, _h) in doubt}
                route = shortest_path(gmap, [here], cells.__contains__, heading=ctx.heading)
                if route is not None:
                    ctx.set_path(list(route.cells[1:]), PathPurpose.VERIFY)
                    return STOP
        if route is None and gmap.blocked:
            # Obstacles, not walls, stand between the robot and what is left: wait for them,
            # at most ``block_s`` (a block made long, of something found there again and
            # again, would keep the robot standing for minutes while it may have gone).
            self.detail = "waiting for an obstacle to move"
            if gmap.lift_blocks_seen_before(ctx.elapsed - ctx.config.obstacles.block_s):
                ctx.log(
                    "ExploreLabyrinth: nothing else left to explore; a blocked cell is tried again"
                )
            elif ctx.config.obstacles.make_room_waiting:
                self._make_room(ctx)
            return STOP
        if route is None:
            ctx.phase = Phase.EXHAUSTED
            ctx.log("ExploreLabyrinth: everything reachable is explored and no target was found")
            self.state = self.State.EXHAUSTED
            return STOP
        # The explorer drives to the frontier itself, so that once there it drives on
        # (the look-ahead) instead of stopping at the end of another behaviour's path.
        if route.moves == 0:  # in a cell not yet entered far enough to count: centre in it
            ctx.set_path([here], PathPurpose.CENTRE)
            return STOP
        return self._drive(ctx, list(route.cells))

    def _proving(self, ctx: Context) -> WheelTargets:
        side = self.proof.step(ctx)
        if side is not None:
            return self._discover(ctx, side)
        leg = self.proof.leg
        if leg is not None:
            self.proof.leg = None
            return self._drive(ctx, list(leg))
        if not ctx.path and ctx.phase is Phase.PROVING and ctx.config.obstacles.make_room_waiting:
            self._make_room(ctx)  # standing: the way on (back to the target) is held
        return STOP

    def _make_room(self, ctx: Context) -> bool:
        """Waiting for a block with the robot right next to it: make room for what stands
        there (GiveWay backs off to the nearest place to pass), once for each block.

        What stands in a blocked cell is most often another robot waiting for this one:
        on the real simulator (five robots) a robot whose proof was complete stood in
        the one cell out of the target's dead end for 100 s, waiting to drive back to the
        target, while the robot at the target, with no place to pass, waited for it to
        move (both timed out).
        """
        gmap, here = ctx.map, ctx.cell
        for side in Heading:
            held = side.step(here)
            if not gmap.is_blocked(held) or gmap.connection(here, side) is not EdgeState.FREE:
                continue
            since = gmap.blocked_since(held)
            if self._made_room == (held, since):
                continue
            self._made_room = (held, since)
            ctx.log(f"ExploreLabyrinth: waiting for {gmap.report(held)}; making room")
            ctx.give_way = held
            return True
        return False

    def _worth_waiting_for(self, ctx: Context, route: Path | None) -> Cell | None:
        """The blocked cell that is the nearest way to explore, if waiting for it beats going
        elsewhere: every other field left to explore is at least ``obstacles.wait_near_cells``
        farther, and the block lifts within ``obstacles.wait_near_s``.

        Something standing in a dead end is most often another robot at the target (the
        one place every robot goes, and stays in to prove its route): on the real
        simulator, robots one cell from the target found it held, explored the far end of
        the lab instead and came back only when their time was up.
        """
        gmap, cfg = ctx.map, ctx.config.obstacles
        if route is None or not gmap.blocked or cfg.wait_near_cells <= 0:
            return None
        here = ctx.cell
        is_frontier = frontier(gmap)

        def field(c: Cell) -> bool:
            if gmap.is_blocked(c):
                return gmap.cell_state(c) is EdgeState.UNDEFINED or bool(open_to_look(gmap, c))
            return is_frontier(c)

        blocks, gmap.ignore_blocks = gmap.ignore_blocks, True
        try:
            near = shortest_path(
                gmap,
                [here],
                field,
                heading=ctx.heading,
                turn_cost=ctx.config.behaviours.explore_turn_cost,
                goal_cost=_look_cost(ctx),
            )
        finally:
            gmap.ignore_blocks = blocks
        if near is None or route.cost < near.cost + cfg.wait_near_cells:
            return None
        held = next((c for c in near.cells if gmap.is_blocked(c)), None)
        if held is None or gmap.blocked[held] - ctx.elapsed > cfg.wait_near_s:
            return None
        if 0 < cfg.wait_near_times < gmap.block_count(held):
            return None  # found held before: most likely a robot that is home, for good
        return held

    def _wait_near(self, ctx: Context, held: Cell) -> WheelTargets:
        """Wait for a block worth waiting for: from next to it, first make room (GiveWay
        backs off to the nearest place to pass), once for each block; then stand."""
        gmap, here = ctx.map, ctx.cell
        since = gmap.blocked_since(held)
        beside = any(
            h.step(here) == held and gmap.connection(here, h) is EdgeState.FREE for h in Heading
        )
        if beside and self._made_room != (held, since):
            self._made_room = (held, since)
            ctx.log(f"ExploreLabyrinth: {gmap.report(held)} is the nearest way on; making room")
            ctx.give_way = held
            return STOP
        if self._waiting_for != held:
            self._waiting_for = held
            ctx.log(f"ExploreLabyrinth: waiting for {gmap.report(held)} rather than going round")
        self.detail = "waiting for an obstacle to move"
        return STOP

    @staticmethod
    def _way_out(ctx: Context, here: Cell, unknown: list[Heading]) -> Heading | None:
        """The start cell's one unknown side when every other side is a wall seen for sure.

        The robot is placed in a cell it can leave, so that side is open: the stop
        to look at it (a quarter turn, then the settling, about 0.6 s more than the
        turn the way out needs anyway) decides nothing.  The robot sets off through
        it instead, and the looks on the way still read it: a wall there (the sure
        walls were not) drops the route before the robot is 5 cm on.
        """
        gmap = ctx.map
        if (
            not ctx.config.behaviours.explore_start_exit
            or ctx.phase is not Phase.SEARCHING
            or here != gmap.start
            or len(unknown) != 1
        ):
            return None
        side = unknown[0]
        walls = [h for h in Heading if h is not side]
        if any(
            gmap.connection(here, h) is not EdgeState.OCCUPIED
            or gmap.doubtful(here, h, FRONT)
            or ctx.wall_suspect(here, h)
            for h in walls
        ):
            return None
        nxt = side.step(here)
        if not gmap.contains(nxt) or gmap.is_blocked(nxt):
            return None
        ctx.log(f"ExploreLabyrinth: {gmap.report(here)} {side.name} is the start's only way out")
        return side

    @staticmethod
    def _doubtful_walls(ctx: Context) -> list[tuple[Cell, Heading]]:
        """Walls seen only on the move between a visited cell and one never visited."""
        gmap = ctx.map
        return [(c, h) for c, h in _towards_unvisited(gmap) if gmap.doubtful(c, h, FRONT)]

    def _last_looks(self, ctx: Context) -> list[tuple[Cell, Heading]]:
        """With company, every wall still shutting off cells never visited, looked at once more.

        A robot standing still just beyond a side reads exactly like its wall, to a look
        from the centre as to a glance, and with no sighting near, nothing marked it: a
        robot waiting beyond the only way into the target's dead end shut the target off
        for good (the real simulator, three robots).  So before the search ends or waits,
        each such wall is doubted, as if read with company near long enough ago, and
        looked at again, once in the run: what stood there has moved on by now.
        """
        if ctx.obstacle_at is None:
            return []  # alone: the walls are walls
        gmap = ctx.map
        walls = [
            (c, h)
            for c, h in _towards_unvisited(gmap)
            if gmap.connection(c, h) is EdgeState.OCCUPIED
            and gmap.confidence(c, h) < OUTER
            and line_key(c, h) not in self._looked_last
        ]
        since = ctx.elapsed - ctx.config.obstacles.doubt_s
        for c, h in walls:
            self._looked_last.add(line_key(c, h))
            gmap.doubt(c, h, since)
        if walls:
            ctx.log(f"ExploreLabyrinth: looking again at {len(walls)} walls that shut off the rest")
        return walls

    # -- helpers ----------------------------------------------------------------------

    def _rechecks(self, ctx: Context) -> list[tuple[Cell, Heading]]:
        """Doubted walls between a visited cell and one never visited, to be looked at again
        like an unknown side (``obstacles.recheck_doubts``), once per doubt.

        A robot standing across a line reads exactly like its wall; doubted, such a wall
        was looked at again only when it decided a proof or nothing else was left, so a
        phantom across the target's corridor kept a robot searching the rest of the lab
        until its time ran out (the real simulator, five robots).  Not before the doubt is
        ``obstacles.suspect_s`` old: the stop that wrote it would only read it again.
        """
        cfg = ctx.config.obstacles
        gmap = ctx.map
        if not cfg.recheck_doubts or not ctx.company or not gmap.doubted_walls:
            return []
        out = []
        for c, h in _towards_unvisited(gmap):
            since = gmap.doubted_since(c, h)
            if (
                since is None
                or ctx.elapsed - since < cfg.suspect_s
                or (line_key(c, h), since) in self._rechecked
                or gmap.is_blocked(h.step(c))
            ):
                continue
            out.append((c, h))
        return out

    def _confirms(self, ctx: Context, cell: Cell) -> bool:
        """Whether settling a doubted wall as a wall confirms it: as a look from the centre
        does in the survey, only once the doubt is ``obstacles.suspect_s`` old and nothing
        is seen near the side just now.

        Confirmed at once, a doubt written a moment before by the same stop was gone
        before anything could look again: another robot standing across the line in
        front (7.5 cm, where the wall would read 13) was settled and confirmed 0.35 s
        after it was doubted, a phantom wall across the target's corridor (the real
        simulator, five robots; that robot timed out).
        """
        assert self.side is not None
        since = ctx.map.doubted_since(cell, self.side)
        return (
            since is not None
            and ctx.elapsed - since >= ctx.config.obstacles.suspect_s
            and not ctx.wall_suspect(cell, self.side)
        )

    def _doubted_now(self, ctx: Context, cell: Cell) -> bool:
        """A wall this look has just read with company near: doubtful, but no reason to wait
        here now; it is looked at again when it decides a route."""
        assert self.side is not None
        since = ctx.map.doubted_since(cell, self.side)
        return (
            since is not None
            and since >= self._look_from
            and ctx.map.confidence(cell, self.side) >= FRONT
        )

    def _discover(self, ctx: Context, side: Heading) -> WheelTargets:
        self.state = self.State.DISCOVERING
        self.side = side
        self._look_from = ctx.elapsed
        self.looks = 0
        self.settled = 0
        return self._discovering(ctx)

    def _move(self, ctx: Context, here: Cell, nxt: Cell) -> WheelTargets:
        return self._drive(ctx, [here, nxt])

    def _drive(self, ctx: Context, cells: list[Cell]) -> WheelTargets:
        """Drive the known way ``cells`` (from here) to its last cell, and explore from there."""
        self.state = self.State.MOVING
        self.cells = cells
        self._short = False
        known = ctx.config.motion.known_route
        self._known_until = len(cells) - 2 if known.enabled and known.frontier else 0
        self._open_at = ctx.map.version
        self.next_cell = cells[-1]
        self.direction = Heading.between(cells[-2], cells[-1])
        return self._moving(ctx)

    def _unvisited_neighbour(self, ctx: Context, here: Cell) -> Cell | None:
        for side in prefer_order(ctx.heading):
            nxt = side.step(here)
            if ctx.map.passable(here, side) and ctx.map.cell_state(nxt) is EdgeState.UNDEFINED:
                return nxt
        return None


def _look_cost(ctx: Context) -> Callable[[Cell, Heading | None], float] | None:
    """The turn a frontier's look still needs, counted in choosing the nearest frontier."""
    behaviours = ctx.config.behaviours
    if not behaviours.explore_look_turns:
        return None
    return look_turns(ctx.map, behaviours.explore_turn_cost)


def _front(ctx: Context) -> int:
    sensors = ctx.config.robot.ir_sensors
    return next(i for i, s in enumerate(sensors) if s.name == "front")


def dead_end_short_m(ctx: Context) -> float:
    """How far before a dead end's centre the explorer stops.

    From there the ground sensors must still be well over the cell's target area,
    were it the target: a CiberRato target disc is seen only within 11 cm of its
    centre by a sensor at the robot's centre, so the MR32's 10 cm would leave
    about a centimetre for the pose's own error, and a target in a dead end could
    go unseen.
    """
    cfg = ctx.config.behaviours
    seen_within = ctx.geometry.area_size_m / 2 + ctx.config.robot.ground_sensor_forward_m
    return max(0.0, min(cfg.explore_dead_end_m, seen_within - cfg.explore_dead_end_floor_m))


def _towards_unvisited(gmap: GridMap) -> Iterator[tuple[Cell, Heading]]:
    """Each side between a visited cell and a cell of the map never visited."""
    for c in gmap.cells():
        if gmap.cell_state(c) is EdgeState.FREE:
            for h in Heading:
                n = h.step(c)
                if gmap.contains(n) and gmap.cell_state(n) is EdgeState.UNDEFINED:
                    yield c, h
