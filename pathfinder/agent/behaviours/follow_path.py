"""FollowPath: drive along a path of cells set by another behaviour.

The path is driven in one go (the paper's merged straights, taken further):
straights at cruise speed, braking only as late as the slew limiter allows,
and each corner on the half-cell arc through the corner cell at
``motion.corner_speed`` instead of a stop, a turn on the spot and a new
start (see ``RouteDriver``); a known route (home, back to the target) with
the known-route profile, at the robot's limit.  Only a U-turn stops the
robot.  Cells are taken off the front of ``ctx.path`` as the robot enters
them, so the path always says what is left.
A path whose next steps the map now shows blocked is dropped, and the
behaviour that set it plans again.
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import STOP, Motion, WheelTargets
from pathfinder.agent.planner import PathPurpose, turning_cells
from pathfinder.agent.proof import home_from_here
from pathfinder.agent.route import RouteDriver, first_blocked
from pathfinder.types import Cell


class FollowPath(Behaviour):
    name = "FollowPath"
    description = "Moves along a given path"

    class State(StrEnum):
        IDLE = "idle"
        CENTRING = "centring"  # the path is only the cell it is in: to its centre
        DRIVING = "driving"  # along the path
        DONE = "done"  # the path's last cell reached

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self.driver: RouteDriver | None = None
        self._built_for: tuple[int, Cell] | None = None  # path version and start cell
        self._checked: tuple[int, int, int] | None = None  # path and map versions checked

    def test(self, ctx: Context) -> bool:
        return ctx.path_to_follow

    def initialise(self, ctx: Context) -> None:
        self.driver = None  # whatever ran before moved us: set off afresh from here

    def terminate(self, ctx: Context) -> None:
        self.driver = None
        ctx.on_diagonal = False

    def reset(self) -> None:
        super().reset()
        self.driver = None
        self._built_for = None
        self._checked = None

    def execute(self, ctx: Context) -> WheelTargets:
        ctx.on_diagonal = False
        path = ctx.path
        here = ctx.cell
        while len(path) > 1 and path[0] == here:  # entered the next cell: the rest starts after it
            path.pop(0)
        stale = self._built_for is None or self._built_for[0] != ctx.path_version
        if (self.driver is None or stale) and not self._build(ctx, here):
            return STOP
        assert self.driver is not None
        if not self._still_open(ctx):
            return STOP
        targets = self.driver.step(
            ctx.pose,
            self._motion(ctx),
            wheel_base_m=ctx.config.robot.wheel_base_m,
            omega=ctx.omega,
            speed_mps=ctx.speed,
        )
        ctx.on_diagonal = self.driver.on_diagonal
        if self.driver.arrived:
            if len(path) > 1 or path[0] != ctx.cell:  # stopped for a U-turn: the rest next
                self.driver = None
                return STOP
            return self._finish(ctx)
        return targets

    def _motion(self, ctx: Context) -> Motion:
        """The known-route profile on a route through mapped cells, else the agent's own.

        Home and back to the target every step on the way is known and was
        driven or seen: nothing on them needs the exploring margins.
        """
        known = ctx.config.motion.known_route
        if not known.enabled or ctx.path_purpose not in known.purposes:
            return ctx.motion
        return ctx.known_motion

    def _build(self, ctx: Context, here: Cell) -> bool:
        """The polyline from this cell's centre through the path's corners to its end."""
        path = ctx.path
        cells = [here, *path] if path[0] != here else list(path)
        try:
            corners = turning_cells(cells)  # up to a U-turn, if any: the rest after it
        except ValueError:
            shown = [ctx.map.report(c) for c in path[:3]]  # the frame every other log uses
            ctx.log(
                f"FollowPath: path {shown}… does not start next to {ctx.map.report(here)}; dropped"
            )
            ctx.set_path([], PathPurpose.NONE)
            return False
        points = [ctx.centre(c) for c in corners]
        if len(points) == 1:  # only the centre of this cell
            if ctx.off_centre(here) <= ctx.config.motion.arrive_m:
                self._finish(ctx)
                return False
            points = [(ctx.pose.x, ctx.pose.y), points[0]]
            self.state, self.detail = self.State.CENTRING, f"centring in {ctx.map.report(here)}"
        else:
            report = ctx.map.report  # the detail is shown: in the map's frame
            self.state, self.detail = self.State.DRIVING, f"{report(here)}→{report(corners[-1])}"
        known = ctx.config.motion.known_route
        on_known = self._motion(ctx) is ctx.known_motion
        self.driver = RouteDriver(
            points,
            ctx.geometry.cell_m / 2,
            start=ctx.pose,
            rejoin_m=ctx.config.motion.rejoin_m,
            diagonals=known.diagonals and on_known,
            eighth_radius=known.diagonal_turn_cells * ctx.geometry.cell_m,
            diagonal_corners=known.diagonal_corners,
            wide_radius=known.corner_radius_cells * ctx.geometry.cell_m if on_known else None,
        )
        self._built_for = (ctx.path_version, here)
        self._checked = None
        return True

    def _still_open(self, ctx: Context) -> bool:
        """Drop the path if the map now shows one of its steps blocked.

        A way back to the target is dropped too once the robot may go home from where it
        stands (``proof.home_from_here``: company met on the way, the return credited
        already): the proof then starts the return here instead of a second trip into the
        target's dead end, where the other robots queue.
        """
        if ctx.path_purpose is PathPurpose.TO_TARGET and home_from_here(ctx):
            ctx.log("FollowPath: company met on the way back to the target; home from here")
            ctx.set_path([], PathPurpose.NONE)
            self.driver = None
            return False
        key = (ctx.path_version, len(ctx.path), ctx.map.version)
        if key == self._checked:
            return True
        shut = first_blocked(ctx.map, ctx.cell, ctx.path)
        if shut is not None:
            report = ctx.map.report
            ctx.log(f"FollowPath: {report(shut[0])}→{report(shut[1])} is blocked; path dropped")
            ctx.set_path([], PathPurpose.NONE)
            self.driver = None
            return False
        self._checked = key
        return True

    def _finish(self, ctx: Context) -> WheelTargets:
        self.state, self.detail = self.State.DONE, ""
        self.driver = None
        ctx.set_path([], PathPurpose.NONE)
        return STOP
