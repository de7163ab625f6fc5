"""What every behaviour can see and change: the agent's blackboard for one run.

Behaviours never talk to each other directly.  One sets ``path`` and
FollowPath (a higher priority) picks it up (the explorer shows its own way on
in the same channel, purpose ``EXPLORE``, which FollowPath leaves alone); one
changes ``phase`` and the arbiter switches priority lists; CorrectPosition reports an offset and the
agent forwards it to the filter.  Keeping all of that here makes each
behaviour's test and execute a pure function of this object.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

from pathfinder.agent.config import AgentConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.motion import Motion
from pathfinder.agent.planner import PathPurpose
from pathfinder.agent.route_timing import RouteTimer
from pathfinder.agent.sensor_filters import Perception
from pathfinder.config import ArenaConfig
from pathfinder.types import Cell, Heading, Pose


class Phase(StrEnum):
    SEARCHING = "searching"  # looking for the target area
    PROVING = "proving"  # target found; making sure the known way home is the shortest
    RETURNING = "returning"  # on the way home from the target
    HOME = "home"  # stopped at the start: the run is over
    EXHAUSTED = "exhausted"  # everything reachable explored, no target: the run is over

    @property
    def finished(self) -> bool:
        return self is _HOME or self is _EXHAUSTED  # asked every cycle: no tuple, no lookups


_HOME, _EXHAUSTED = Phase.HOME, Phase.EXHAUSTED


class ProofStatus(StrEnum):
    """How the route home was chosen (the summary's ``proof``)."""

    COMPLETE = "complete"  # explored until the known route was provably the shortest
    NOT_NEEDED = "not needed"  # proven the moment the target was found
    CUT_SHORT = "cut short"  # the time budget ran short: home by the best known route


@dataclass
class Context:
    config: AgentConfig
    map: GridMap
    pose: Pose
    perception: Perception | None = None
    phase: Phase = Phase.SEARCHING
    path: list[Cell] = field(default_factory=list)  # the way ahead, next first
    path_purpose: PathPurpose = PathPurpose.NONE  # what it is for, and so who drives it
    target_cell: Cell | None = None
    still_cycles: int = 0  # consecutive cycles the odometry shows neither moving nor turning
    resting_cycles: int = 0  # consecutive cycles without moving (turning allowed)
    elapsed: float = 0.0  # robot seconds since the run's first perception
    proof: ProofStatus | None = None
    recovering: bool = False  # the watchdog saw no progress: Recover takes over
    speed: float = 0.0  # m/s along the ground, from the last two poses
    omega: float = 0.0  # rad/s, counter-clockwise, from the last two poses
    path_version: int = 0  # bumped by set_path, so FollowPath knows a new path from an old one
    on_diagonal: bool = False  # FollowPath is onto, along or off a known route's diagonal
    log_lines: list[str] = field(default_factory=list)
    # Obstacles that are not walls (agent/obstacles.py): how near, ahead and behind (cm),
    # and the cell the robot was held up by long enough to give way to (GiveWay's request).
    ahead_cm: float | None = None
    behind_cm: float | None = None
    give_way: Cell | None = None
    obstacle_at: float | None = None  # elapsed seconds of the last obstacle sighting
    sighted: tuple[Cell, ...] = ()  # the cells this cycle's obstacle readings fall in
    # The last time (elapsed s) something not a wall was seen in each cell: where the
    # company was lately (``see``; the pocket hold's ``obstacles.home_pocket_quiet_s``).
    seen_at: dict[Cell, float] = field(default_factory=dict)
    company: bool = False  # the run has met something that is no wall (the survey's company)
    # Standing awake on the start point on purpose, before finishing (a pocket's only way
    # out: ``obstacles.home_pocket_wait_s``): no stall for the progress watchdog.
    standing_by: bool = False
    return_credited: bool = False  # the arena took the return already (Observation's)
    # Whether a wall read on a side now may be something that moved there (the survey's).
    wall_suspect: Callable[[Cell, Heading], bool] = field(default=lambda _c, _h: False)
    # Whether a wall read on a side now is read with company near: doubted (the survey's).
    wall_doubt: Callable[[Cell, Heading], bool] = field(default=lambda _c, _h: False)
    geometry: ArenaConfig = field(default_factory=ArenaConfig)  # cell pitch, wall thickness
    _offsets: list[Pose] = field(default_factory=list)
    motion: Motion = field(init=False)
    known_motion: Motion = field(init=False)  # on a known route (motion.known_route)
    timer: RouteTimer = field(init=False)

    def __post_init__(self) -> None:
        robot = self.config.robot
        self.motion = Motion.for_robot(
            self.config.motion,
            cycle_s=robot.cycle_ms / 1000.0,
            max_speed_mps=robot.max_speed_mps,
            wheel_base_m=robot.wheel_base_m,
        )
        self.known_motion = self.motion.with_config(self.config.motion.for_known_route())
        self.timer = RouteTimer.for_robot(
            self.config.motion, robot, self.config.budget, self.geometry.cell_m
        )
        # ``cell`` is asked several times a cycle of the same (immutable) pose: remember it.
        self._cell_of: tuple[Pose, Cell] | None = None

    @property
    def time_left(self) -> float | None:
        """Robot seconds left before the competition's limit (None: no limit)."""
        limit = self.config.budget.time_limit_s
        return None if limit is None else limit - self.elapsed

    def fits(self, seconds: float) -> bool:
        """Whether ``seconds`` more of driving still leave the budget's margin."""
        left = self.time_left
        return left is None or seconds + self.config.budget.margin_s <= left

    @property
    def cell(self) -> Cell:
        """The cell the robot is in; a pose that odometry put outside the arena counts as
        the nearest cell inside it (the robot cannot be out there, and no behaviour may
        ask the map about a cell it does not have)."""
        pose = self.pose
        known = self._cell_of
        if known is not None and known[0] is pose:
            return known[1]
        gmap = self.map
        x, y = self.geometry.cell_of(pose.x, pose.y)
        cell = (min(max(x, 0), gmap.width - 1), min(max(y, 0), gmap.height - 1))
        self._cell_of = (pose, cell)
        return cell

    def centre(self, cell: Cell) -> tuple[float, float]:
        return self.geometry.centre(cell)

    def off_centre(self, cell: Cell | None = None) -> float:
        cx, cy = self.centre(cell or self.cell)
        return math.hypot(self.pose.x - cx, self.pose.y - cy)

    @property
    def heading(self) -> Heading:
        return Heading.from_angle(self.pose.theta)

    def log(self, message: str) -> None:
        self.log_lines.append(message)

    def report_offset(self, corrected: Pose) -> None:
        """The robot is really at ``corrected``: tell the filter, and believe it now."""
        offset = corrected.compose(self.pose.inverse())
        self._offsets.append(offset)
        self.pose = corrected

    def see(self, cells: tuple[Cell, ...]) -> None:
        """This cycle's obstacle readings fall in ``cells``: remember when each was seen."""
        self.sighted = cells
        for cell in cells:
            self.seen_at[cell] = self.elapsed

    def take_offsets(self) -> list[Pose]:
        offsets, self._offsets = self._offsets, []
        return offsets

    def set_path(self, cells: list[Cell], purpose: PathPurpose) -> None:
        self.path = list(cells)
        self.path_purpose = purpose
        self.path_version += 1

    @property
    def path_to_follow(self) -> bool:
        """Whether there is a path for FollowPath (not the explorer's own way on)."""
        return bool(self.path) and self.path_purpose.followed

    def block(self, cell: Cell) -> bool:
        """An obstacle holds ``cell``: routes avoid it for ``obstacles.block_s``, longer each
        time the same cell is found held (``block_repeat_factor``, up to ``block_max_s``)."""
        cfg = self.config.obstacles
        repeats = self.map.block_count(cell)
        if self.map.is_blocked(cell):
            repeats -= 1  # still the same block: extended, not escalated
        for_s = min(cfg.block_max_s, cfg.block_s * cfg.block_repeat_factor ** max(0, repeats))
        return self.map.block(cell, self.elapsed + for_s, self.elapsed)

    def show_route(self, cells: list[Cell]) -> None:
        """The cells ahead on the way the explorer drives itself (purpose ``EXPLORE``).

        The same channel as FollowPath's paths, so the dashboard and GiveWay
        read one way ahead; FollowPath leaves an ``EXPLORE`` way alone, for the
        explorer drives its own routes so that it can drive on from their end
        without stopping.  Clearing (``[]``) clears only the explorer's own way.
        """
        if not cells:
            if self.path_purpose is PathPurpose.EXPLORE:
                self.set_path([], PathPurpose.NONE)
        elif cells != self.path or self.path_purpose is not PathPurpose.EXPLORE:
            self.set_path(cells, PathPurpose.EXPLORE)

    def shown_path(self) -> tuple[list[Cell], PathPurpose]:
        """The way ahead and what it is for (the dashboard's and the map messages')."""
        return self.path, self.path_purpose
