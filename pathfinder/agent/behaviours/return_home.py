"""ReturnHome: always ready on the way home; it hands FollowPath the route.

The route starts at the target cell (the robot may have stopped at the edge of
the target's black square, still in the cell before it) and is the shortest
the map knows.  With the default strategy the map has by then proved it is
the shortest there is.  A robot that is neither on nor next to the target (a route
taken and interrupted, or the pose moved it) goes on from its own cell: a route
from the target would not start next to it, and FollowPath would drop it again.
Nor does one whose arena took the return at the target already and that goes home
from where its proof ended (``proof.home_from_here``): it starts from its own cell.
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.agent.planner import PathPurpose, path_home
from pathfinder.agent.proof import home_from_here


class ReturnHome(Behaviour):
    name = "ReturnHome"
    description = "Returns the robot to the starting position field"

    class State(StrEnum):
        IDLE = "idle"
        ROUTED = "routed"  # FollowPath has the route
        NO_WAY_HOME = "no known way home"

    initial = State.IDLE

    def test(self, ctx: Context) -> bool:
        return True

    def execute(self, ctx: Context) -> WheelTargets:
        origin = ctx.cell
        target = ctx.target_cell
        if (
            self.state is not self.State.ROUTED  # taken and interrupted: go on from here
            and target is not None
            and not home_from_here(ctx)  # the arena took the return: home from here
            and abs(target[0] - origin[0]) + abs(target[1] - origin[1]) <= 1
        ):
            origin = target
        route = path_home(
            ctx.map, origin, heading=ctx.heading, turn_cost=ctx.config.behaviours.turn_cost
        )
        if route is None and ctx.map.blocked:
            # An obstacle, not a wall, stands in the way: wait for it (the block lifts).
            self.state, self.detail = self.State.IDLE, "waiting for the way home to clear"
            return STOP
        if route is None:
            self.state = self.State.NO_WAY_HOME
            ctx.log("ReturnHome: no known way home")
            return STOP
        cells = list(route.cells)
        if origin == ctx.cell:
            cells = cells[1:] or [origin]
        ctx.set_path(cells, PathPurpose.HOME)
        self.state = self.State.ROUTED
        ctx.log(f"ReturnHome: {route.moves} cells home from {ctx.map.report(origin)}")
        return STOP
