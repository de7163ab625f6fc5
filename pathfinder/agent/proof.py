"""The proof that the known route home is the shortest there is, and what to look at for it.

Once the target is found (the default ``proven`` strategy) the robot only
explores what lies on the *optimistic* route between target and start: the
route with every unknown side taken as open.  Once that route costs no more
than the known one, nothing still unknown could make a shorter way home, so
the known route is proven and the robot heads back to the target to start
the return.  Under a time limit the proof is cut short when the next look
would not leave time to be home.

Where the arena has taken the return already (CiberRato accepts the
ReturningLed on the target's first visit) the drive back earns nothing: from
then on only the distance left home counts.  With ``behaviours.return_from``
the robot then goes home from where it stands once its proof is done (by
default only when the run has company: the way back into the target's dead
end is where the other robots queue).

``RouteProof.step`` decides the proof's next step each time the explorer has
nothing in hand: a side of this cell to look at (the explorer looks), or a
path for FollowPath to drive; the explorer otherwise only explores.
"""

from __future__ import annotations

import itertools

from pathfinder.agent.behaviours.blackboard import Context, Phase, ProofStatus
from pathfinder.agent.config import ReturnFrom
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.planner import (
    Path,
    PathPurpose,
    Proof,
    frontier,
    path_between,
    path_home,
    prefer,
    prove_route,
    shortest_path,
)
from pathfinder.agent.survey import FRONT
from pathfinder.types import Cell, EdgeState, Heading


def home_from_here(ctx: Context) -> bool:
    """Whether the return starts where the robot stands rather than back at the target.

    Only where the arena has credited the return already (``Observation.return_credited``),
    and then as ``behaviours.return_from`` says: with company, or always."""
    if not ctx.return_credited:
        return False
    how = ctx.config.behaviours.return_from
    return how is ReturnFrom.always or (how is ReturnFrom.company and ctx.company)


class RouteProof:
    """The proof of one run: whether it has begun (so a proof found at once is "not needed")."""

    def __init__(self) -> None:
        self.started = False
        self.leg: tuple[Cell, ...] | None = None  # a leg for the explorer to drive, from here

    @staticmethod
    def _prove(ctx: Context) -> tuple[Proof, int]:
        """The proof as the map stands, and the confidence below which a wall counts as open."""
        gmap = ctx.map
        target = ctx.target_cell
        assert target is not None
        turn_cost = ctx.config.behaviours.turn_cost  # the proof compares routes home by length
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
        return proof, certain

    def ahead(self, ctx: Context, cell: Cell, heading: Heading) -> tuple[Cell, ...] | None:
        """The proof's next leg from ``cell`` (entered facing ``heading``) if no stop is needed.

        Stopped in ``cell``, the proof would look at a side of it that the
        optimistic route crosses, or drive on towards the nearest cell it still
        needs.  When the sides crossed there are known already (read on the
        approach), that leg is known now, so the explorer takes it on without
        the stop; proven by what was read on the way in, the leg is the way back
        to the target (none where the robot goes home from there, ``home_from_here``:
        the stop starts the return).  None: a stop there decides (a look, no leg).
        """
        if not self.started or ctx.proof is not None:
            return None
        proof, certain = self._prove(ctx)
        gmap = ctx.map
        travel = ctx.config.behaviours.explore_turn_cost
        if proof.proven:
            if home_from_here(ctx):
                return None  # the stop there starts the return, from there
            # Proven by what was read on the way in: a stop there would head back to the
            # target (the return starts there), so head there now.
            target = ctx.target_cell
            assert target is not None
            back = path_between(gmap, cell, target, heading=heading, turn_cost=travel)
            return back.cells if back is not None and back.moves > 0 else None
        if proof.optimistic is None:
            return None
        wanted = _wanted(gmap, proof.optimistic.cells, certain)
        if any(c == cell for (c, _h) in wanted):
            return None
        cells = set(proof.optimistic.cells)

        def goal(c: Cell) -> bool:
            if c == cell:
                return False  # entered already
            if gmap.cell_state(c) is not EdgeState.FREE:
                return c in cells
            return any(cc == c for (cc, _h) in wanted)

        route = shortest_path(gmap, [cell], goal, heading=heading, turn_cost=travel)
        if route is None or route.moves == 0 or not _fits(ctx, route.cells, proof.known):
            return None
        return route.cells

    def step(self, ctx: Context) -> Heading | None:
        """The side of this cell the proof wants looked at, or None: stand.

        Standing, a path may have been set for FollowPath (to what the proof
        wants looked at, or back to the target once proven), or the phase
        changed to the return.
        """
        gmap = ctx.map
        here = ctx.cell
        target = ctx.target_cell
        assert target is not None
        travel = ctx.config.behaviours.explore_turn_cost  # legs the robot drives: by time
        self.leg = None
        proof, certain = self._prove(ctx)
        if ctx.proof is not None and proof.known is None:
            # A wall seen since (a misread, or a glance corrected) cut the proven route:
            # the proof no longer holds.  Prove again from what the map says now.
            ctx.log("ExploreLabyrinth: the proven route home is blocked now; proving again")
            ctx.proof = None
        if ctx.proof is None and proof.proven:
            ctx.proof = ProofStatus.COMPLETE if self.started else ProofStatus.NOT_NEEDED
        self.started = True
        if ctx.proof is not None:
            if here == target and ctx.off_centre() <= ctx.config.behaviours.home_tolerance_m:
                assert proof.known is not None
                ctx.log(f"route home {ctx.proof.value}: {proof.known.moves} cells")
                ctx.phase = Phase.RETURNING
                return None
            if home_from_here(ctx):
                # The arena took the return at the target already: going back there earns
                # nothing, and with company it is a second trip into the target's dead end.
                turn_cost = ctx.config.behaviours.turn_cost  # as ReturnHome plans it
                home = path_home(gmap, here, heading=ctx.heading, turn_cost=turn_cost)
                moves = "no known" if home is None else f"{home.moves} cells"
                ctx.log(
                    f"route home {ctx.proof.value}: {moves} home from {gmap.report(here)}, not "
                    f"via the target (the return was credited there already)"
                )
                ctx.phase = Phase.RETURNING
                return None
            route = path_between(gmap, here, target, heading=ctx.heading, turn_cost=travel)
            if route is not None:
                ctx.set_path(list(route.cells[1:]) or [target], PathPurpose.TO_TARGET)
            return None
        if proof.optimistic is None:
            # Walls looked at squarely cut the way too: nothing the proof could look at would
            # mend that.  Explore on (a look from elsewhere may), and say so.
            ctx.log("ExploreLabyrinth: the map shuts the start off from the target; exploring on")
            return self._explore_anything(ctx, travel)
        on_route = proof.optimistic.cells
        wanted = _wanted(gmap, on_route, certain)
        here_unknown = [
            h for (c, h) in wanted if c == here and gmap.cell_state(c) is EdgeState.FREE
        ]
        if here_unknown:
            return prefer(ctx.heading, here_unknown)
        cells = set(on_route)

        def goal(c: Cell) -> bool:
            if gmap.cell_state(c) is not EdgeState.FREE:
                return c in cells
            return any(cc == c for (cc, _h) in wanted)

        route = shortest_path(gmap, [here], goal, heading=ctx.heading, turn_cost=travel)
        if route is not None and not _fits(ctx, route.cells, proof.known):
            ctx.proof = ProofStatus.CUT_SHORT
            ctx.log(
                f"proof cut short at {ctx.elapsed:.0f} s: exploring {route.cells[-1]} would not "
                f"leave time to be home; returning by the best known route"
            )
            return None
        if route is None or route.moves == 0:
            # nothing on the optimistic route is reachable yet: explore anything
            return self._explore_anything(ctx, travel)
        self._drive(ctx, route.cells)
        return None

    def _drive(self, ctx: Context, cells: tuple[Cell, ...]) -> None:
        """A leg of at least one move: the explorer's to drive (on the move) or FollowPath's."""
        if ctx.config.behaviours.proof_on_the_move:
            self.leg = cells
        else:
            ctx.set_path(list(cells[1:]), PathPurpose.PROVE)

    def _explore_anything(self, ctx: Context, travel: float) -> Heading | None:
        """Head for the nearest frontier, or end the proof if none is left."""
        here = ctx.cell
        route = shortest_path(
            ctx.map, [here], frontier(ctx.map), heading=ctx.heading, turn_cost=travel
        )
        if route is None and ctx.map.blocked:
            # An obstacle stands in the way for now: wait for it, at most ``block_s``.
            ctx.map.lift_blocks_seen_before(ctx.elapsed - ctx.config.obstacles.block_s)
            return None
        if route is None:
            # Nothing left to explore that the robot can reach: no route it
            # could ever drive is shorter than the known one.
            ctx.log("ExploreLabyrinth: everything reachable explored; the known route stands")
            ctx.proof = ProofStatus.COMPLETE
            return None
        if route.moves == 0:
            ctx.set_path([here], PathPurpose.PROVE)
        else:
            self._drive(ctx, route.cells)
        return None


