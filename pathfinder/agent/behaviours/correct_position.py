"""CorrectPosition: re-centre in the cell when the walls show the robot is off.

The localiser turns wall ranges into offsets that the filter applies to every
later reading; this behaviour acts when the corrected pose shows the robot
standing more than 5 cm from its cell's centre while it is not driving
anywhere, drives back to the centre, and squares up with the grid.
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import STOP, WheelTargets, rotate_in_place, straight_line
from pathfinder.types import Cell


class CorrectPosition(Behaviour):
    name = "CorrectPosition"
    description = "Centres the robot in its field when odometry has drifted"

    class State(StrEnum):
        IDLE = "idle"
        CENTRING = "centring"  # driving back to the centre of the cell
        SQUARING = "squaring"  # turning to face the grid

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self.cell: Cell | None = None

    def test(self, ctx: Context) -> bool:
        if self.state is not self.State.IDLE:
            return True
        return (
            ctx.resting_cycles >= ctx.config.behaviours.correct_rest_cycles
            and ctx.off_centre() > ctx.config.behaviours.correct_threshold_m
        )

    def initialise(self, ctx: Context) -> None:
        self.cell = ctx.cell
        self.state = self.State.CENTRING
        ctx.log(f"CorrectPosition: {ctx.off_centre() * 100:.1f} cm off the centre of {self.cell}")

    def terminate(self, ctx: Context) -> None:
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.cell = None

    def execute(self, ctx: Context) -> WheelTargets:
        cell = self.cell or ctx.cell
        if self.state is self.State.CENTRING:
            targets, done = straight_line(
                ctx.pose, (ctx.pose.x, ctx.pose.y), ctx.centre(cell), ctx.config.motion
            )
            if not done:
                return targets
            self.state = self.State.SQUARING
        targets, done = rotate_in_place(ctx.pose.theta, ctx.heading.angle, ctx.config.motion)
        if done:
            self.reset()
            return STOP
        return targets
