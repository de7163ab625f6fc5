"""The CiberRato robot's per-cycle models, on a lab built from one of our ``Maze``s.

Written from the published description of the models (docs/ciberrato.md),
not from the simulator's code.  Units are the simulator's: lengths in robot
diameters (a cell is 2 units), angles in radians counter-clockwise from +x,
time in cycles.

Walls are 0.2 units thick about their grid lines and follow the way the
simulator draws a lab's rows: each vertical wall covers one cell side
(``x ∈ [2i−0.1, 2i+0.1]``, ``y ∈ [2j, 2j+2]``); consecutive horizontal walls on
one grid line merge into one run (``y ∈ [2j−0.1, 2j+0.1]``).  The outer border
is a zero-thickness rectangle ``(0, 0)–(W, H)``, not a thick wall, which is why
the maze's boundary walls are not turned into rectangles.  The IR model looks
at every rectangle corner, so the split into rectangles is visible in the IR
values near wall joints and matters for agreeing with the real simulator.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pathfinder.maze.model import Maze
from pathfinder.robots.ciberrato import (
    IR_CONE_DEG,
    ROBOT_RADIUS,
    TARGET_RADIUS,
    UNITS_PER_CELL,
    WALL_HALF,
)

IR_APERTURE = math.radians(IR_CONE_DEG)
"""Half-width of an IR sensor's cone: rays at the axis and ±this."""
IR_NEAR = 0.01
"""Closer than this, 1/d reads as ``IR_MAX``."""
IR_MAX = 100.0
LINE_AHEAD = 0.438
LINE_OFFSETS = (0.24, 0.16, 0.08, 0.0, -0.08, -0.16, -0.24)
"""Lateral offsets of the 7 line-sensor points, leftmost (first character) first."""
# PathFinder labs use Radius 1 (TARGET_RADIUS); our mazes give target cells, each read as
# a disc of that radius.


def wrap(theta: float) -> float:
    """An angle in (−π, π]."""
    theta = math.fmod(theta, 2 * math.pi)
    if theta <= -math.pi:
        theta += 2 * math.pi
    elif theta > math.pi:
        theta -= 2 * math.pi
    return theta


def round_tenth(value: float) -> float:
    """Half-up rounding to 0.1, as the simulator prints sensor values."""
    return math.floor(value * 10.0 + 0.5) / 10.0


def round_half_away(value: float) -> int:
    return int(math.copysign(math.floor(abs(value) + 0.5), value))


