"""StopAtStartingPosition: back at the start cell's centre on the way home; the run is done.

A robot that is done stands in its start cell for good (CiberRato scores it by how near
its start it finishes, and moves it no more).  If the start cell is the only way out of
a pocket, a robot that explored into the pocket is shut in for the rest of the run.  So
before it finishes, a robot that sees something that is not a wall in an open cell next
to its start makes room first: it blocks that cell and asks GiveWay to back off to a
place to pass, then comes home again (at most ``obstacles.home_yields`` times).
What explores deeper in the pocket is not in sight when the robot comes home, so with
company met, a robot whose start cell is the only known way to a cell next to it stands
there awake for up to ``obstacles.home_pocket_wait_s`` before it finishes (the return
time does not count in CiberRato's score), making room for whatever comes out meanwhile;
the hold ends sooner once nothing has been seen in the pocket or near the start for
``obstacles.home_pocket_quiet_s`` (its map cannot tell a pocket from a side never
explored, and what is shut in shows itself soon).

The final approach (``behaviours.home_approach``): a route ends within
``motion.arrive_m`` of its last centre and the motors' lag stops the robot
short of it, so the robot used to finish 3 cm before its start point while
its dead reckoning was off by as much again; CiberRato scores the distance
left to the start point (1 point per 1 % of the way home, 4.5 cm on its
default lab).  So the robot creeps along its heading onto the start point
itself, stands still while the walls the map knows around the start cell fix
its pose (the localiser corrects from them for ``tracking.fresh_looks``
cycles after a stop), and creeps again if that fix moved the point it
believes it is on.
"""

from __future__ import annotations

import math
from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.motion import STOP, WheelTargets, creep_onto, rotate_in_place
from pathfinder.agent.planner import PathPurpose, pocket_behind, pocket_cells
from pathfinder.types import Cell, EdgeState, Heading, wrap_angle

# Bound once: ``test`` runs every cycle of the way home.
_HOME, _RETURNING = Phase.HOME, Phase.RETURNING


