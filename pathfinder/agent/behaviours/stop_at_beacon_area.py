"""StopAtBeaconArea: the ground sensor sees the black target area; stop and say so.

The start area is black too, so black floor only counts in a cell other than
the start.  The cell is the one under the line sensors (they sit ahead of the
centre), which is where the target is even before the body gets there.
"""

from __future__ import annotations

import math
from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.config import Strategy
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.agent.planner import PathPurpose
from pathfinder.config import RobotConfig
from pathfinder.types import Cell


def ground_cell(ctx: Context, robot: RobotConfig) -> Cell:
    p = ctx.pose
    x = p.x + robot.ground_sensor_forward_m * math.cos(p.theta)
    y = p.y + robot.ground_sensor_forward_m * math.sin(p.theta)
    return ctx.geometry.cell_of(x, y)


_SEARCHING = Phase.SEARCHING  # bound once: ``test`` runs every cycle of the search


class StopAtBeaconArea(Behaviour):
    name = "StopAtBeaconArea"
    description = "Stop at the beacon (target) area"

    class State(StrEnum):
        IDLE = "idle"
        STOPPING = "stopping"  # target seen: standing still before the phase changes

    initial = State.IDLE

    def test(self, ctx: Context) -> bool:
        if ctx.phase is not _SEARCHING or ctx.perception is None:
            return False
        if self.state is self.State.STOPPING:
            return True
        if not ctx.perception.black:
            return False
        cell = ground_cell(ctx, ctx.config.robot)
        return cell != ctx.map.start and ctx.map.contains(cell)

    def execute(self, ctx: Context) -> WheelTargets:
        if self.state is not self.State.STOPPING:
            cell = ground_cell(ctx, ctx.config.robot)
            ctx.target_cell = cell
            ctx.map.mark_target(cell)
            ctx.map.visit(cell)
            ctx.log(f"target area found at {ctx.map.report(cell)}")
            self.state = self.State.STOPPING
        if ctx.still_cycles >= 1:
            ctx.set_path([], PathPurpose.NONE)
            ctx.phase = Phase.PROVING if ctx.config.strategy is Strategy.proven else Phase.RETURNING
            ctx.log(f"phase: {ctx.phase.value}")
            self.state = self.State.IDLE
        return STOP
