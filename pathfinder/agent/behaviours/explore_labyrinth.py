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
optimistic route between target and start is: once the route with unknowns
open costs no less than the known one, the known route is the shortest there
is, and the explorer heads back to the target to start the return.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase, ProofStatus
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.motion import STOP, RouteDriver, WheelTargets, rotate_in_place
from pathfinder.agent.planner import (
    Path,
    path_between,
    prove_route,
    shortest_path,
    turning_cells,
)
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
        self.direction: Heading | None = None
        self._proof_started = False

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
            self.route = RouteDriver(
                [ctx.centre(c) for c in turning_cells(self.cells)],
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
        targets = self.route.step(
            ctx.pose,
            ctx.motion,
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
        for side in sides:
            step = side.step(nxt)
            if not (
                gmap.passable(nxt, side)
                and gmap.contains(step)
                and gmap.cell_state(step) is EdgeState.UNDEFINED
            ):
                continue
            radius = None
            if side is not direction:  # the corner, if there is still room to take it
                radius = self.route.corner_radius(
                    ctx.pose,
                    ctx.motion,
                    ctx.config.robot.wheel_base_m,
                    ctx.speed,
                    ctx.omega,
                    turn=1 if side is direction.left else -1,
                )
                if radius is None:
                    return  # too late for the way a stop would choose: decide when stopped
            self.route.append(ctx.centre(step), radius)
            self.cells.append(step)
            self.next_cell, self.direction = step, side
            return

    def _still_open(self, ctx: Context) -> bool:
        """Whether the rest of the route is still open (a look on the way may shut it)."""
        gmap = ctx.map
        if gmap.version == self._open_at:
            return True
        here = ctx.cell
        rest = self.cells[self.cells.index(here) :] if here in self.cells else self.cells
        for a, b in itertools.pairwise(rest):
            if not gmap.passable(a, Heading.between(a, b)):
                ctx.log(f"ExploreLabyrinth: {gmap.report(a)}→{gmap.report(b)} is blocked now")
                return False
        self._open_at = gmap.version
        return True

    def _discovering(self, ctx: Context) -> WheelTargets:
        assert self.side is not None
        cell = ctx.cell
        state = ctx.map.connection(cell, self.side)
        if state is EdgeState.FREE or (
            state is EdgeState.OCCUPIED and not ctx.map.doubtful(cell, self.side, FRONT)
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
                wall_cm = stopped_wall_cm(ctx.geometry, sensor)
                mid = (survey.front_wall_cm + survey.front_free_cm) / 2
                suspect = (
                    front < mid
                    and ctx.config.obstacles.enabled
                    and ctx.wall_suspect(cell, self.side)
                )
                if suspect or stopped_obstacle(front, wall_cm, survey, ctx.config.obstacles):
                    # Something that is no wall stands there: look elsewhere for now.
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
                ctx.map.set_connection(cell, self.side, state, FRONT)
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
        unknown = _open_to_look(gmap, here)
        if unknown:
            return self._discover(ctx, _prefer(ctx.heading, unknown))
        step = self._unvisited_neighbour(ctx, here)
        if step is not None:
            return self._move(ctx, here, step)
        route = shortest_path(
            gmap,
            [here],
            self._frontier(ctx, lambda _c: True),
            heading=ctx.heading,
            turn_cost=ctx.config.behaviours.explore_turn_cost,  # nearest in time, not in cells
        )
        if route is None:
            # Before giving up, look again at every wall only glanced at on the move that
            # shuts off cells never visited: one misread wall must not end the search.
            doubt = self._doubtful_walls(ctx)
            if doubt:
                mine = [h for (c, h) in doubt if c == here]
                if mine:
                    return self._discover(ctx, _prefer(ctx.heading, mine))
                cells = {c for (c, _h) in doubt}
                route = shortest_path(gmap, [here], cells.__contains__, heading=ctx.heading)
                if route is not None:
                    ctx.set_path(list(route.cells[1:]), "verify")
                    return STOP
        if route is None and gmap.blocked:
            # Obstacles, not walls, stand between the robot and what is left: wait for them.
            self.detail = "waiting for an obstacle to move"
            return STOP
        if route is None:
            ctx.phase = Phase.EXHAUSTED
            ctx.log("ExploreLabyrinth: everything reachable is explored and no target was found")
            self.state = self.State.EXHAUSTED
            return STOP
        # The explorer drives to the frontier itself, so that once there it drives on
        # (the look-ahead) instead of stopping at the end of another behaviour's path.
        if route.moves == 0:  # in a cell not yet entered far enough to count: centre in it
            ctx.set_path([here], "explore")
            return STOP
        return self._drive(ctx, list(route.cells))

    def _proving(self, ctx: Context) -> WheelTargets:
        gmap = ctx.map
        here = ctx.cell
        target = ctx.target_cell
        assert target is not None
        turn_cost = ctx.config.behaviours.turn_cost  # the proof compares routes home by length
        travel = ctx.config.behaviours.explore_turn_cost  # legs the robot drives: by time
        # With ``behaviours.proof_checks_glances`` a proof never rests on a wall only
        # glanced at on the move: it looks at each such wall that would otherwise allow a
        # shorter route.  Off by default: on the example mazes it more than doubled the
        # robot time, and the moving looks' voting keeps those walls right.
        certain = FRONT if ctx.config.behaviours.proof_checks_glances else 0
        proof = prove_route(gmap, [target], turn_cost=turn_cost, doubt_below=certain)
        if proof.optimistic is None and certain < FRONT:
            # Even with every unknown open the map shuts the target off from the start, yet
            # the robot drove from one to the other: a wall only glanced at on the move is
            # wrong.  Prove as if the glances were open, so the proof looks at them again.
            certain = FRONT
            proof = prove_route(gmap, [target], turn_cost=turn_cost, doubt_below=certain)
        if ctx.proof is not None and proof.known is None:
            # A wall seen since (a misread, or a glance corrected) cut the proven route:
            # the proof no longer holds.  Prove again from what the map says now.
            ctx.log("ExploreLabyrinth: the proven route home is blocked now; proving again")
            ctx.proof = None
        if ctx.proof is None and proof.proven:
            ctx.proof = ProofStatus.COMPLETE if self._proof_started else ProofStatus.NOT_NEEDED
        self._proof_started = True
        if ctx.proof is not None:
            if here == target and ctx.off_centre() <= ctx.config.behaviours.home_tolerance_m:
                assert proof.known is not None
                ctx.log(f"route home {ctx.proof.value}: {proof.known.moves} cells")
                ctx.phase = Phase.RETURNING
                return STOP
            route = path_between(gmap, here, target, heading=ctx.heading, turn_cost=travel)
            if route is not None:
                ctx.set_path(list(route.cells[1:]) or [target], "to target")
            return STOP
        if proof.optimistic is None:
            # Walls looked at squarely cut the way too: nothing the proof could look at would
            # mend that.  Explore on (a look from elsewhere may), and say so.
            ctx.log("ExploreLabyrinth: the map shuts the start off from the target; exploring on")
            return self._explore_anything(ctx, travel)
        on_route = proof.optimistic.cells
        wanted = {
            (a, Heading.between(a, b))
            for a, b in itertools.pairwise(on_route)
            if gmap.connection(a, Heading.between(a, b)) is EdgeState.UNDEFINED
            or gmap.doubtful(a, Heading.between(a, b), certain)
        }
        wanted |= {(b, h.opposite) for (a, h) in list(wanted) for b in [h.step(a)]}
        here_unknown = [
            h for (c, h) in wanted if c == here and gmap.cell_state(c) is EdgeState.FREE
        ]
        if here_unknown:
            return self._discover(ctx, _prefer(ctx.heading, here_unknown))
        cells = set(on_route)

        def goal(c: Cell) -> bool:
            if gmap.cell_state(c) is not EdgeState.FREE:
                return c in cells
            return any(cc == c for (cc, _h) in wanted)

        route = shortest_path(gmap, [here], goal, heading=ctx.heading, turn_cost=travel)
        if route is not None and not self._fits(ctx, route.cells, proof.known):
            ctx.proof = ProofStatus.CUT_SHORT
            ctx.log(
                f"proof cut short at {ctx.elapsed:.0f} s: exploring {route.cells[-1]} would not "
                f"leave time to be home; returning by the best known route"
            )
            return STOP
        if route is None or route.moves == 0:
            # nothing on the optimistic route is reachable yet: explore anything
            return self._explore_anything(ctx, travel)
        ctx.set_path(list(route.cells[1:]) or [here], "prove")
        return STOP

    def _explore_anything(self, ctx: Context, travel: float) -> WheelTargets:
        """While proving: head for the nearest frontier, or end the proof if none is left."""
        here = ctx.cell
        route = shortest_path(
            ctx.map,
            [here],
            self._frontier(ctx, lambda _c: True),
            heading=ctx.heading,
            turn_cost=travel,
        )
        if route is None and ctx.map.blocked:
            return STOP  # an obstacle stands in the way for now: wait for it
        if route is None:
            # Nothing left to explore that the robot can reach: no route it
            # could ever drive is shorter than the known one.
            ctx.log("ExploreLabyrinth: everything reachable explored; the known route stands")
            ctx.proof = ProofStatus.COMPLETE
            return STOP
        ctx.set_path(list(route.cells[1:]) or [here], "prove")
        return STOP

    @staticmethod
    def _doubtful_walls(ctx: Context) -> list[tuple[Cell, Heading]]:
        """Walls seen only on the move between a visited cell and one never visited."""
        gmap = ctx.map
        return [
            (c, h)
            for c in gmap.cells()
            if gmap.cell_state(c) is EdgeState.FREE
            for h in Heading
            if gmap.contains(h.step(c))
            and gmap.cell_state(h.step(c)) is EdgeState.UNDEFINED
            and gmap.doubtful(c, h, FRONT)
        ]

    @staticmethod
    def _fits(ctx: Context, leg: tuple[Cell, ...], home: Path | None) -> bool:
        """Whether driving ``leg``, back to the target and then home still beats the limit."""
        if ctx.time_left is None:
            return True
        target = ctx.target_cell
        assert target is not None
        timer = ctx.timer
        seconds = timer.route_s(leg, ctx.heading, known=False)
        back = path_between(ctx.map, leg[-1], target)
        if back is not None:
            seconds += timer.route_s(
                back.cells, Heading.between(leg[-2], leg[-1]) if len(leg) > 1 else None
            )
        if home is not None:
            seconds += timer.route_s(home.cells)
        return ctx.fits(seconds)

    # -- helpers ----------------------------------------------------------------------

    def _discover(self, ctx: Context, side: Heading) -> WheelTargets:
        self.state = self.State.DISCOVERING
        self.side = side
        self.looks = 0
        self.settled = 0
        return self._discovering(ctx)

    def _move(self, ctx: Context, here: Cell, nxt: Cell) -> WheelTargets:
        return self._drive(ctx, [here, nxt])

    def _drive(self, ctx: Context, cells: list[Cell]) -> WheelTargets:
        """Drive the known way ``cells`` (from here) to its last cell, and explore from there."""
        self.state = self.State.MOVING
        self.cells = cells
        self._open_at = ctx.map.version
        self.next_cell = cells[-1]
        self.direction = Heading.between(cells[-2], cells[-1])
        return self._moving(ctx)

    def _unvisited_neighbour(self, ctx: Context, here: Cell) -> Cell | None:
        for side in _prefer_order(ctx.heading):
            nxt = side.step(here)
            if ctx.map.passable(here, side) and ctx.map.cell_state(nxt) is EdgeState.UNDEFINED:
                return nxt
        return None

    @staticmethod
    def _frontier(ctx: Context, allowed: Callable[[Cell], bool]) -> Callable[[Cell], bool]:
        gmap = ctx.map

        def is_frontier(c: Cell) -> bool:
            if not allowed(c):
                return False
            if gmap.is_blocked(c):
                return False
            return gmap.cell_state(c) is EdgeState.UNDEFINED or bool(_open_to_look(gmap, c))

        return is_frontier


def _front(ctx: Context) -> int:
    sensors = ctx.config.robot.ir_sensors
    return next(i for i, s in enumerate(sensors) if s.name == "front")


def _open_to_look(gmap: GridMap, cell: Cell) -> list[Heading]:
    """The unknown sides of ``cell`` worth a look now: not those an obstacle stands behind."""
    sides = gmap.undefined_sides(cell)
    if sides and gmap.blocked:
        return [h for h in sides if not gmap.is_blocked(h.step(cell))]
    return sides


def _prefer_order(heading: Heading) -> list[Heading]:
    """Straight on first, then left, right, back: fewest turns."""
    return [heading, heading.left, heading.right, heading.opposite]


def _prefer(heading: Heading, sides: list[Heading]) -> Heading:
    order = _prefer_order(heading)
    return min(sides, key=order.index)