def _wanted(gmap: GridMap, on_route: tuple[Cell, ...], certain: int) -> set[tuple[Cell, Heading]]:
    """The sides the optimistic route crosses that are unknown (or too doubtful), both ways."""
    wanted = {
        (a, Heading.between(a, b))
        for a, b in itertools.pairwise(on_route)
        if gmap.connection(a, Heading.between(a, b)) is EdgeState.UNDEFINED
        or gmap.doubtful(a, Heading.between(a, b), certain)
    }
    wanted |= {(b, h.opposite) for (a, h) in list(wanted) for b in [h.step(a)]}
    if gmap.blocked:
        # Not a side an obstacle stands behind, for now: a look there sees the obstacle
        # and decides nothing (a proof looked at one for 100 s, once a second).
        wanted = {(c, h) for (c, h) in wanted if not gmap.is_blocked(h.step(c))}
    return wanted


def _fits(ctx: Context, leg: tuple[Cell, ...], home: Path | None) -> bool:
    """Whether driving ``leg``, back to the target and then home still beats the limit.

    Going home from where the proof ends (``home_from_here``), the way home is timed from
    the leg's end, not via the target."""
    if ctx.time_left is None:
        return True
    target = ctx.target_cell
    assert target is not None
    timer = ctx.timer
    seconds = timer.route_s(leg, ctx.heading, known=False)
    heading = Heading.between(leg[-2], leg[-1]) if len(leg) > 1 else None  # at the leg's end
    if home_from_here(ctx):
        # the route ReturnHome will take from there (behaviours.turn_cost, as it plans)
        turn_cost = ctx.config.behaviours.turn_cost
        direct = path_home(ctx.map, leg[-1], heading=heading, turn_cost=turn_cost)
        if direct is not None:
            return ctx.fits(seconds + timer.route_s(direct.cells, heading))
    back = path_between(ctx.map, leg[-1], target)
    if back is not None:
        seconds += timer.route_s(back.cells, heading)
    if home is not None:
        seconds += timer.route_s(home.cells)
    return ctx.fits(seconds)
