"""CorrectPosition: re-centre in the cell when the walls show the robot is off.

The localiser turns wall ranges into offsets that the filter applies to every
later reading; this behaviour acts when the corrected pose shows the robot
standing still more than 5 cm from its cell's centre, drives back to the
centre, and squares up with the grid.  It corrects once per cell visit: if
the localiser still disagrees afterwards, driving back and forth would not
help, and the next cell's walls will settle it.
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import (
    STOP,
    Leg,
    LegPhase,
    WheelTargets,
    rotate_in_place,
    straight_line,
)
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
        self.leg: Leg | None = None
        self.done_in: Cell | None = None  # corrected here already: not again until we leave

    def test(self, ctx: Context) -> bool:
        if self.state is not self.State.IDLE:
            return True
        if self.done_in is not None and self.done_in != ctx.cell:
            self.done_in = None
        return (
            self.done_in is None
            and ctx.still_cycles >= ctx.config.behaviours.correct_rest_cycles
            and ctx.off_centre() > ctx.config.behaviours.correct_threshold_m
        )

    def initialise(self, ctx: Context) -> None:
        self._begin(ctx)

    def _begin(self, ctx: Context) -> None:
        self.cell = ctx.cell
        self.state = self.State.CENTRING
        ctx.log(
            f"CorrectPosition: {ctx.off_centre() * 100:.1f} cm off the centre of "
            f"{ctx.map.report(self.cell)}"
        )

    def terminate(self, ctx: Context) -> None:
        done_in = self.done_in  # an interruption does not undo a correction already made
        self.reset()
        self.done_in = done_in

    def reset(self) -> None:
        super().reset()
        self.cell = None
        self.leg = None
        self.done_in = None

    def execute(self, ctx: Context) -> WheelTargets:
        if self.state is self.State.IDLE:  # finished last cycle and wanted again at once
            self._begin(ctx)
        cell = self.cell or ctx.cell
        if self.state is self.State.CENTRING:
            targets, done = self._centre(ctx, cell)
            if not done:
                return targets
            self.leg = None
            self.state = self.State.SQUARING
        targets, done = rotate_in_place(ctx.pose.theta, ctx.heading.angle, ctx.motion, ctx.omega)
        if done:
            done_in = self.cell
            self.reset()
            self.done_in = done_in
            return STOP
        return targets

    def _centre(self, ctx: Context, cell: Cell) -> tuple[WheelTargets, bool]:
        """Back to the centre: along the axis the robot faces if it is only off along it.

        Most offsets are along the corridor (a front wall said the odometry
        ran long or short); those are driven out forwards or backwards
        without turning round, which is two rotations cheaper.
        """
        cx, cy = ctx.centre(cell)
        h = ctx.heading
        lateral = (cx - ctx.pose.x) * -h.dy + (cy - ctx.pose.y) * h.dx
        if self.leg is None and abs(lateral) <= ctx.config.behaviours.correct_lateral_m:
            behind = (cx - h.dx * ctx.geometry.cell_m, cy - h.dy * ctx.geometry.cell_m)
            return straight_line(
                ctx.pose,
                behind,
                (cx, cy),
                ctx.motion,
                moving=True,
                omega=ctx.omega,
                speed_mps=ctx.speed,
            )
        if self.leg is None:
            self.leg = Leg((ctx.pose.x, ctx.pose.y), (cx, cy))
        targets = self.leg.step(ctx.pose, ctx.motion, ctx.omega, ctx.speed)
        return targets, self.leg.phase is LegPhase.ARRIVED
