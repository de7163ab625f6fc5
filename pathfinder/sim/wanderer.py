"""A wandering obstacle: something that is not a wall walking the maze (a foot, a robot).

It is a disc that walks from cell centre to cell centre through open sides,
choosing its next cell at random (from its own seeded generator, so a run
without wanderers draws exactly what it drew before), and turning back only
at a dead end.  It never pushes the robot: it waits while its next step
would come within 10 cm of the body, and after a second turns back.  The IR
rays see it, and the robot driving into it is a collision, as with a wall.
"""

from __future__ import annotations

import math
import random

from pathfinder.config import ArenaConfig
from pathfinder.maze.model import Maze
from pathfinder.types import Cell, Heading


class Wanderer:
    def __init__(
        self,
        maze: Maze,
        geometry: ArenaConfig,
        start: Cell,
        *,
        radius_m: float,
        speed_mps: float,
        seed: int,
    ) -> None:
        self.maze = maze
        self.geometry = geometry
        self.radius_m = radius_m
        self.speed_mps = speed_mps
        self.rng = random.Random(seed)
        self.cell = start
        self.previous: Cell | None = None
        self.x, self.y = geometry.centre(start)
        self.goal = self._next()
        self.waited = 0.0  # seconds waited for the robot to make room
        self.patience_s = 1.0
        self.gap_m = 0.1  # it keeps this far from the robot's body, as a robot would

    def _next(self) -> Cell:
        here = self.cell
        ways = [
            h.step(here)
            for h in Heading
            if not self.maze.has_wall(here, h) and self.maze.contains(h.step(here))
        ]
        onward = [c for c in ways if c != self.previous] or ways or [here]
        return self.rng.choice(onward)

    def advance(self, dt: float, robot_x: float, robot_y: float, robot_r: float) -> None:
        """Walk ``dt`` seconds on towards the next cell, unless that would touch the robot."""
        gx, gy = self.geometry.centre(self.goal)
        dx, dy = gx - self.x, gy - self.y
        left = math.hypot(dx, dy)
        step = min(left, self.speed_mps * dt)
        if left > 1e-9:
            nx, ny = self.x + dx / left * step, self.y + dy / left * step
            if math.hypot(nx - robot_x, ny - robot_y) < self.radius_m + robot_r + self.gap_m:
                # it waits for the robot rather than push it, and after a while turns back
                self.waited += dt
                if self.waited >= self.patience_s:
                    self.waited = 0.0
                    self.goal, self.previous = self.cell, self.goal
                return
            self.waited = 0.0
            self.x, self.y = nx, ny
        if step >= left - 1e-9:
            self.previous, self.cell = self.cell, self.goal
            self.goal = self._next()

    def overlaps(self, x: float, y: float, r: float) -> bool:
        return math.hypot(x - self.x, y - self.y) < self.radius_m + r

    def ray(self, ox: float, oy: float, dx: float, dy: float, limit: float) -> float:
        """Distance along a unit ray to the disc's edge, or ``limit``."""
        fx, fy = self.x - ox, self.y - oy
        along = fx * dx + fy * dy
        if along <= 0:
            return limit
        miss2 = fx * fx + fy * fy - along * along
        r2 = self.radius_m * self.radius_m
        if miss2 > r2:
            return limit
        hit = along - math.sqrt(r2 - miss2)
        return min(limit, max(0.0, hit))
