"""Wall-based pose correction: how CorrectPosition knows the odometry is off.

Walls stand only on grid lines, so every IR range to a wall the map already
knows says where the robot is across that wall.  A small extended Kalman
filter over the pose error weighs those ranges against odometry drift: it
predicts each range by casting a ray through the *known* map (a ray that
crosses an unknown connection is not used), and corrects the pose by the
innovation.  Side walls seen while driving fix the lateral offset and, over
distance, the heading; front walls fix the position along the corridor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pathfinder.agent.config import LocaliserConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.config import ArenaConfig, IRSensorConfig
from pathfinder.types import EdgeState, Heading, Pose

Matrix = list[list[float]]

_INITIAL_P: Matrix = [[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 4e-4]]  # 1 cm, 1 cm, 1.1°


@dataclass(frozen=True, slots=True)
class RayHit:
    distance: float  # metres from the sensor to the wall face
    vertical: bool  # the face is on a vertical grid line (x = const)


def cast_known(
    gmap: GridMap,
    cell_m: float,
    half_t: float,
    x: float,
    y: float,
    angle: float,
    max_range: float,
    post_margin: float,
) -> RayHit | None:
    """First known wall along the ray, or None (nothing known in range, or an unknown crossed)."""
    dx, dy = math.cos(angle), math.sin(angle)
    cx, cy = math.floor(x / cell_m), math.floor(y / cell_m)  # the cell, unpacked: hot loop
    if not gmap.contains((cx, cy)):
        return None
    step_x = 1 if dx > 0 else -1
    step_y = 1 if dy > 0 else -1
    while True:
        bx = (cx + (1 if dx > 0 else 0)) * cell_m
        by = (cy + (1 if dy > 0 else 0)) * cell_m
        tx = (bx - x) / dx if abs(dx) > 1e-12 else math.inf
        ty = (by - y) / dy if abs(dy) > 1e-12 else math.inf
        vertical = tx < ty
        t = tx if vertical else ty
        if t - half_t > max_range:
            return None
        side = (
            (Heading.E if dx > 0 else Heading.W)
            if vertical
            else (Heading.N if dy > 0 else Heading.S)
        )
        state = gmap.connection((cx, cy), side)
        if state is EdgeState.UNDEFINED:
            return None
        if state is EdgeState.OCCUPIED:
            if vertical:
                face = bx - step_x * half_t
                dist = (face - x) / dx
                along = y + dy * dist
            else:
                face = by - step_y * half_t
                dist = (face - y) / dy
                along = x + dx * dist
            offset = along - round(along / cell_m) * cell_m
            if abs(offset) < post_margin or dist <= 0:
                return None
            return RayHit(dist, vertical)
        if vertical:
            cx += step_x
        else:
            cy += step_y


class Localiser:
    """Tracks the pose uncertainty and turns IR ranges into pose corrections."""

    def __init__(
        self,
        config: LocaliserConfig,
        sensors: tuple[IRSensorConfig, ...],
        geometry: ArenaConfig,
    ) -> None:
        self.config = config
        self.sensors = sensors
        self.cell_m = geometry.cell_m
        self.half_t = geometry.wall_thickness_m / 2
        self.P: Matrix = [row[:] for row in _INITIAL_P]
        self.used = 0
        self.rejected = 0
        self.reacquired = 0
        self._doubt = 0  # consecutive cycles whose usable ranges were all rejected

    def predict(self, before: Pose, after: Pose) -> None:
        """Grow the uncertainty with the odometry increment between two poses."""
        cfg = self.config
        ds = math.hypot(after.x - before.x, after.y - before.y)
        dth = abs(math.remainder(after.theta - before.theta, math.tau))
        if ds == 0 and dth == 0:
            return
        # F = [[1,0,-ds sin],[0,1,ds cos],[0,0,1]]: heading error becomes lateral error
        a, b = -ds * math.sin(after.theta), ds * math.cos(after.theta)
        P = self.P
        FP = [
            [P[0][0] + a * P[2][0], P[0][1] + a * P[2][1], P[0][2] + a * P[2][2]],
            [P[1][0] + b * P[2][0], P[1][1] + b * P[2][1], P[1][2] + b * P[2][2]],
            [P[2][0], P[2][1], P[2][2]],
        ]
        new = [
            [FP[0][0] + FP[0][2] * a, FP[0][1] + FP[0][2] * b, FP[0][2]],
            [FP[1][0] + FP[1][2] * a, FP[1][1] + FP[1][2] * b, FP[1][2]],
            [FP[2][0] + FP[2][2] * a, FP[2][1] + FP[2][2] * b, FP[2][2]],
        ]
        q_pos = (cfg.sigma_per_m * ds) ** 2
        q_th = (cfg.sigma_theta_per_rad * dth) ** 2 + (cfg.sigma_theta_per_m * ds) ** 2
        new[0][0] += q_pos
        new[1][1] += q_pos
        new[2][2] += q_th
        self.P = new

    def correct(self, gmap: GridMap, pose: Pose, ranges_cm: tuple[float, ...]) -> Pose:
        """The pose corrected by every usable IR range (returns ``pose`` if none is)."""
        cfg = self.config
        if not cfg.enabled:
            return pose
        x, y, th = pose.x, pose.y, pose.theta
        used = rejected = 0
        for sensor, z_cm in zip(self.sensors, ranges_cm, strict=True):
            z = z_cm / 100.0
            if z > cfg.max_range_m + cfg.gate_m:
                continue  # nothing near enough to be a known wall
            beta = math.radians(sensor.angle_deg)
            alpha = th + beta
            sx = x + sensor.radius_m * math.cos(alpha)
            sy = y + sensor.radius_m * math.sin(alpha)
            hit = cast_known(
                gmap, self.cell_m, self.half_t, sx, sy, alpha, cfg.max_range_m, cfg.post_margin_m
            )
            if hit is None:
                continue
            h = hit.distance
            if hit.vertical:
                c = math.cos(alpha)
                if abs(c) < cfg.min_incidence_cos:
                    continue
                H = (-1.0 / c, 0.0, (sensor.radius_m + h) * math.tan(alpha))
            else:
                s = math.sin(alpha)
                if abs(s) < cfg.min_incidence_cos:
                    continue
                H = (0.0, -1.0 / s, -(sensor.radius_m + h) / math.tan(alpha))
            innovation = z - h
            r = (cfg.ir_sigma_m + cfg.ir_sigma_rel * h) ** 2
            P = self.P
            PH = [P[i][0] * H[0] + P[i][1] * H[1] + P[i][2] * H[2] for i in range(3)]
            S = H[0] * PH[0] + H[1] * PH[1] + H[2] * PH[2] + r
            if abs(innovation) > cfg.gate_m or innovation * innovation > cfg.gate_sigmas**2 * S:
                rejected += 1
                continue
            K = [PH[i] / S for i in range(3)]
            x += K[0] * innovation
            y += K[1] * innovation
            th += K[2] * innovation
            new = [[P[i][j] - K[i] * PH[j] for j in range(3)] for i in range(3)]
            self.P = [
                [(new[i][j] + new[j][i]) / 2 for j in range(3)] for i in range(3)
            ]  # symmetric
            used += 1
        self.used += used
        self.rejected += rejected
        self._doubt = self._doubt + 1 if rejected and not used else 0
        if self._doubt >= cfg.reacquire_after:
            # The walls keep disagreeing with a confident filter: it is the
            # filter that is wrong (an unmodelled slip, a bump).  Widen it so
            # the next ranges can pull the pose back.
            if self.P[0][0] + self.P[1][1] < 2 * cfg.max_doubt_m**2:  # never past doubt itself
                self.P = [[v * cfg.reacquire_inflation for v in row] for row in self.P]
                self.reacquired += 1
            self._doubt = 0
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
            self.P = [row[:] for row in _INITIAL_P]  # numerical trouble: forget, keep odometry
            return pose
        if (x, y, th) == (pose.x, pose.y, pose.theta):
            return pose
        return Pose(x, y, math.remainder(th, math.tau))

    def doubt(self) -> None:
        """Forget most of the confidence: the next wall ranges weigh far more than odometry."""
        cfg = self.config
        self.P = [[v * cfg.reacquire_inflation for v in row] for row in self.P]
        limit = cfg.max_doubt_m**2
        for i in (0, 1):
            self.P[i][i] = max(self.P[i][i], min(limit, 4 * self.P[i][i]))
        self.reacquired += 1

    @property
    def sigma(self) -> tuple[float, float, float]:
        return tuple(math.sqrt(max(0.0, self.P[i][i])) for i in range(3))  # type: ignore[return-value]
