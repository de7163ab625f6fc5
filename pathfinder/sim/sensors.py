"""The robot's exteroceptive sensors: three Sharp IR rangers and five line sensors.

Both take the robot's true pose as ``(x, y, cos θ, sin θ)`` so the world
computes the trigonometry once per cycle, and both draw their noise from the
world's single normal stream (a ground bit flips when a standard normal
exceeds the matching quantile, so no second random stream is needed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from statistics import NormalDist
from typing import Protocol

from pathfinder.config import SimConfig
from pathfinder.maze.model import Maze
from pathfinder.sim.raycast import WallGrid
from pathfinder.sim.wanderer import Wanderer

_BOX_SLACK_M = 1e-6  # far above float rounding, far below a sensor's spacing


class Normals(Protocol):
    def take(self, n: int) -> list[float]: ...


class IRSensors:
    """Left, front and right rangers; each reads the nearest hit over a narrow cone."""

    def __init__(self, config: SimConfig, grid: WallGrid, normals: Normals) -> None:
        ir, nz = config.ir, config.noise
        self._grid = grid
        self._normals = normals
        self._min_m = ir.min_range_cm / 100.0
        self._max_m = ir.max_range_cm / 100.0
        self._gain_m = ir.gain / 100.0  # ADC = gain / d_cm + offset = (gain/100) / d_m + offset
        self._offset = ir.offset
        self._rel = nz.ir_sigma_rel
        self._adc = nz.ir_sigma_adc
        n = ir.cone_rays
        by_name = {s.name: s for s in config.robot.ir_sensors}
        # Per sensor: position offset in the body frame and the body-frame ray directions,
        # across the beam the agent assumes too (the sensor's own half-width).
        self._sensors = []
        for name in ("left", "front", "right"):
            sensor = by_name[name]
            half = math.radians(sensor.beam_half_angle_deg)
            spread = [0.0] if n == 1 else [half * (2 * i / (n - 1) - 1) for i in range(n)]
            # The ray nearest the axis first: a wall square to the sensor is nearest along it,
            # so the others stop sooner at that distance.  The fan's nearest hit is the same
            # in any order (each ray's hit is exact; only a nearer one replaces the best).
            spread.sort(key=abs)
            a = math.radians(sensor.angle_deg)
            rays = tuple((math.cos(a + d), math.sin(a + d)) for d in spread)
            self._sensors.append(
                (sensor.radius_m * math.cos(a), sensor.radius_m * math.sin(a), rays)
            )

    def distances(
        self, x: float, y: float, c: float, s: float, others: Sequence[Wanderer] = ()
    ) -> list[float | None]:
        """True nearest-hit distance per sensor in metres, None when nothing is in range.

        ``others`` are obstacles that are not walls (wanderers): a ray stops at them too.
        """
        fan, limit = self._grid.cast_fan, self._max_m
        out: list[float | None] = []
        for px, py, rays in self._sensors:
            ox, oy = x + c * px - s * py, y + s * px + c * py
            best = fan(ox, oy, c, s, rays, limit)
            for other in others:
                for rx, ry in rays:
                    best = min(best, other.ray(ox, oy, c * rx - s * ry, s * rx + c * ry, best))
            out.append(None if best >= limit else best)
        return out

    def read(
        self, x: float, y: float, c: float, s: float, others: Sequence[Wanderer] = ()
    ) -> tuple[int, int, int]:
        """Raw ADC values (0…1023) of left, front and right."""
        lo, hi, rel, sig = self._min_m, self._max_m, self._rel, self._adc
        gain, offset = self._gain_m, self._offset
        noise = self._normals.take(6)
        adc = [0, 0, 0]
        for i, d in enumerate(self.distances(x, y, c, s, others)):
            if d is None:
                d = hi  # nothing seen: the sensor reports its far limit
            else:
                d *= 1.0 + rel * noise[i]
                d = lo if d < lo else hi if d > hi else d
            value = round(gain / d + offset + sig * noise[3 + i])
            adc[i] = 0 if value < 0 else 1023 if value > 1023 else value
        return adc[0], adc[1], adc[2]


class GroundSensors:
    """Five line sensors ahead of the centre; black over the start and target squares."""

    def __init__(self, maze: Maze, config: SimConfig, normals: Normals) -> None:
        rc = config.robot
        self._normals = normals
        self._geometry = config.arena
        self._half = config.arena.area_size_m / 2
        self._black = {maze.start, *maze.targets}
        # The black squares as boxes, a little wider than they are: a point outside
        # every box is surely not black, without finding its cell (is_black decides
        # the rest, so rounding at a box's edge changes nothing).
        wide = self._half + _BOX_SLACK_M
        self._boxes = tuple(
            (cx - wide, cx + wide, cy - wide, cy + wide)
            for cx, cy in map(self._geometry.centre, self._black)
        )
        spacing = rc.ground_sensor_spacing_m
        # bit i sits (2 - i) spacings to the left (+y in the body frame): bit0 is leftmost.
        self._points = [(rc.ground_sensor_forward_m, (2 - i) * spacing) for i in range(5)]
        # No point lies farther than this from the centre along either axis (|fx| + |ly|
        # bounds both), so a centre that far from every box has no point in any box.
        reach = max(abs(fx) + abs(ly) for fx, ly in self._points) + _BOX_SLACK_M
        self._near = tuple(
            (x0 - reach, x1 + reach, y0 - reach, y1 + reach) for x0, x1, y0, y1 in self._boxes
        )
        p = config.noise.ground_flip_prob
        self._flip_z = (
            math.inf if p <= 0 else -math.inf if p >= 1 else NormalDist().inv_cdf(1.0 - p)
        )

    def is_black(self, x: float, y: float) -> bool:
        cell = self._geometry.cell_of(x, y)
        if cell not in self._black:
            return False
        cx, cy = self._geometry.centre(cell)
        half = self._half
        return abs(x - cx) <= half and abs(y - cy) <= half

    def read(self, x: float, y: float, c: float, s: float) -> int:
        bits = 0
        for x0, x1, y0, y1 in self._near:
            if x0 <= x <= x1 and y0 <= y <= y1:
                bits = self._black_bits(x, y, c, s)
                break
        flip_z = self._flip_z
        if flip_z != math.inf:
            noise = self._normals.take(5)
            if max(noise) > flip_z:  # rare: flips are improbable by design
                for i, z in enumerate(noise):
                    if z > flip_z:
                        bits ^= 1 << i
        return bits

    def _black_bits(self, x: float, y: float, c: float, s: float) -> int:
        """The noiseless bits of a robot near a black square."""
        bits = 0
        boxes = self._boxes
        for i, (fx, ly) in enumerate(self._points):
            px, py = x + c * fx - s * ly, y + s * fx + c * ly
            for x0, x1, y0, y1 in boxes:
                if x0 <= px <= x1 and y0 <= py <= y1:
                    if self.is_black(px, py):
                        bits |= 1 << i
                    break  # is_black looked at the point's own cell: no other box matters
        return bits
