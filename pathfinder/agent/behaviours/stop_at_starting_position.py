"""StopAtStartingPosition: back at the start cell's centre on the way home; the run is done."""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.agent.planner import PathPurpose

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

    def test(self, ctx: Context) -> bool:
        phase = ctx.phase
        if phase is _HOME:
            return True
        if phase is not _RETURNING or ctx.cell != ctx.map.start:
            return False
        if ctx.path and ctx.path[-1] == ctx.map.start and len(ctx.path) > 1:
            return False  # only passing through the start cell on a longer path
        return ctx.off_centre() <= ctx.config.behaviours.home_tolerance_m

    def execute(self, ctx: Context) -> WheelTargets:
        self.state = self.State.STOPPING
        if ctx.still_cycles >= 1 and ctx.phase is not Phase.HOME:
            ctx.set_path([], PathPurpose.NONE)
            ctx.phase = Phase.HOME
            ctx.log("home: stopped at the starting position")
            self.state = self.State.HOME
        return STOP