class StopAtStartingPosition(Behaviour):
    name = "StopAtStartingPosition"
    description = "Stop when the robot is at the starting position"

    class State(StrEnum):
        IDLE = "idle"
        FACING = "facing"  # turning to face a start point beside the heading
        APPROACHING = "approaching"  # creeping onto the start point
        SETTLING = "settling"  # standing still while the walls fix the pose
        STOPPING = "stopping"
        HOLDING = "holding off finishing"  # awake on the start point: it shuts a pocket
        HOME = "home"

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self.yields = 0  # times room was made at home (this run)
        self.room_until: float | None = None  # room is being made until then, unless gone
        # Whether anything not a wall had been seen when the robot reached the start cell:
        # None until it does (and again once it leaves).
        self.company_at_arrival: bool | None = None
        self.creeps = 0  # final approaches begun (this arrival)
        self.since: float | None = None  # robot time the final approach began
        self.axis = 0.0  # the direction (radians) the robot creeps along
        # Until when finishing is held off, the start being a pocket's only way out
        # (``obstacles.home_pocket_wait_s``): None until first decided (this run).
        self.hold_until: float | None = None
        # Where a robot shut in may be seen (``obstacles.home_pocket_quiet_s``): the cells
        # behind the start and near it; None: the hold lasts its whole wait.
        self.pocket: frozenset[Cell] | None = None
        self.hold_from = 0.0  # robot time the hold began

    def test(self, ctx: Context) -> bool:
        phase = ctx.phase
        if phase is _HOME:
            return True
        if phase is not _RETURNING or ctx.cell != ctx.map.start:
            self.room_until = None  # out of the start cell: the room is made
            self.company_at_arrival = None
            return False
        if self.company_at_arrival is None:
            self.company_at_arrival = ctx.obstacle_at is not None
        if self.state in _ON_THE_WAY:
            return not self._room_wanted(ctx)  # on it already: close enough to the centre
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
        if self.room_until is not None and ctx.elapsed < self.room_until:
            # Making room already: what it is made for may be out of sight now (the robot
            # turns to back off), and finishing then shut a robot in for good.
            return True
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
            if self.company_at_arrival:
                # Only with company met on the way: a robot alone that reads a wall short
                # once at home (high noise, the pose askew) drove off and back for nothing
                # while the hold lasted, two cells past the shortest way home.
                obstacles = ctx.config.obstacles
                self.room_until = ctx.elapsed + obstacles.give_way_wait_s + obstacles.home_room_s
            ctx.block(cell)
            ctx.give_way = cell
            ctx.log(f"home: {gmap.report(cell)} is held by something; making room first")
            return True
        return False

    def terminate(self, ctx: Context) -> None:
        ctx.standing_by = False
        if ctx.phase is not _HOME:
            self.state, self.detail = self.initial, ""  # a new arrival approaches afresh
            self.creeps, self.since = 0, None

    def reset(self) -> None:
        super().reset()
        self.yields = self.creeps = 0
        self.since = None
        self.room_until = None
        self.company_at_arrival = None
        self.hold_until = None
        self.pocket = None
        self.hold_from = 0.0

    def execute(self, ctx: Context) -> WheelTargets:
        holding = self.state is self.State.HOLDING and ctx.elapsed < self._hold_end(ctx)
        ctx.standing_by = holding
        if holding:
            return STOP  # on the start point already: stand there awake
        if ctx.phase is not _HOME and ctx.config.behaviours.home_approach:
            targets = self._approach(ctx)
            if targets is not None:
                return targets
        self.state = self.State.STOPPING
        if ctx.still_cycles >= 1 and ctx.phase is not Phase.HOME:
            if self._holding(ctx):
                self.state, self.detail = self.State.HOLDING, "the start shuts a pocket"
                ctx.standing_by = True
                return STOP
            ctx.set_path([], PathPurpose.NONE)
            ctx.phase = Phase.HOME
            cx, cy = ctx.centre(ctx.map.start)
            off = ((ctx.pose.x - cx) * 100, (ctx.pose.y - cy) * 100)
            ctx.log(f"home: stopped at the starting position ({off[0]:+.1f}, {off[1]:+.1f}) cm")
            self.state = self.State.HOME
        return STOP

    def _holding(self, ctx: Context) -> bool:
        """Whether to stand awake in the start cell a while longer before finishing.

        A finished robot stays where it is for good, an obstacle to the others.  If its
        start cell is the only way into a pocket, a robot exploring in there when it
        finishes is shut in until the time runs out; awake, this one makes room for it
        when it comes out and is seen next door (``_room_wanted``).  Alone (no company)
        there is nobody to shut in: it finishes at once.
        """
        obstacles = ctx.config.obstacles
        wait = obstacles.home_pocket_wait_s
        if self.hold_until is None:
            self.hold_until = ctx.elapsed
            outside = ctx.target_cell or next(iter(sorted(ctx.map.targets)), None)
            if wait <= 0 or not ctx.company or outside is None:
                return False
            pocket = pocket_behind(ctx.map, ctx.map.start, outside)
            if not pocket:
                return False
            until = ctx.elapsed + wait
            left = ctx.time_left
            if left is not None:
                until = min(until, ctx.elapsed + left - ctx.config.budget.margin_s)
            self.hold_until = until
            self.hold_from = ctx.elapsed
            if obstacles.home_pocket_quiet_s > 0:
                self.pocket = pocket_cells(
                    ctx.map, ctx.map.start, outside, obstacles.home_pocket_near
                )
            end = self._hold_end(ctx)
            shut = ", ".join(str(ctx.map.report(c)) for c in sorted(pocket))
            quiet = " while anything is seen in there or near" if self.pocket else ""
            ctx.log(
                f"home: the start cell is the only known way to {shut}; "
                f"holding off finishing {end - ctx.elapsed:.1f} s{quiet}"
            )
        return ctx.elapsed < self._hold_end(ctx)

    def _hold_end(self, ctx: Context) -> float:
        """When the hold ends: its wait (``home_pocket_wait_s``), cut short once nothing
        was seen where a robot shut in may be (behind the start or near it) for
        ``obstacles.home_pocket_quiet_s`` since the robot came home.

        The robot's map cannot tell a pocket from a side it never explored, and most
        starts that look like a pocket's mouth shut nobody in, while a robot that is shut
        in shows itself soon: on our emulator it came out to the mouth 10 and 12 s after
        the robot at home arrived, on the real simulator 6 s.
        """
        until = self.hold_until or 0.0
        if self.pocket is None:
            return until
        seen_at = ctx.seen_at
        last = max((seen_at[c] for c in self.pocket if c in seen_at), default=self.hold_from)
        return min(until, max(last, self.hold_from) + ctx.config.obstacles.home_pocket_quiet_s)

    def _approach(self, ctx: Context) -> WheelTargets | None:
        """This cycle's creep onto the start point, or None once the robot stands on it."""
        cfg = ctx.config.behaviours
        if self.since is None:
            self.since = ctx.elapsed
        if ctx.elapsed - self.since > cfg.home_approach_s:
            if self.state is not self.State.STOPPING:
                ctx.log(f"home: final approach given up {self._off(ctx) * 100:.1f} cm off")
            return None
        if self.state is self.State.SETTLING:
            return self._settle(ctx)
        goal = ctx.centre(ctx.map.start)
        if self.state is not self.State.APPROACHING and self.state is not self.State.FACING:
            self.creeps += 1
            self.axis = ctx.heading.angle
            _, lateral = self._along_across(ctx, self.axis)
            if self.creeps > 1 and abs(lateral) > cfg.home_lateral_m:
                # Standing beside the point after a creep along the heading: face it (or
                # away from it, whichever turns less, and creep backwards), and creep
                # along the line to it.
                to_goal = math.atan2(goal[1] - ctx.pose.y, goal[0] - ctx.pose.x)
                ahead = abs(wrap_angle(to_goal - ctx.pose.theta)) <= math.pi / 2
                self.axis = to_goal if ahead else wrap_angle(to_goal + math.pi)
                self.state, self.detail = self.State.FACING, "facing the start point"
            else:
                self.state, self.detail = self.State.APPROACHING, "onto the start point"
        if self.state is self.State.FACING:
            if ctx.speed > ctx.motion.config.turn_below_mps:
                return STOP  # still rolling: a turn now would swerve
            targets, done = rotate_in_place(ctx.pose.theta, self.axis, ctx.motion, ctx.omega)
            if not done:
                return targets
            self.state, self.detail = self.State.APPROACHING, "onto the start point"
        targets, done = creep_onto(
            ctx.pose,
            goal,
            self.axis,
            ctx.motion,
            precision_m=cfg.home_precision_m,
            cap=cfg.home_approach_speed,
            omega=ctx.omega,
            speed_mps=ctx.speed,
        )
        if not done:
            return targets
        self.state, self.detail = self.State.SETTLING, ""
        return self._settle(ctx)

    def _settle(self, ctx: Context) -> WheelTargets | None:
        """Standing on the point: done once still long enough and still on it; else creep again."""
        cfg = ctx.config.behaviours
        if ctx.still_cycles < cfg.home_settle_cycles:
            return STOP
        if self._on_it(ctx) or self.creeps >= cfg.home_approach_tries:
            return None
        self.state = self.State.IDLE  # the walls moved it: creep again next cycle
        return STOP

    def _on_it(self, ctx: Context) -> bool:
        """Near enough the start point, along the last creep's axis and beside it."""
        cfg = ctx.config.behaviours
        along, lateral = self._along_across(ctx, self.axis)
        return abs(along) <= cfg.home_precision_m and abs(lateral) <= cfg.home_lateral_m

    @staticmethod
    def _along_across(ctx: Context, axis: float) -> tuple[float, float]:
        """Where the start point lies from the robot: ahead along ``axis``, and to its left (m)."""
        cx, cy = ctx.centre(ctx.map.start)
        dx, dy = cx - ctx.pose.x, cy - ctx.pose.y
        ux, uy = math.cos(axis), math.sin(axis)
        return dx * ux + dy * uy, dy * ux - dx * uy

    @staticmethod
    def _off(ctx: Context) -> float:
        return ctx.off_centre(ctx.map.start)


_ON_THE_WAY = frozenset(
    {
        StopAtStartingPosition.State.FACING,
        StopAtStartingPosition.State.APPROACHING,
        StopAtStartingPosition.State.SETTLING,
    }
)
