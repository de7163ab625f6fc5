"""The agent: one control cycle from a Perception to wheel targets.

Per cycle it (1) applies the pose offsets the filter has not applied yet,
(2) lets the localiser correct the pose from known walls, (3) lets the
surveyor turn readings into map connections, (4) keeps the trail of cells and
the run's counters, and (5) asks the arbiter for the wheel targets.  It does
no I/O, so the same code runs in the actor runtime and in unit tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.behaviours.priority_arbiter import Arbiter, ArbiterSnapshot
from pathfinder.agent.config import AgentConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.localiser import Localiser
from pathfinder.agent.motion import WheelTargets
from pathfinder.agent.sensor_filters import Perception
from pathfinder.agent.survey import Surveyor
from pathfinder.arena import Arena
from pathfinder.types import Cell, Pose


@dataclass
class Decision:
    targets: WheelTargets
    snapshot: ArbiterSnapshot
    offsets: list[Pose]
    map_changed: bool
    logs: list[str] = field(default_factory=list)


class Agent:
    def __init__(self, config: AgentConfig, arena: Arena) -> None:
        self.config = config
        self.arena = arena
        geometry = arena.geometry
        self.map = GridMap(arena.width, arena.height, arena.start)
        cx, cy = geometry.centre(arena.start)
        self.origin = Pose(cx, cy, arena.heading.angle)
        self.ctx = Context(config, self.map, pose=self.origin, geometry=geometry)
        self.localiser = Localiser(config.localiser, config.robot.ir_sensors, geometry)
        self.surveyor = Surveyor(config.survey, geometry)
        self.arbiter = Arbiter(config.behaviours)
        self.trail: list[Cell] = [arena.start]
        self.explore_cells = 0
        self.prove_cells = 0
        self.return_trail: list[Cell] = []
        self.found_target_at: float | None = None
        self._pending: list[tuple[int, Pose]] = []  # offsets sent, maybe not yet applied
        self._sent = 0
        self._previous: Pose | None = None

    @property
    def phase(self) -> Phase:
        return self.ctx.phase

    def rebase(self) -> None:
        """The robot's odometry started over: forget offsets still in flight."""
        self._pending.clear()
        self._previous = None

    def step(self, p: Perception) -> Decision:
        ctx = self.ctx
        version = self.map.version
        pose = p.pose
        self._pending = [(n, off) for n, off in self._pending if n > p.offset_seq]
        for _n, off in self._pending:
            pose = off.compose(pose)
        previous = self._previous or pose
        moved = math.hypot(pose.x - previous.x, pose.y - previous.y)
        turned = abs(math.remainder(pose.theta - previous.theta, math.tau))
        tracking = self.config.tracking
        still = moved < tracking.still_m
        ctx.still_cycles = ctx.still_cycles + 1 if still and turned < tracking.still_rad else 0
        ctx.resting_cycles = ctx.resting_cycles + 1 if still else 0
        self.localiser.predict(previous, pose)
        ctx.pose = pose
        ctx.perception = p
        # Ranges correct the pose while moving and just after stopping; long
        # stood still, the same walls would only make the filter overconfident.
        if ctx.still_cycles <= tracking.fresh_looks:
            corrected = self.localiser.correct(self.map, pose, p.ir_latest_cm)
            if corrected is not pose:
                ctx.report_offset(corrected)
        self._track_cells()
        self.surveyor.observe(self.map, p, ctx.pose, ctx.still_cycles)
        phase_before = ctx.phase
        targets, snapshot = self.arbiter.tick(ctx)
        if ctx.phase is not phase_before:
            self._phase_changed(phase_before, p.t)
        offsets = ctx.take_offsets()
        for off in offsets:
            self._sent += 1
            self._pending.append((self._sent, off))
        self._previous = ctx.pose
        logs, ctx.log_lines = ctx.log_lines, []
        return Decision(targets, snapshot, offsets, self.map.version != version, logs)

    def _track_cells(self) -> None:
        ctx = self.ctx
        cell = ctx.cell
        if cell == self.trail[-1] or not self.map.contains(cell):
            return
        half = ctx.geometry.cell_m / 2 - self.config.tracking.enter_margin_m
        cx, cy = ctx.centre(cell)
        if abs(ctx.pose.x - cx) > half or abs(ctx.pose.y - cy) > half:
            return
        self.trail.append(cell)
        self.map.visit(cell)
        if ctx.phase is Phase.SEARCHING:
            self.explore_cells += 1
        elif ctx.phase is Phase.PROVING:
            self.prove_cells += 1
        elif ctx.phase is Phase.RETURNING and self.return_trail and self.return_trail[-1] != cell:
            self.return_trail.append(cell)

    def _phase_changed(self, before: Phase, t: float) -> None:
        ctx = self.ctx
        if before is Phase.SEARCHING and ctx.target_cell is not None:
            self.found_target_at = t
        if ctx.phase is Phase.RETURNING:
            assert ctx.target_cell is not None
            self.return_trail = [ctx.target_cell]

    @property
    def return_cells(self) -> int:
        return max(0, len(self.return_trail) - 1)