@dataclass(frozen=True)
class Lab:
    """Wall rectangles (``x0, y0, x1, y1`` rows), their corners and the border, in units."""

    width: float
    height: float
    walls: np.ndarray
    corners: np.ndarray
    target_centres: tuple[tuple[float, float], ...]

    @classmethod
    def from_maze(cls, maze: Maze) -> Lab:
        u, h = float(UNITS_PER_CELL), WALL_HALF
        rects: list[tuple[float, float, float, float]] = []
        for y in range(maze.height):
            for x in range(1, maze.width):
                if maze.vertical[y][x]:
                    rects.append((u * x - h, u * y, u * x + h, u * (y + 1)))
        for y in range(1, maze.height):
            x = 0
            while x < maze.width:
                if not maze.horizontal[y][x]:
                    x += 1
                    continue
                first = x
                while x < maze.width and maze.horizontal[y][x]:
                    x += 1
                rects.append((u * first, u * y - h, u * x, u * y + h))
        walls = np.array(rects, dtype=float).reshape(-1, 4)
        width, height = u * maze.width, u * maze.height
        corner_list = [(width * i, height * j) for i in (0, 1) for j in (0, 1)]
        for x0, y0, x1, y1 in rects:
            corner_list += [(x0, y0), (x1, y0), (x0, y1), (x1, y1)]
        centres = tuple((u * tx + u / 2, u * ty + u / 2) for tx, ty in maze.targets)
        return cls(width, height, walls, np.array(corner_list, dtype=float), centres)

    # -- geometry ---------------------------------------------------------------------------

    def wall_clearance(self, x: float, y: float) -> float:
        """Distance from a point to the nearest wall face or the border (0 inside a wall)."""
        border = min(x, self.width - x, y, self.height - y)
        if not len(self.walls):
            return border
        w = self.walls
        dx = np.maximum(np.maximum(w[:, 0] - x, 0.0), x - w[:, 2])
        dy = np.maximum(np.maximum(w[:, 1] - y, 0.0), y - w[:, 3])
        return min(border, float(np.sqrt(dx * dx + dy * dy).min()))

    def collides(self, x: float, y: float) -> bool:
        return self.wall_clearance(x, y) < ROBOT_RADIUS

    def inside_wall(self, x: float, y: float) -> bool:
        w = self.walls
        return bool(((w[:, 0] <= x) & (x <= w[:, 2]) & (w[:, 1] <= y) & (y <= w[:, 3])).any())

    def ray(self, ox: float, oy: float, angle: float) -> float:
        """Distance along a ray to the first wall face or the border."""
        dx, dy = math.cos(angle), math.sin(angle)
        best = math.inf
        if dx > 1e-12:
            best = (self.width - ox) / dx
        elif dx < -1e-12:
            best = -ox / dx
        if dy > 1e-12:
            best = min(best, (self.height - oy) / dy)
        elif dy < -1e-12:
            best = min(best, -oy / dy)
        best = max(best, 0.0)
        if not len(self.walls):
            return best
        w = self.walls
        sx = dx if abs(dx) > 1e-12 else 1e-12
        sy = dy if abs(dy) > 1e-12 else 1e-12
        tx0, tx1 = (w[:, 0] - ox) / sx, (w[:, 2] - ox) / sx
        ty0, ty1 = (w[:, 1] - oy) / sy, (w[:, 3] - oy) / sy
        near = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
        far = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
        hit = (far >= near) & (far >= 0.0)
        if hit.any():
            best = min(best, float(np.maximum(near[hit], 0.0).min()))
        return best

    def corner_distance(self, ox: float, oy: float, axis: float) -> float:
        """Distance to the nearest wall or border corner within the IR cone about ``axis``."""
        vx = self.corners[:, 0] - ox
        vy = self.corners[:, 1] - oy
        bearing = np.arctan2(vy, vx) - axis
        off = np.abs((bearing + math.pi) % (2 * math.pi) - math.pi)
        inside = off <= IR_APERTURE + 1e-12
        if not inside.any():
            return math.inf
        return float(np.sqrt(vx[inside] ** 2 + vy[inside] ** 2).min())

    def target_index(self, x: float, y: float) -> int:
        """0 when the robot is on the target area (any target cell's disc), else −1.

        CiberRato numbers each target; our mazes mark a target *area* of cells,
        which is scored as the one target a PathFinder lab has.
        """
        reach = TARGET_RADIUS - ROBOT_RADIUS
        for tx, ty in self.target_centres:
            if math.hypot(x - tx, y - ty) <= reach + 1e-9:
                return 0
        return -1


def disc_distance(ox: float, oy: float, axis: float, cx: float, cy: float) -> float:
    """Distance from a sensor to another robot's disc inside its ±30° cone, or inf."""
    vx, vy = cx - ox, cy - oy
    centre = math.hypot(vx, vy)
    if centre <= ROBOT_RADIUS:
        return 0.0
    if abs(wrap(math.atan2(vy, vx) - axis)) <= IR_APERTURE:
        return centre - ROBOT_RADIUS
    best = math.inf
    for edge in (axis - IR_APERTURE, axis + IR_APERTURE):
        dx, dy = math.cos(edge), math.sin(edge)
        along = vx * dx + vy * dy
        miss2 = centre * centre - along * along
        if along > 0 and miss2 <= ROBOT_RADIUS**2:
            best = min(best, along - math.sqrt(ROBOT_RADIUS**2 - miss2))
    return best


@dataclass
class Body:
    """One robot's physical state: true pose and the motors' lagged outputs."""

    x: float
    y: float
    theta: float
    out_left: float = 0.0
    out_right: float = 0.0
    in_left: float = 0.0
    in_right: float = 0.0


def hears(speaker: Body, listener: Body, within: float) -> bool:
    """Whether ``listener`` hears what ``speaker`` says: their centres nearer than ``within``
    lab units (walls do not stop it; a robot hears itself)."""
    return math.hypot(speaker.x - listener.x, speaker.y - listener.y) < within


def motor_output(command: float, previous: float, gain: float) -> float:
    """The simulator's motor lag: halfway to the command each cycle, times a noisy gain."""
    return (command + previous) / 2.0 * gain


