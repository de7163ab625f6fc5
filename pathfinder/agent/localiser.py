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
from pathfinder.types import EdgeState, Pose

Matrix = list[list[float]]
_U, _O = EdgeState.UNDEFINED, EdgeState.OCCUPIED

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
    hit = _cast(
        gmap, cell_m, half_t, x, y, math.cos(angle), math.sin(angle), max_range, post_margin
    )
    return None if hit is None else RayHit(*hit)


def _cast(
    gmap: GridMap,
    cell_m: float,
    half_t: float,
    x: float,
    y: float,
    dx: float,
    dy: float,
    max_range: float,
    post_margin: float,
) -> tuple[float, bool] | None:
    """``cast_known`` along the unit direction ``(dx, dy)``: (distance, vertical) or None.

    The hot loop of every correction; what does not change along the ray
    (directions, steps, the lines' states) is settled once before it, and the
    distance to the next line on one axis is worked out again only when the
    walk crosses a line on that axis (the same expression on the same values:
    the same float as recomputing it every step).
    """
    cx, cy = math.floor(x / cell_m), math.floor(y / cell_m)  # the cell, unpacked: hot loop
    if not (0 <= cx < gmap.width and 0 <= cy < gmap.height):
        return None
    step_x, next_x = (1, 1) if dx > 0 else (-1, 0)
    step_y, next_y = (1, 1) if dy > 0 else (-1, 0)
    # The distance along the ray to the next vertical / horizontal line (inf: never met).
    tx = ((cx + next_x) * cell_m - x) / dx if abs(dx) > 1e-12 else math.inf
    ty = ((cy + next_y) * cell_m - y) / dy if abs(dy) > 1e-12 else math.inf
    horizontal, vertical = gmap.line_states
    while True:
        if tx < ty:  # the next crossing is of a vertical line (x = const)
            if tx - half_t > max_range:
                return None
            state = vertical[cy][cx + next_x]
            if state is _U:
                return None
            if state is _O:
                face = (cx + next_x) * cell_m - step_x * half_t
                dist = (face - x) / dx
                along = y + dy * dist
                offset = along - round(along / cell_m) * cell_m
                if abs(offset) < post_margin or dist <= 0:
                    return None
                return dist, True
            cx += step_x
            tx = ((cx + next_x) * cell_m - x) / dx
        else:
            if ty - half_t > max_range:
                return None
            state = horizontal[cy + next_y][cx]
            if state is _U:
                return None
            if state is _O:
                face = (cy + next_y) * cell_m - step_y * half_t
                dist = (face - y) / dy
                along = x + dx * dist
                offset = along - round(along / cell_m) * cell_m
                if abs(offset) < post_margin or dist <= 0:
                    return None
                return dist, False
            cy += step_y
            ty = ((cy + next_y) * cell_m - y) / dy


