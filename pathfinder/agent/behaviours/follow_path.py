"""FollowPath: drive along a path of cells set by another behaviour.

Consecutive waypoints on one straight line are skipped (the paper's long
straights), so the robot drives each straight in one go — at cruise speed,
braking only as late as the slew limiter allows — and stops only where it
must turn.  (Corners taken on the move by pure pursuit were tried: they saved
about a second a turn but cut corners into posts and confused the wall-based
localiser, giving collisions and map errors; see docs/agent.md.)  A path
whose next step the map now shows blocked is dropped, and the behaviour that
set it plans again.
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import STOP, Leg, LegPhase, WheelTargets
from pathfinder.types import Cell, Heading


class FollowPath(Behaviour):
    name = "FollowPath"
    description = "Moves along a given path"

    class State(StrEnum):
        IDLE = "idle"
        CENTRING = "centring"  # first to the centre of the cell it is in
        DRIVING = "driving"  # along one straight of the path
        DONE = "done"  # the path's last cell reached

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self.anchor: Cell | None = None
        self.segment: list[Cell] = []  # the straight being driven, for resuming after a push
        self._checked: tuple | None = None  # what the cached segment end was computed for
        self._end = 0
        self.leg: Leg | None = None

    def test(self, ctx: Context) -> bool:
        return bool(ctx.path)

    def initialise(self, ctx: Context) -> None:
        cell = ctx.cell
        seg = self.segment
        if seg and ctx.path[: len(seg)] == seg and cell in seg:
            # Interrupted mid-straight (a reflex pushed us along it): go on from
            # here instead of driving back to where the straight began.
            del ctx.path[: seg.index(cell)]
        self.anchor = cell

    def terminate(self, ctx: Context) -> None:
        self.anchor = None
        self.leg = None

    def reset(self) -> None:
        super().reset()
        self.anchor = None
        self.segment = []
        self._checked = None
        self.leg = None

    def _segment_end(self, anchor: Cell, path: list[Cell]) -> int:
        """Index of the last waypoint on the straight line that starts at ``anchor``."""
        direction = Heading.between(anchor, path[0])
        end = 0
        while end + 1 < len(path) and Heading.between(path[end], path[end + 1]) is direction:
            end += 1
        return end

    def execute(self, ctx: Context) -> WheelTargets:
        path = ctx.path
        if self.anchor is None:
            self.anchor = ctx.cell
        anchor = self.anchor
        while len(path) > 1 and path[0] == anchor:
            path.pop(0)
        if path[0] == anchor:  # first reach the centre of the cell we are in
            self.state, self.detail = self.State.CENTRING, f"centring in {anchor}"
            targets, done = self._drive(ctx, None, ctx.centre(anchor))
            if done:
                self.leg = None
                path.pop(0)
                return self._finish(ctx) if not path else STOP
            return targets
        key = (anchor, ctx.path_version, len(path), ctx.map.version)
        if (
            key != self._checked
        ):  # the path, the anchor or the map changed: check the straight again
            try:
                end = self._segment_end(anchor, path)
            except ValueError:  # the path does not start next to us: re-anchor where we are
                self.anchor = ctx.cell
                if self.anchor == anchor:
                    ctx.log(f"FollowPath: path {path[:3]}… does not start at {anchor}; dropped")
                    ctx.set_path([], "")
                return STOP
            prev = anchor
            for cell in path[: end + 1]:
                if not ctx.map.passable(prev, Heading.between(prev, cell)):
                    ctx.log(f"FollowPath: {prev}→{cell} is blocked; path dropped")
                    ctx.set_path([], "")
                    return STOP
                prev = cell
            self._checked, self._end = key, end
        end = self._end
        goal = path[end]
        self.segment = path[: end + 1]
        self.state, self.detail = self.State.DRIVING, f"{anchor}→{goal}"
        targets, done = self._drive(ctx, ctx.centre(anchor), ctx.centre(goal))
        if done:
            self.leg = None
            self.anchor = goal
            del path[: end + 1]
            if not path:
                return self._finish(ctx)
        return targets

    def _drive(
        self, ctx: Context, start: tuple[float, float] | None, goal: tuple[float, float]
    ) -> tuple[WheelTargets, bool]:
        """One leg to ``goal`` (from where the robot is, if ``start`` is None).

        The leg is kept while its goal stays, so it turns once and then drives;
        a goal further along the same line (a longer straight) extends it.
        """
        leg = self.leg
        if leg is None or (start is not None and leg.start != start) or not leg.continues(goal):
            leg = self.leg = Leg(start or (ctx.pose.x, ctx.pose.y), goal)
        elif leg.goal != goal:
            leg.extend(goal)
        targets = leg.step(ctx.pose, ctx.motion, ctx.omega, ctx.speed)
        return targets, leg.phase is LegPhase.ARRIVED

    def _finish(self, ctx: Context) -> WheelTargets:
        self.state, self.detail = self.State.DONE, ""
        self.leg = None
        ctx.set_path([], "")
        return STOP
