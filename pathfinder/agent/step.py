"""The agent: one control cycle from a Perception to wheel targets.

Per cycle it (1) applies the pose offsets the filter has not applied yet,
(2) lets the localiser correct the pose from known walls (and from the
heading drift it has learnt), (3) lets the
surveyor turn readings into map connections, (4) keeps the trail of cells and
the run's counters, and (5) asks the arbiter for the wheel targets.  It does
no I/O, so the same code runs in the actor runtime and in unit tests.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.behaviours.priority_arbiter import Arbiter, ArbiterSnapshot
from pathfinder.agent.config import AgentConfig
from pathfinder.agent.figures import BudgetStatus, ObstacleFigures, PhaseTimes
from pathfinder.agent.fleet import Fleet
from pathfinder.agent.gridmap import DRIVEN, GridMap
from pathfinder.agent.localiser import Localiser
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.agent.obstacles import ObstacleWatch
from pathfinder.agent.planner import path_home
from pathfinder.agent.proof import home_from_here
from pathfinder.agent.sensor_filters import Perception
from pathfinder.agent.survey import Surveyor
from pathfinder.arena import Arena
from pathfinder.connection import Indicators
from pathfinder.types import Cell, EdgeState, Heading, Pose

# Bound once: an enum member read through its class is an attribute look-up, and the
# step compares phases several times a cycle.
_SEARCHING, _PROVING, _RETURNING = Phase.SEARCHING, Phase.PROVING, Phase.RETURNING
_HOME, _EXHAUSTED = Phase.HOME, Phase.EXHAUSTED


@dataclass
class Decision:
    targets: WheelTargets
    snapshot: ArbiterSnapshot
    offsets: list[Pose]
    map_changed: bool
    logs: list[str] = field(default_factory=list)
    indicators: Indicators = field(default_factory=Indicators)
    halt: bool = False  # stop the wheels now, past the slew limiter (obstacles.halt_cm)


class Agent:
    def __init__(self, config: AgentConfig, arena: Arena) -> None:
        self.config = config
        self.arena = arena
        geometry = arena.geometry
        self.map = GridMap.for_arena(arena)
        cx, cy = geometry.centre(arena.start)
        self.origin = Pose(cx, cy, arena.heading.angle)
        self.ctx = Context(config, self.map, pose=self.origin, geometry=geometry)
        self.localiser = Localiser(
            config.localiser,
            config.robot.ir_sensors,
            geometry,
            config.survey.max_beam_deg,
            config.ir.min_range_cm,
        )
        self.surveyor = Surveyor(
            config.survey,
            geometry,
            config.robot.ir_sensors,
            (config.ir.min_range_cm, config.filter.ir_max_cm),
            config.obstacles,
        )
        self.watch = ObstacleWatch(
            config.obstacles,
            geometry,
            config.robot.ir_sensors,
            config.survey.post_margin_m,
            config.survey.max_beam_deg,
        )
        self.ctx.wall_suspect = self.surveyor.suspect
        self.fleet = Fleet(config.fleet, arena, config.obstacles.rank)
        self.ctx.wall_doubt = self.surveyor.company_near
        self._held_since: float | None = None  # held up by an obstacle ahead since then
        self._held_gap = 0.0  # ...at this distance (cm)
        self._bump_at: float | None = None  # the last collision (robot time)
        self._bump_hold = config.obstacles.bump_hold_s  # ...acted on this long after it
        self._patience_s = _patience(config)
        self.arbiter = Arbiter(config.behaviours)
        self.trail: list[Cell] = [arena.start]
        self.explore_cells = 0
        self.prove_cells = 0
        self.return_trail: list[Cell] = []
        self.found_target_at: float | None = None
        self.return_started_at: float | None = None
        self.finished_at: float | None = None
        self.return_estimate_s: float | None = None
        self.recoveries = 0
        self.t0: float | None = None
        self._progress: tuple[int, str, int] | None = None
        self._path_key: tuple[int, int] | None = None
        self._progress_at = 0.0
        self._pending: list[tuple[int, Pose]] = []  # offsets sent, maybe not yet applied
        self._sent = 0
        self._previous: Pose | None = None
        self._previous_t: float | None = None
        self._home_key: tuple[object, ...] | None = None  # what _home_s was worked out for
        self._home_s: float | None = None
        self._indicators = Indicators()  # the competition's signals, from the phase
        self.halt = False  # this cycle's wheels stop past the slew limiter (halt_cm)

    @property
    def phase(self) -> Phase:
        return self.ctx.phase

    def rebase(self) -> None:
        """The robot's odometry started over: forget offsets still in flight."""
        self._pending.clear()
        self._previous = None
        self._previous_t = None

    def step(self, p: Perception) -> Decision:
        ctx = self.ctx
        version = self.map.version
        if self.t0 is None:
            self.t0 = p.t
        ctx.elapsed = p.t - self.t0
        pose = p.pose
        if self._pending:
            seq = p.offset_seq
            self._pending = [(n, off) for n, off in self._pending if n > seq]
            for _n, off in self._pending:
                pose = off.compose(pose)
        previous = self._previous or pose
        moved = math.hypot(pose.x - previous.x, pose.y - previous.y)
        turn = math.remainder(pose.theta - previous.theta, math.tau)
        turned = abs(turn)
        tracking = self.config.tracking
        still = moved < tracking.still_m
        ctx.still_cycles = ctx.still_cycles + 1 if still and turned < tracking.still_rad else 0
        ctx.resting_cycles = ctx.resting_cycles + 1 if still else 0
        dt = p.t - self._previous_t if self._previous_t is not None else 0.0
        if dt > 0:
            ctx.speed = moved / dt
            ctx.omega = turn / dt
        self._previous_t = p.t
        self.localiser.predict(previous, pose)
        ctx.pose = pose
        ctx.perception = p
        # Ranges correct the pose while moving and just after stopping; long
        # stood still, the same walls would only make the filter overconfident.
        if ctx.still_cycles <= tracking.fresh_looks:
            # The drift the localiser has learnt is taken out first: the ranges then correct
            # only what is left of it, and that refines the estimate.
            looked = self.localiser.compensate(previous, pose)
            corrected = self.localiser.correct(
                self.map, looked, p.ir_latest_cm, posts=ctx.on_diagonal
            )
            if corrected is not pose:
                ctx.report_offset(corrected)
        self._track_cells()
        self.watch.update(self.map, ctx.pose, p.ir_latest_cm)
        ctx.ahead_cm, ctx.behind_cm = self.watch.ahead_cm, self.watch.behind_cm
        ctx.see(tuple(s.cell for s in self.watch.sightings))
        if self.map.blocked:
            self._seen_clear(p)
        self._bumped(p, ctx)
        self.surveyor.now = ctx.elapsed
        if self.watch.sightings:
            ctx.obstacle_at = ctx.elapsed
            points = [(s.x, s.y) for s in self.watch.sightings]
            lasting = self.watch.streak >= self.config.obstacles.company_cycles
            if self.surveyor.obstacle_seen(self.map, points, lasting):
                ctx.log("obstacles: a wall read just now was something moving; unknown again")
        hold = False
        if self.config.fleet.enabled:
            self._listen(p)
            hold = self._traffic()
        self.surveyor.observe(self.map, p, ctx.pose, ctx.still_cycles, self.localiser.sigma)
        ctx.company = self.surveyor.company
        ctx.return_credited = p.observation.return_credited
        if self.map.blocked and self.map.expire_blocks(ctx.elapsed):
            ctx.log("obstacles: a blocked cell is tried again")
        self._watch(p.t)
        phase_before = ctx.phase
        targets, snapshot = self.arbiter.tick(ctx)
        if hold and snapshot.active != "GiveWay":
            targets = STOP  # the fleet's traffic rule: the other robot has the way
        self.halt = False
        if self.config.obstacles.enabled:
            targets = self._govern(targets, p.t)
        if ctx.phase is not phase_before:
            self._phase_changed(phase_before, p.t)
        offsets = ctx.take_offsets()
        for off in offsets:
            self._sent += 1
            self._pending.append((self._sent, off))
        self._previous = ctx.pose
        logs, ctx.log_lines = ctx.log_lines, []
        indicators = self._indicators
        if self.config.fleet.enabled:
            i = indicators
            say = self.fleet.speak(
                ctx.pose, ctx.cell, self.map, _next_cell(ctx), ctx.phase is _RETURNING
            )
            indicators = Indicators(i.visiting, i.returning, i.end, say)
        return Decision(
            targets, snapshot, offsets, self.map.version != version, logs, indicators, self.halt
        )

    def _listen(self, p: Perception) -> None:
        """The fleet channel: what the robots near this one said (``agent/fleet.py``).

        Hearing another robot is company near from its first word, before any sighting;
        one whose frame is placed stands where it says, and a wall read on a line its
        body is on is that robot (the survey treats the line as suspect)."""
        fleet = self.fleet
        fleet.listen(p.observation.heard, self.ctx.elapsed, self.ctx.pose, self.map)
        fleet.sighted([(s.x, s.y) for s in self.watch.sightings], self.map)
        if self.config.fleet.company and fleet.company():
            self.surveyor.company = True
        self.surveyor.fleet_lines = fleet.lines()
        self._fleet_news()

    def _fleet_news(self) -> None:
        """What the fleet made of the others (offsets taken or given up, who has the way)
        goes to the run's log."""
        for line in self.fleet.news:
            self.ctx.log(line)
        self.fleet.news.clear()

    def _traffic(self) -> bool:
        """The fleet's traffic rule (``Fleet.traffic``): give way to a placed robot coming
        head-on that has the way, or hold still (returned) while it takes a cell we both
        want.  Not while already giving way, nor once finished."""
        ctx = self.ctx
        if ctx.phase.finished or ctx.give_way is not None or self.arbiter.active == "GiveWay":
            return False
        cell, hold = self.fleet.traffic(ctx.cell, _next_cell(ctx), ctx.phase is _RETURNING)
        self._fleet_news()
        if cell is not None and self.map.contains(cell):
            ctx.block(cell)
            ctx.give_way = cell
        return hold

    def _track_cells(self) -> None:
        ctx = self.ctx
        cell = ctx.cell
        if cell == self.trail[-1] or not self.map.contains(cell):
            return
        half = ctx.geometry.cell_m / 2 - self.config.tracking.enter_margin_m
        cx, cy = ctx.centre(cell)
        if abs(ctx.pose.x - cx) > half or abs(ctx.pose.y - cy) > half:
            return
        came_from = self.trail[-1]
        self.trail.append(cell)
        self.map.visit(cell)
        if abs(cell[0] - came_from[0]) + abs(cell[1] - came_from[1]) == 1:
            # Driven through: open, as sure as a front look.  A moving look that later
            # reads a wall there (from afar, askew) must not cut the way the robot came
            # by; a front look still can (pushed through a wall, the pose was wrong).
            self.map.set_connection(
                came_from, Heading.between(came_from, cell), EdgeState.FREE, DRIVEN
            )
        phase = ctx.phase
        if phase is _SEARCHING:
            self.explore_cells += 1
        elif phase is _PROVING:
            self.prove_cells += 1
        elif phase is _RETURNING and self.return_trail and self.return_trail[-1] != cell:
            self.return_trail.append(cell)

    def _govern(self, targets: WheelTargets, t: float) -> WheelTargets:
        """Approach an obstacle only as fast as the robot can still stop short of it.

        Whatever behaviour drives, a robot heading for something that is not on
        the map (ahead, or behind while backing) brakes to stop ``stop_cm`` from
        it, over half the distance left (it may be coming the other way).  Held
        there ``patience`` long, the cell it stands in is blocked: routes avoid it
        for a while and GiveWay may back off to let it pass.
        """
        ctx, cfg = self.ctx, self.config.obstacles
        targets = self._company_cap(targets)
        v = (targets.left + targets.right) / 2.0
        gap = ctx.ahead_cm if v > 0 else ctx.behind_cm if v < 0 else None
        coming = self.watch.coming_cm if v > 0 else None  # obstacles.coming_cm
        if coming is not None and (gap is None or coming < gap):
            gap, held = coming, False  # brakes for it, but is held up by it only if seen
        else:
            held = True
        if gap is None:
            self._held_since = None
            return targets
        if (
            v > 0
            and gap < cfg.halt_cm
            and ctx.speed / ctx.motion.mps_per_unit > cfg.halt_speed
            and not ctx.recovering
        ):
            # Seen too late to ramp down (obstacles.halt_cm): stop now, past the slew limit.
            self.halt = True
            targets, v = STOP, 0.0
        # Something seen coming the other way (obstacles.head_on_cm): stop now, past the
        # slew limit, and go on being held up by it (patience by rank decides who gives way).
        head_on = (
            v > 0
            and held
            and gap < cfg.head_on_cm
            and self.watch.closing
            and ctx.speed / ctx.motion.mps_per_unit > cfg.head_on_speed
        )
        cap = ctx.motion.stopping_speed(max(0.0, (gap - cfg.stop_cm) / 200.0))
        if abs(v) <= cap:
            self._held_since = None
            return targets
        scale = cap / abs(v) if cap >= self.config.motion.min_drive else 0.0
        governed = WheelTargets(targets.left * scale, targets.right * scale)
        if head_on:
            self.halt = True
            governed = STOP
        if v < 0 or ctx.recovering or not held:
            return governed
        if self._held_since is None or gap > self._held_gap + cfg.margin_cm:
            # held from now on (or again: what held the robot up is moving off)
            self._held_since, self._held_gap = t, gap
            return governed
        self._held_gap = min(self._held_gap, gap)
        if t - self._held_since >= self._patience_now(ctx) and ctx.give_way is None:
            self._held_since = None
            self._blocked_ahead()
        return governed

    def _patience_now(self, ctx: Context) -> float:
        """How long an obstacle ahead may hold the robot up before it gives way.

        By rank alone, a robot driving home a few cells from its start gave way to one
        still searching round the start cells, again and again, and timed out (the real
        simulator, five robots: six times within four cells of home).  On its way home it
        waits ``obstacles.returning_wait_s`` longer, more than the ranks' spread: the
        searching robot, which has time and other places to go, gives way first.  Two
        robots both on their way home keep the rank's order: no deadlock.
        """
        if ctx.phase is _RETURNING:
            return self._patience_s + self.config.obstacles.returning_wait_s
        return self._patience_s

    def _company_cap(self, targets: WheelTargets) -> WheelTargets:
        """With company near, drive forward no faster than ``obstacles.company_cruise``.

        Another robot ahead reads like the wall that may stand there until it is 10-20 cm
        off (docs/agent.md, tenth round): from exploring speed, two robots closing then
        touch before either has stopped.  Slower, the same late sighting leaves room to
        stop, so the approach limit holds.  Both wheels scale alike: an arc keeps its
        radius.  Alone (no company) nothing changes.
        """
        cfg, ctx = self.config.obstacles, self.ctx
        cruise = cfg.company_cruise
        v = (targets.left + targets.right) / 2.0
        if cruise <= 0.0 or v <= cruise or not self.surveyor.company:
            return targets
        seen = ctx.obstacle_at
        if cfg.company_near_s > 0.0 and (seen is None or ctx.elapsed - seen > cfg.company_near_s):
            return targets
        if cfg.company_cells > 0.0:
            reach = cfg.company_cells * ctx.geometry.cell_m
            within = cfg.company_near_s or cfg.doubt_s
            if not self.surveyor.company_seen_within(ctx.pose.x, ctx.pose.y, reach, within):
                return targets
        scale = cruise / v
        return WheelTargets(targets.left * scale, targets.right * scale)

    def _bumped(self, p: Perception, ctx: Context) -> None:
        """A collision the beams did not see coming is something against the front.

        Two robots meeting askew touch between the IR cones: each wheel twitch
        then counts another collision.  For ``obstacles.bump_hold_s`` after a
        touch the agent acts as if an obstacle stood against its front: the
        reflex backs off, then the approach is held and, past the patience,
        the cell is blocked and given way to.

        A touch again soon after the last one's hold (a corner rubbed on the way
        past a post, or a robot pushed against) doubles the hold, up to
        ``obstacles.bump_hold_max_s``: backing off a little and driving the same
        line again pinned robots against the same thing for minutes.
        """
        cfg = self.config.obstacles
        if not cfg.enabled:
            return
        last = self._bump_at
        if p.observation.collision:
            if last is not None and ctx.elapsed - last > self._bump_hold:  # a new touch
                again = ctx.elapsed - last <= self._bump_hold + cfg.bump_repeat_s
                self._bump_hold = (
                    min(2.0 * self._bump_hold, cfg.bump_hold_max_s) if again else cfg.bump_hold_s
                )
            self._bump_at = ctx.elapsed
        if self._bump_at is not None and ctx.elapsed - self._bump_at <= self._bump_hold:
            ctx.ahead_cm = 0.0

    def _seen_clear(self, p: Perception) -> None:
        """A blocked cell next to the robot seen empty now is tried again at once."""
        on_axis = self.config.survey.on_axis_rad
        # Only standing (waiting): a robot on the move re-plans anyway, and one that drove
        # into a cell it had just seen empty met the robot coming back and was pinned there.
        standing = self.ctx.resting_cycles >= self.config.obstacles.clear_cycles
        clear = self.watch.seen_clear(
            self.map, self.ctx.pose, p.ir_cm, p.ir_latest_cm, on_axis, standing=standing
        )
        for cell in clear:
            if self.map.unblock(cell):
                self.ctx.log(f"obstacles: {self.map.report(cell)} is clear now; tried again")

    def _blocked_ahead(self) -> None:
        """Held up long enough: block the obstacle's cell and ask GiveWay to sort it out."""
        ctx = self.ctx
        ahead = ctx.heading.step(ctx.cell)
        cell = next((s.cell for s in self.watch.sightings if s.sensor == "front"), ahead)
        if cell == ctx.cell:
            cell = ctx.heading.step(ctx.cell)
        if not self.map.contains(cell):
            return
        ctx.block(cell)
        ctx.give_way = cell
        ctx.log(f"obstacles: held up by something at {self.map.report(cell)} (not a wall)")

    def _watch(self, t: float) -> None:
        """The progress watchdog: no new cell, phase or path step for ``stall_s`` → recover."""
        ctx, cfg = self.ctx, self.config.watchdog
        phase = ctx.phase
        if not cfg.enabled or phase is _HOME or phase is _EXHAUSTED:  # phase.finished
            return
        # Progress: a new cell, a phase change, something new on the map, or a
        # step along the current path.  Re-planning the same path is not.
        key = (ctx.path_version, len(ctx.path))
        stepped = self._path_key is not None and (
            key[0] == self._path_key[0] and key[1] < self._path_key[1]
        )
        self._path_key = key
        progress = (len(self.trail), phase, self.map.version)
        if progress != self._progress or stepped or ctx.recovering or ctx.standing_by:
            self._progress, self._progress_at = progress, t
            return
        if t - self._progress_at < cfg.stall_s:
            return
        self.recoveries += 1
        ctx.recovering = True
        self._progress_at = t
        self.localiser.doubt()  # let the walls pull a wrong pose back
        ctx.log(
            f"watchdog: no progress for {cfg.stall_s:.0f} s at {self.map.report(ctx.cell)}; "
            f"recovery {self.recoveries}"
        )

    def _phase_changed(self, before: Phase, t: float) -> None:
        ctx = self.ctx
        if before is Phase.SEARCHING and ctx.target_cell is not None:
            self.found_target_at = t
        if ctx.phase is Phase.RETURNING:
            assert ctx.target_cell is not None
            # From the target, or from where it stands if it goes home from there (the arena
            # took the return already: ``behaviours.return_from``).
            self.return_trail = [ctx.cell if home_from_here(ctx) else ctx.target_cell]
            self.return_started_at = t
            route = path_home(self.map, ctx.cell, heading=ctx.heading)
            self.return_estimate_s = (
                ctx.timer.route_s(route.cells, ctx.heading) if route is not None else None
            )
        if ctx.phase.finished:
            self.finished_at = t
        self._indicators = Indicators(
            visiting=self.found_target_at is not None or ctx.target_cell is not None,
            returning=self.return_started_at is not None,
            end=ctx.phase is Phase.HOME,
        )

    def set_time_limit(self, seconds: float) -> None:
        """The robot's world sets the competition's clock (CiberRato's SimTime)."""
        current = self.config.budget.time_limit_s
        if current is not None and current <= seconds:
            return  # the user's own limit is the tighter one
        budget = self.config.budget.model_copy(update={"time_limit_s": seconds})
        self.config = self.config.model_copy(update={"budget": budget})
        self.ctx.config = self.config

    def phase_times(self) -> PhaseTimes:
        """Robot seconds per phase: what competitors are ranked by."""
        t0 = self.t0
        if t0 is None:
            return PhaseTimes(None, None, None)

        def span(a: float | None, b: float | None) -> float | None:
            return None if a is None or b is None else b - a

        end = self.finished_at
        return PhaseTimes(
            span(t0, self.found_target_at),
            span(self.found_target_at, self.return_started_at),
            span(self.return_started_at, end),
        )

    def budget_status(self) -> BudgetStatus:
        """The clock as a competitor reads it: elapsed, left, per phase, does the proof fit."""
        ctx = self.ctx
        left = ctx.time_left
        # The dashboard asks every cycle; the way home only changes with the map, the
        # cell or the heading (a search per cycle on a 64x64 map would load the loop).
        key = (self.map.version, ctx.cell, ctx.heading)
        if key != self._home_key:
            home = path_home(self.map, ctx.cell, heading=ctx.heading)
            self._home_s = ctx.timer.route_s(home.cells, ctx.heading) if home else None
            self._home_key = key
        home_s = self._home_s
        return BudgetStatus(
            ctx.elapsed,
            self.config.budget.time_limit_s,
            left,
            home_s,
            None if left is None or home_s is None else ctx.fits(home_s),
            ctx.proof,
            self.recoveries,
            self.phase_times(),
        )

    @property
    def obstacles(self) -> ObstacleFigures:
        """What the run saw that was no wall (the summary's and the dashboard's figures)."""
        return ObstacleFigures(
            self.watch.count,
            self.surveyor.obstacle_looks,
            self.surveyor.suspect_walls,
            tuple(sorted(self.map.blocked)),
        )

    @property
    def return_cells(self) -> int:
        return max(0, len(self.return_trail) - 1)


def _next_cell(ctx: Context) -> Cell | None:
    """The cell the robot drives into next: the first of its way ahead beside its own."""
    here = ctx.cell
    for cell in ctx.path[:2]:
        if cell != here:
            return cell if abs(cell[0] - here[0]) + abs(cell[1] - here[1]) == 1 else None
    return None


def _patience(config: AgentConfig) -> float:
    """How long an obstacle may hold the robot up: by its rank, or a seeded random share."""
    cfg = config.obstacles
    if cfg.rank > 0:
        return cfg.patience_s + cfg.rank_wait_s * max(0, cfg.ranks - cfg.rank)
    return cfg.patience_s + cfg.rank_wait_s * cfg.ranks * random.Random(cfg.seed).random()