def next_pose(body: Body) -> tuple[float, float, float]:
    """Pose after one cycle at the current outputs (differential drive, wheel radius 0.5)."""
    v = (body.out_left + body.out_right) / 2.0
    omega = (body.out_right - body.out_left) / (2.0 * ROBOT_RADIUS)
    return (
        body.x + v * math.cos(body.theta),
        body.y + v * math.sin(body.theta),
        wrap(body.theta + omega),
    )


class Physics:
    """All robots on one lab, advanced one cycle at a time with one seeded generator."""

    def __init__(
        self,
        lab: Lab,
        rng: random.Random,
        *,
        motors_noise: float,
        obstacle_noise: float,
        compass_noise: float,
        line_true_prob: float,
    ) -> None:
        self.lab = lab
        self.rng = rng
        self.motors_noise = motors_noise
        self.obstacle_noise = obstacle_noise
        self.compass_noise = compass_noise
        self.line_true_prob = line_true_prob

    def _gain(self) -> float:
        if self.motors_noise <= 0:
            return 1.0
        return self.rng.gauss(1.0, self.motors_noise / 100.0)

    def move(self, bodies: Sequence[Body], held: Sequence[bool] = ()) -> list[tuple[bool, bool]]:
        """One cycle of motion for every body; per body ``(wall_hit, robot_hit)``.

        A ``held`` body (its run is over: the simulator keeps a finished robot where it
        is) takes no new pose, whatever its motors say; the others meet it where it stands.
        """
        planned = []
        for i, body in enumerate(bodies):
            body.out_left = motor_output(body.in_left, body.out_left, self._gain())
            body.out_right = motor_output(body.in_right, body.out_right, self._gain())
            pose = next_pose(body)
            planned.append((body.x, body.y, body.theta) if i < len(held) and held[i] else pose)
        flags = []
        for i, (body, (x, y, _)) in enumerate(zip(bodies, planned, strict=True)):
            wall = self.lab.collides(x, y)
            robot = any(
                _moving_into(body, x, y, planned[j][0], planned[j][1])
                for j in range(len(bodies))
                if j != i
            )
            flags.append((wall, robot))
        for body, (x, y, theta), (wall, robot) in zip(bodies, planned, flags, strict=True):
            if not (wall or robot):
                body.x, body.y = x, y
            body.theta = theta
        return flags

    def ir_distance(self, body: Body, angle: float, others: Sequence[Body] = ()) -> float:
        axis = body.theta + angle
        sx = body.x + ROBOT_RADIUS * math.cos(axis)
        sy = body.y + ROBOT_RADIUS * math.sin(axis)
        lab = self.lab
        best = min(
            lab.ray(sx, sy, axis),
            lab.ray(sx, sy, axis - IR_APERTURE),
            lab.ray(sx, sy, axis + IR_APERTURE),
            lab.corner_distance(sx, sy, axis),
        )
        for other in others:
            best = min(best, disc_distance(sx, sy, axis, other.x, other.y))
        return best

    def ir_value(self, body: Body, angle: float, others: Sequence[Body] = ()) -> float:
        d = self.ir_distance(body, angle, others)
        inverse = IR_MAX if d <= IR_NEAR else 1.0 / d
        noise = self.rng.gauss(0.0, self.obstacle_noise) if self.obstacle_noise > 0 else 0.0
        return round_tenth(inverse + noise)

    def compass(self, body: Body) -> int:
        noise = self.rng.gauss(0.0, self.compass_noise) if self.compass_noise > 0 else 0.0
        return round_half_away(math.degrees(wrap(body.theta + math.radians(noise))))

    def line(self, body: Body) -> str:
        c, s = math.cos(body.theta), math.sin(body.theta)
        bits = []
        for offset in LINE_OFFSETS:
            px = body.x + LINE_AHEAD * c - offset * s
            py = body.y + LINE_AHEAD * s + offset * c
            bit = self.lab.inside_wall(px, py)
            if self.line_true_prob < 1.0 and self.rng.random() > self.line_true_prob:
                bit = not bit
            bits.append("1" if bit else "0")
        return "".join(bits)


def _moving_into(body: Body, x: float, y: float, ox: float, oy: float) -> bool:
    """A robot is flagged when the next centres are closer than 1 and it moves towards the other."""
    if math.hypot(x - ox, y - oy) >= 2 * ROBOT_RADIUS:
        return False
    v = (body.out_left + body.out_right) / 2.0
    if v == 0:
        return False
    off = abs(wrap(math.atan2(oy - body.y, ox - body.x) - body.theta))
    return off < math.pi / 2 if v > 0 else off > math.pi / 2
