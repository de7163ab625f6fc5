"""GiveWay: held up by an obstacle that is not a wall, make room for it or go round it.

The agent asks for it (``ctx.give_way``) once an obstacle ahead has held the
robot up for its patience, having blocked the obstacle's cell for a while.  If
the way the robot was going can go round that cell, there is nothing to do:
the behaviour that owns the route re-plans around it.  Otherwise, as when two
robots meet head-on in a one-cell corridor, the robot backs off to the nearest
place to pass — the nearest cell off the line it was driving along, through
sides known open —
waits there, then lifts the block and carries on.  Held up again by the same
cell from the same place after "going round" it, the way round did not take
(the route's owner came back the same way): then it backs off as well.  Robots of lower rank run out
of patience first, so of two robots facing each other one gives way and the
other drives on: no deadlock; and the one that gave way waits for the other to
pass before it tries again: no livelock.

Held up again on the way to the place to pass (a third robot behind it), it used
to wait where it stood — on the default lab, in the target's only exit, with the
robot at the target waiting for it.  With ``obstacles.pass_round`` it backs off
to another place to pass round the new block, or, with none, waits for the way
there to clear (at most ``block_s``) and backs off on; and a robot with no place
to pass at all tries its way again after its wait even where the cell was found
held before, rather than standing out a block of up to 96 s.

With ``obstacles.pass_at_junction`` the place to pass is the nearest cell off the line
entered from a junction: the nearest cell off the line round a bend is still in the
corridor the other robot comes along, it followed there, and the two gave way to each
other by turns down the L of the default lab ((6, 0), (7, 0)).
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.agent.planner import shortest_path, way_to_a_branch
from pathfinder.agent.route import RouteDriver
from pathfinder.types import Cell, Heading


class GiveWay(Behaviour):
    name = "GiveWay"
    description = "Makes way for an obstacle that is not a wall"

    class State(StrEnum):
        IDLE = "idle"
        BACKING = "backing off"  # to the place to pass
        WAITING = "waiting"  # there, for the obstacle to pass

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self.driver: RouteDriver | None = None
        self.until = 0.0
        self.blocked: Cell | None = None
        # (where, what) of the last "going round": held up there by it again, the way
        # round did not take (the route's owner came back the same way), so make room.
        self.went_round: tuple[Cell, Cell] | None = None
        # The line given way off: (across, the row or column), kept for a place to pass
        # looked for again on the way; the cell that held the robot up on its way there;
        # places looked for again; whether there was no place to pass at all.
        self.line: tuple[bool, int] | None = None
        self.held_by: Cell | None = None
        self.replans = 0
        self.nowhere = False

    def reset(self) -> None:
        super().reset()
        self.driver = None
        self.until = 0.0
        self.blocked = None
        self.line = None
        self.held_by = None
        self.replans = 0
        self.nowhere = False

    def test(self, ctx: Context) -> bool:
        return self.state is not self.State.IDLE or ctx.give_way is not None

    def initialise(self, ctx: Context) -> None:
        self.state = self.State.IDLE

    def terminate(self, ctx: Context) -> None:
        if self.state is not self.State.IDLE:
            self._done(ctx)

    def execute(self, ctx: Context) -> WheelTargets:
        if self.state is self.State.IDLE:
            return self._start(ctx)
        if self.state is self.State.BACKING:
            assert self.driver is not None
            if ctx.give_way is not None and ctx.give_way != self.blocked:
                held, ctx.give_way = ctx.give_way, None
                if ctx.config.obstacles.pass_round > 0:
                    return self._round(ctx, held)
                # held up again on the way back: stay where there is room
                return self._wait(ctx)
            targets = self.driver.step(
                ctx.pose,
                ctx.motion,
                wheel_base_m=ctx.config.robot.wheel_base_m,
                omega=ctx.omega,
                speed_mps=ctx.speed,
            )
            if not self.driver.arrived:
                return targets
            return self._wait(ctx)
        if self.held_by is not None and not ctx.map.is_blocked(self.held_by):
            # the way to a place to pass is clear again (the block lifted or was seen empty)
            self.held_by = None
            route = self._passing_route(ctx)
            if route is not None:
                return self._back_off(ctx, route, "on to")
        if ctx.elapsed < self.until:
            return STOP
        self._done(ctx)
        return STOP

    def _start(self, ctx: Context) -> WheelTargets:
        blocked = ctx.give_way
        ctx.give_way = None
        assert blocked is not None
        self.blocked = blocked
        gmap, here = ctx.map, ctx.cell
        again = self.went_round == (here, blocked)
        if not again and self._can_go_round(ctx):
            ctx.log(f"GiveWay: going round {gmap.report(blocked)}")
            self.blocked = None
            self.went_round = (here, blocked)
            return STOP
        self.went_round = None
        try:
            towards = Heading.between(here, blocked)
        except ValueError:
            towards = ctx.heading
        across = towards in (Heading.E, Heading.W)
        self.line = (across, here[1] if across else here[0])
        route = self._passing_route(ctx)
        if route is None:
            ctx.log(f"GiveWay: no place to pass {gmap.report(blocked)}; waiting")
            self.nowhere = True
            return self._wait(ctx)
        return self._back_off(ctx, route, "to")

    def _passing_route(self, ctx: Context) -> tuple[Cell, ...] | None:
        """The way to the nearest place to pass: a cell off the line the obstacle comes
        along, through sides known open (a cell never entered will do: the way into it is
        open), round every cell blocked now.  None: there is none, or the robot is in one."""
        assert self.line is not None
        across, line = self.line

        def passing_place(c: Cell) -> bool:
            return c[1] != line if across else c[0] != line

        if ctx.config.obstacles.pass_at_junction:
            # Off the line round a bend is still in the corridor the other comes along: it
            # follows there, and the two give way to each other by turns (the L of (6, 0)
            # and (7, 0) on the default lab).  Off the line at a junction, it drives by.
            cells = way_to_a_branch(
                ctx.map,
                ctx.cell,
                passing_place,
                seen_sides=ctx.config.obstacles.junction_seen_sides,
            )
            return None if cells is None or len(cells) < 2 else cells
        route = shortest_path(ctx.map, [ctx.cell], passing_place, heading=ctx.heading)
        return None if route is None or route.moves == 0 else route.cells

    def _back_off(self, ctx: Context, cells: tuple[Cell, ...], how: str) -> WheelTargets:
        gmap = ctx.map
        assert self.blocked is not None
        place, by = gmap.report(cells[-1]), gmap.report(self.blocked)
        ctx.log(f"GiveWay: backing off {how} {place} to let {by} by")
        self.driver = RouteDriver.through(
            list(cells),
            ctx.centre,
            ctx.geometry.cell_m / 2,
            start=ctx.pose,
            rejoin_m=ctx.config.motion.rejoin_m,
        )
        self.state, self.detail = self.State.BACKING, f"to {place}"
        return STOP

    def _round(self, ctx: Context, held: Cell) -> WheelTargets:
        """Held up by ``held`` on the way to the place to pass: another place round it, or
        wait (at most ``block_s``) for the way to clear, then back off on from there."""
        route = self._passing_route(ctx)  # ``held`` is blocked now: round it
        if route is not None and self.replans < ctx.config.obstacles.pass_round:
            self.replans += 1
            return self._back_off(ctx, route, f"round {ctx.map.report(held)} to")
        ctx.log(
            f"GiveWay: held up by {ctx.map.report(held)} on the way to a place to pass; "
            f"waiting for the way to clear"
        )
        self._wait(ctx)
        self.held_by = held
        self.until = ctx.elapsed + ctx.config.obstacles.block_s
        return STOP

    def _can_go_round(self, ctx: Context) -> bool:
        """Whether the way the robot was going still reaches its end around the block."""
        ahead = ctx.path
        if not ahead or ahead[-1] in (self.blocked, ctx.cell):
            return False  # nowhere else to be (at home, making room): back off
        return shortest_path(ctx.map, [ctx.cell], ahead[-1].__eq__, heading=ctx.heading) is not None

    def _wait(self, ctx: Context) -> WheelTargets:
        self.driver = None
        self.held_by = None
        self.until = ctx.elapsed + ctx.config.obstacles.give_way_wait_s
        self.state, self.detail = self.State.WAITING, "waiting for it to pass"
        return STOP

    def _done(self, ctx: Context) -> None:
        nowhere = self.nowhere and ctx.config.obstacles.pass_round > 0
        if self.blocked is not None and (nowhere or ctx.map.block_count(self.blocked) <= 1):
            # Let the owner of the route try that way again; a cell found held before
            # keeps its (longer) block: what stands there is in no hurry to move.  With
            # nowhere else to go (no place to pass) the robot tries again all the same: the
            # robot in its way may be waiting for it.
            ctx.map.unblock(self.blocked)
        self.reset()