def _cone_foot(
    gmap: GridMap,
    cell_m: float,
    half_t: float,
    sx: float,
    sy: float,
    alpha: float,
    cone: tuple[float, float],
    max_range: float,
    post_margin: float,
) -> tuple[float, bool, float] | None:
    """What a wide cone reads when the nearest thing in it is the foot of one known wall.

    A cone reads the nearest obstacle inside it.  When its axis and both its
    edges all meet the same known wall face, and that face's normal lies well
    inside, the nearest point is the foot of the perpendicular: the reading is
    the perpendicular distance, the one figure the pose is sure to predict.
    ``cone`` is (half-width, how far inside it the normal must lie).  Returns
    (distance, vertical, towards) with towards = ±1 the face's side of the
    sensor (along x for a vertical face, y otherwise), or None when the cone
    sees anything else (an opening, an unknown side, a post, a second wall).
    """
    edge, inside = cone
    faces: list[tuple[bool, float]] = []
    for a in (alpha - edge, alpha, alpha + edge):
        dx, dy = math.cos(a), math.sin(a)
        hit = _cast(gmap, cell_m, half_t, sx, sy, dx, dy, max_range, post_margin)
        if hit is None:
            return None
        dist, vertical = hit
        faces.append((vertical, sx + dx * dist if vertical else sy + dy * dist))
    kind, face = faces[1]
    if any(v is not kind or abs(at - face) > 1e-6 for v, at in faces):
        return None  # an edge meets another wall than the axis does
    offset = face - (sx if kind else sy)
    towards = 1.0 if offset > 0 else -1.0
    normal = 0.0 if (kind and towards > 0) else math.pi if kind else towards * math.pi / 2
    if abs(math.remainder(alpha - normal, math.tau)) > inside:
        return None  # the foot lies outside the cone: it reads an edge ray instead
    return abs(offset), kind, towards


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
        self._sensor_geometry = tuple(
            (math.radians(s.angle_deg), s.radius_m, s.beam_half_angle_deg <= config.max_beam_deg)
            for s in sensors
        )
        # A wide cone's half-width, and how far inside it a wall's normal must lie.
        self._cones = tuple(
            (
                math.radians(s.beam_half_angle_deg),
                math.radians(s.beam_half_angle_deg - config.cone_margin_deg),
            )
            if config.wide_beams and s.beam_half_angle_deg > config.max_beam_deg
            else None
            for s in sensors
        )
        self._settled: tuple[LocaliserConfig, tuple[float, ...]] | None = None

    def _limits(self) -> tuple[float, ...]:
        """What ``correct`` reads from the configuration every cycle, worked out once per
        configuration (the models are frozen: a new configuration is a new object)."""
        cfg = self.config
        settled = self._settled
        if settled is None or settled[0] is not cfg:
            values = (
                cfg.max_range_m + cfg.gate_m,
                cfg.max_range_m,
                cfg.post_margin_m,
                cfg.min_incidence_cos,
                cfg.gate_m,
                cfg.gate_sigmas**2,
                cfg.ir_sigma_m,
                cfg.ir_sigma_rel,
            )
            settled = self._settled = (cfg, values)
        return settled[1]

    def predict(self, before: Pose, after: Pose) -> None:
        """Grow the uncertainty with the odometry increment between two poses."""
        cfg = self.config
        ds = math.hypot(after.x - before.x, after.y - before.y)
        dth = abs(math.remainder(after.theta - before.theta, math.tau))
        if ds == 0 and dth == 0:
            return
        # F = [[1,0,-ds sin],[0,1,ds cos],[0,0,1]]: heading error becomes lateral error
        a, b = -ds * math.sin(after.theta), ds * math.cos(after.theta)
        # F·P·Fᵀ + Q, unrolled into scalars (every cycle the robot moves: no temporary rows)
        (P00, P01, P02), (P10, P11, P12), (P20, P21, P22) = self.P
        f00, f01, f02 = P00 + a * P20, P01 + a * P21, P02 + a * P22  # F·P
        f10, f11, f12 = P10 + b * P20, P11 + b * P21, P12 + b * P22
        q_pos = (cfg.sigma_per_m * ds) ** 2
        q_th = (cfg.sigma_theta_per_rad * dth) ** 2 + (cfg.sigma_theta_per_m * ds) ** 2
        self.P = [
            [f00 + f02 * a + q_pos, f01 + f02 * b, f02],
            [f10 + f12 * a, f11 + f12 * b + q_pos, f12],
            [P20 + P22 * a, P21 + P22 * b, P22 + q_th],
        ]

    def correct(self, gmap: GridMap, pose: Pose, ranges_cm: tuple[float, ...]) -> Pose:
        """The pose corrected by every usable IR range (returns ``pose`` if none is).

        A range is dropped as early as it is known to change nothing (too
        far for a known wall, no known wall on its ray, too grazing, or an
        innovation beyond the gate), before the work the next test needs.
        """
        cfg = self.config
        if not cfg.enabled:
            return pose
        x, y, th = pose.x, pose.y, pose.theta
        used = rejected = 0
        reach, max_range, post_margin, min_cos, gate, gate2, ir_sigma, ir_rel = self._limits()
        cell_m, half_t = self.cell_m, self.half_t
        # The covariance in locals for the whole call, written back once after the loop.
        (P00, P01, P02), (P10, P11, P12), (P20, P21, P22) = self.P
        if cfg.gate_follows_doubt:
            # A filter that has widened its doubt (walls kept disagreeing) must be able to
            # take a range further off than the usual gate, or a pose more than that wrong
            # is never pulled back; never past max_doubt_m (walls 45 cm apart blur).
            spread = math.sqrt(max(0.0, P00 + P11))
            gate = max(gate, min(cfg.max_doubt_m, cfg.gate_sigmas * spread))
        cos, sin = math.cos, math.sin
        for (beta, radius, narrow), cone, z_cm in zip(
            self._sensor_geometry, self._cones, ranges_cm, strict=True
        ):
            z = z_cm / 100.0
            if z > reach or not (narrow or cone is not None):
                continue  # nothing near enough to be a known wall
            alpha = th + beta
            ca, sa = cos(alpha), sin(alpha)
            sx, sy = x + radius * ca, y + radius * sa
            if cone is not None:
                foot = _cone_foot(gmap, cell_m, half_t, sx, sy, alpha, cone, max_range, post_margin)
                if foot is None:
                    continue
                h, vertical, towards = foot
                # h = towards·(face − sensor), the sensor radius·(cos α, sin α) off the centre
                if vertical:
                    H0, H1, H2 = -towards, 0.0, towards * radius * sa
                else:
                    H0, H1, H2 = 0.0, -towards, -towards * radius * ca
            else:
                hit = _cast(gmap, cell_m, half_t, sx, sy, ca, sa, max_range, post_margin)
                if hit is None:
                    continue
                h, vertical = hit
                if vertical:
                    if abs(ca) < min_cos:
                        continue
                elif abs(sa) < min_cos:
                    continue
                if vertical:
                    H0, H1, H2 = -1.0 / ca, 0.0, (radius + h) * math.tan(alpha)
                else:
                    H0, H1, H2 = 0.0, -1.0 / sa, -(radius + h) / math.tan(alpha)
            innovation = z - h
            if abs(innovation) > gate:
                rejected += 1
                continue
            r = (ir_sigma + ir_rel * h) ** 2
            PH0 = P00 * H0 + P01 * H1 + P02 * H2
            PH1 = P10 * H0 + P11 * H1 + P12 * H2
            PH2 = P20 * H0 + P21 * H1 + P22 * H2
            S = H0 * PH0 + H1 * PH1 + H2 * PH2 + r
            if innovation * innovation > gate2 * S:
                rejected += 1
                continue
            K0, K1, K2 = PH0 / S, PH1 / S, PH2 / S
            x += K0 * innovation
            y += K1 * innovation
            th += K2 * innovation
            n00, n01, n02 = P00 - K0 * PH0, P01 - K0 * PH1, P02 - K0 * PH2
            n10, n11, n12 = P10 - K1 * PH0, P11 - K1 * PH1, P12 - K1 * PH2
            n20, n21, n22 = P20 - K2 * PH0, P21 - K2 * PH1, P22 - K2 * PH2
            # symmetric
            P00, P01, P02 = (n00 + n00) / 2, (n01 + n10) / 2, (n02 + n20) / 2
            P10, P11, P12 = (n10 + n01) / 2, (n11 + n11) / 2, (n12 + n21) / 2
            P20, P21, P22 = (n20 + n02) / 2, (n21 + n12) / 2, (n22 + n22) / 2
            used += 1
        if used:
            self.P = [[P00, P01, P02], [P10, P11, P12], [P20, P21, P22]]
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
