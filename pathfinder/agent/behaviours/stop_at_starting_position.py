"""StopAtStartingPosition: back at the start cell's centre on the way home; the run is done.

A robot that is done stands in its start cell for good (CiberRato scores it by how near
its start it finishes, and moves it no more).  If the start cell is the only way out of
a pocket, a robot that explored into the pocket is shut in for the rest of the run.  So
before it finishes, a robot that sees something that is not a wall in an open cell next
to its start makes room first: it blocks that cell and asks GiveWay to back off to a
place to pass, then comes home again (at most ``obstacles.home_yields`` times).
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.agent.planner import PathPurpose
from pathfinder.types import EdgeState, Heading

# Bound once: ``test`` runs every cycle of the way home.
_HOME, _RETURNING = Phase.HOME, Phase.RETURNING


class StopAtStartingPosition(Behaviour):
    name = "StopAtStartingPosition"
    description = "Stop when the robot is at the starting position"

    class State(StrEnum):
        IDLE = "idle"
        STOPPING = "stopping"
        HOME = "home"

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self.yields = 0  # times room was made at home (this run)

    def test(self, ctx: Context) -> bool:
        phase = ctx.phase
        if phase is _HOME:
            return True
        if phase is not _RETURNING or ctx.cell != ctx.map.start:
            return False
        if ctx.path and ctx.path[-1] == ctx.map.start and len(ctx.path) > 1:
            return False  # only passing through the start cell on a longer path
        if ctx.off_centre() > ctx.config.behaviours.home_tolerance_m:
            return False
        return not self._room_wanted(ctx)

    def _room_wanted(self, ctx: Context) -> bool:
        """Something not a wall stands next door, on an open side: make room before finishing.

        The cell is blocked and handed to GiveWay (a lower priority: it drives once this
        behaviour declines); while that block lasts, room is being made already.
        """
        home, gmap = ctx.map.start, ctx.map
        for cell in ctx.sighted:
            try:
                side = Heading.between(home, cell)
            except ValueError:
                continue  # not next door (or in the start cell itself)
            if gmap.connection(home, side) is not EdgeState.FREE:
                continue
            if gmap.is_blocked(cell):
                return True
            if self.yields >= ctx.config.obstacles.home_yields:
                return False
            self.yields += 1
            ctx.block(cell)
            ctx.give_way = cell
            ctx.log(f"home: {gmap.report(cell)} is held by something; making room first")
            return True
        return False

    def execute(self, ctx: Context) -> WheelTargets:
        self.state = self.State.STOPPING
        if ctx.still_cycles >= 1 and ctx.phase is not Phase.HOME:
            ctx.set_path([], PathPurpose.NONE)
            ctx.phase = Phase.HOME
            ctx.log("home: stopped at the starting position")
            self.state = self.State.HOME
        return STOP
