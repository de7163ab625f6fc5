"""Wall-based pose correction: how CorrectPosition knows the odometry is off.

Walls stand only on grid lines, so every IR range to a wall the map already
knows says where the robot is across that wall.  A small extended Kalman
filter over the pose error weighs those ranges against odometry drift: it
predicts each range by casting a ray through the *known* map (a ray that
crosses an unknown connection is not used), and corrects the pose by the
innovation.  Side walls seen while driving fix the lateral offset and, over
distance, the heading; front walls fix the position along the corridor.

The filter also estimates a fourth number, the odometry's heading *drift*
per metre driven, and the agent takes it out of the odometry as it goes
(``compensate``).  Two wheels whose sizes differ by a fraction ``ε`` turn a
robot that drives straight by ``ε / wheel_base`` radians a metre: 1.4 % on
the MR32's 16.5 cm base is almost 5° a metre.  That error is the same all run,
so walls seen in one corridor teach what the next will need; without it the
heading runs away wherever no wall is known yet (a corridor entered for the
first time, whose walls the surveyor is placing with that same heading), the
new walls land in the wrong place and the robot can lose itself.  Modelled as
a state, the drift learns only from what turns cannot explain: a turn grows
the heading's own doubt, so the correction after it goes to the heading, while
the same correction, metre after metre of straight driving, goes to the drift.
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

_INITIAL_POSE_VAR = (1e-4, 1e-4, 4e-4)  # 1 cm, 1 cm, 1.1°
# a post fix needs the ray along the grid, as on the diagonal's straight (sin 10°): in the
# eighth turns a ray meets walls aslant near their ends, and read as posts they misled
_ALONG_GRID = 0.17
_FLOOR_MARGIN_CM = 1.0  # a range this near the sensors' floor may be a clamped shorter one

Borders = tuple[int, int, int, int, float]
"""The outer walls' grid lines — vertical west and east, horizontal south and north (−1:
not known yet) — and how far inside its line an outer wall's face stands (metres)."""
_NO_BORDERS: Borders = (-1, -1, -1, -1, 0.0)


def _post_face(
    gmap: GridMap,
    cell_m: float,
    half_t: float,
    sx: float,
    sy: float,
    ca: float,
    sa: float,
    z: float,
    spread: float,
) -> tuple[float, float] | None:
    """The post a range ``z`` from the sensor at (sx, sy) along (ca, sa) reads, if one is there:
    (distance to its near face along the ray, the post's offset across the ray), or None.

    The post is the grid corner nearest the point read; it stands only where a wall the map
    knows meets that corner, and it must lie in the beam (``spread``: its half-width's
    tangent) as the pose has it.
    """
    kx = round((sx + ca * (z + half_t)) / cell_m)
    ky = round((sy + sa * (z + half_t)) / cell_m)
    dx, dy = kx * cell_m - sx, ky * cell_m - sy
    along = dx * ca + dy * sa
    across = dy * ca - dx * sa
    if along <= half_t or abs(across) > along * spread + half_t:
        return None
    horizontal, vertical = gmap.line_states
    walls = (
        0 <= ky <= gmap.height and 0 < kx <= gmap.width and horizontal[ky][kx - 1] is _O,
        0 <= ky <= gmap.height and 0 <= kx < gmap.width and horizontal[ky][kx] is _O,
        0 < ky <= gmap.height and 0 <= kx <= gmap.width and vertical[ky - 1][kx] is _O,
        0 <= ky < gmap.height and 0 <= kx <= gmap.width and vertical[ky][kx] is _O,
    )
    if not any(walls):
        return None
    return along - half_t, across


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
    borders: Borders = _NO_BORDERS,
) -> RayHit | None:
    """First known wall along the ray, or None (nothing known in range, or an unknown crossed).

    ``borders``: the grid lines known to be the arena's outer walls and how far their
    faces stand inside them (``Localiser.borders``); by default every wall is centred
    on its line, ``half_t`` thick each side."""
    hit = _cast(
        gmap,
        cell_m,
        half_t,
        x,
        y,
        math.cos(angle),
        math.sin(angle),
        max_range,
        post_margin,
        borders,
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
    borders: Borders,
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
    west, east, south, north, border_t = borders
    while True:
        if tx < ty:  # the next crossing is of a vertical line (x = const)
            if tx - half_t > max_range:
                return None
            state = vertical[cy][cx + next_x]
            if state is _U:
                return None
            if state is _O:
                line = cx + next_x
                inset = border_t if line in (west, east) else half_t
                face = line * cell_m - step_x * inset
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
                line = cy + next_y
                inset = border_t if line in (south, north) else half_t
                face = line * cell_m - step_y * inset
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
    borders: Borders,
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
        hit = _cast(gmap, cell_m, half_t, sx, sy, dx, dy, max_range, post_margin, borders)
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
        max_beam_deg: float,
        floor_cm: float = 0.0,
    ) -> None:
        """``max_beam_deg``: beams up to this half-width are corrected along their axis; a wider
        cone reads the nearest point inside it, so it corrects only where that is a wall's foot
        (``SurveyConfig.max_beam_deg``).  ``floor_cm``: the sensors' shortest range
        (``ir.min_range_cm``): on a diagonal a range within a centimetre of it is not used."""
        self.config = config
        self.sensors = sensors
        self.cell_m = geometry.cell_m
        self.half_t = geometry.wall_thickness_m / 2
        self.border_t = geometry.outer_wall_inset_m
        # Error state: x, y, heading, and the heading's drift per metre driven forward.
        self.P: Matrix = self._initial()
        self.drift = 0.0  # rad per metre driven forward, counter-clockwise positive
        self.used = 0
        self.rejected = 0
        self.reacquired = 0
        self._doubt = 0  # consecutive cycles with more usable ranges rejected than used
        self._sensor_geometry = tuple(
            (math.radians(s.angle_deg), s.radius_m, s.beam_half_angle_deg <= max_beam_deg)
            for s in sensors
        )
        # A wide cone's half-width, and how far inside it a wall's normal must lie.
        self._cones = tuple(
            (
                math.radians(s.beam_half_angle_deg),
                math.radians(s.beam_half_angle_deg - config.cone_margin_deg),
            )
            if config.wide_beams and s.beam_half_angle_deg > max_beam_deg
            else None
            for s in sensors
        )
        self._settled: tuple[LocaliserConfig, tuple[float, ...]] | None = None
        self._spreads = tuple(math.tan(math.radians(s.beam_half_angle_deg)) for s in sensors)
        self.post_fixes = 0  # ranges taken as posts passed on a diagonal
        self._posts = False  # the last correction read posts (on a diagonal)
        self._floor_cm = floor_cm

    def _initial(self) -> Matrix:
        """The covariance a run starts with: no drift at all unless it is to be learnt."""
        cfg = self.config
        prior = cfg.drift_prior_rad_per_m**2 if cfg.learn_drift else 0.0
        vx, vy, vth = _INITIAL_POSE_VAR
        return [
            [vx, 0.0, 0.0, 0.0],
            [0.0, vy, 0.0, 0.0],
            [0.0, 0.0, vth, 0.0],
            [0.0, 0.0, 0.0, prior],
        ]

    def compensate(self, before: Pose, after: Pose) -> Pose:
        """``after`` with the heading the learnt drift adds over the step from ``before``."""
        drift = self.drift
        if drift == 0.0:
            return after
        theta = after.theta
        forward = (after.x - before.x) * math.cos(theta) + (after.y - before.y) * math.sin(theta)
        turn = drift * forward
        if turn == 0.0:
            return after
        return Pose(after.x, after.y, math.remainder(theta + turn, math.tau))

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

    def borders(self, gmap: GridMap) -> Borders:
        """The outer walls' lines as far as the map knows them, for faces off the inner walls'.

        A CiberRato lab's border is the lab's edge itself, not a wall centred on the
        line: taken for one, every range to it read 2.25 cm long, and a robot whose
        start cell touches the border stopped that far off its start point.  In the
        start frame an axis's outer lines are known once visits pin the arena's
        extent along it (``GridMap.possible``).
        """
        border_t = self.border_t
        if border_t is None:
            return _NO_BORDERS
        (x0, y0), (x1, y1) = gmap.possible
        extent = gmap.extent
        if extent is None:
            return (0, gmap.width, 0, gmap.height, border_t)
        width, height = extent
        west, east = (x0, x1 + 1) if x1 - x0 + 1 == width else (-1, -1)
        south, north = (y0, y1 + 1) if y1 - y0 + 1 == height else (-1, -1)
        return (west, east, south, north, border_t)

    def predict(self, before: Pose, after: Pose) -> None:
        """Grow the uncertainty with the odometry increment between two poses."""
        cfg = self.config
        dx, dy = after.x - before.x, after.y - before.y
        ds = math.hypot(dx, dy)
        dth = abs(math.remainder(after.theta - before.theta, math.tau))
        if ds == 0 and dth == 0:
            return
        cos, sin = math.cos(after.theta), math.sin(after.theta)
        # F = I but for: heading error becomes lateral error (a, b), and the drift's error
        # becomes heading error with every metre driven forward (c, signed: backing up
        # turns the other way round)
        a, b, c = -ds * sin, ds * cos, dx * cos + dy * sin
        # F·P·Fᵀ + Q, unrolled into scalars (every cycle the robot moves: no temporary rows).
        # With no drift to learn its row and column stay 0, and this is the 3-state filter.
        (P00, P01, P02, P03), (P10, P11, P12, P13), (P20, P21, P22, P23), (P30, P31, P32, P33) = (
            self.P
        )
        f00, f01, f02, f03 = P00 + a * P20, P01 + a * P21, P02 + a * P22, P03 + a * P23  # F·P
        f10, f11, f12, f13 = P10 + b * P20, P11 + b * P21, P12 + b * P22, P13 + b * P23
        f20, f21, f22, f23 = P20 + c * P30, P21 + c * P31, P22 + c * P32, P23 + c * P33
        q_pos = (cfg.sigma_per_m * ds) ** 2
        q_th = (cfg.sigma_theta_per_rad * dth) ** 2 + (cfg.sigma_theta_per_m * ds) ** 2
        q_drift = cfg.drift_walk_per_m**2 * ds if P33 else 0.0
        self.P = [
            [f00 + f02 * a + q_pos, f01 + f02 * b, f02 + f03 * c, f03],
            [f10 + f12 * a, f11 + f12 * b + q_pos, f12 + f13 * c, f13],
            [f20 + f22 * a, f21 + f22 * b, f22 + f23 * c + q_th, f23],
            [P30 + P32 * a, P31 + P32 * b, P32 + P33 * c, P33 + q_drift],
        ]

    def correct(
        self, gmap: GridMap, pose: Pose, ranges_cm: tuple[float, ...], *, posts: bool = False
    ) -> Pose:
        """The pose corrected by every usable IR range (returns ``pose`` if none is).

        A range is dropped as early as it is known to change nothing (too
        far for a known wall, no known wall on its ray, too grazing, or an
        innovation beyond the gate), before the work the next test needs.
        ``posts``: the robot is on a diagonal, where the side sensors look along
        the grid and pass a post every 32 cm, with no wall near: a short side
        range there is the post's (``diagonal_posts_m``), and fixes the pose
        along the ray (walls alone left it 3 cm off after an eighth turn).
        """
        cfg = self.config
        if not cfg.enabled:
            return pose
        x, y, th = pose.x, pose.y, pose.theta
        used = rejected = 0
        reach, max_range, post_margin, min_cos, gate, gate2, ir_sigma, ir_rel = self._limits()
        cell_m, half_t = self.cell_m, self.half_t
        borders = self.borders(gmap)
        post_reach = cfg.diagonal_posts_m if posts else 0.0
        # On a diagonal the side sensors pass posts and wall ends closer than anywhere else:
        # a range clamped at the floor reads the robot farther off than it is, and taken as
        # a fix it steered the robot on towards the post (0.2 cm from it).
        floor_cm = self._floor_cm + _FLOOR_MARGIN_CM if posts else -1.0
        if post_reach and not self._posts:
            # Onto a diagonal: the eighth turn's heading error is more than the filter holds
            # (1.5° against its 0.8°), and no wall is near to show it; the posts passed are
            # what can, if the filter is ready to hear them.
            self.P[2][2] += math.radians(cfg.diagonal_heading_deg) ** 2
        self._posts = bool(post_reach)
        # The covariance in locals for the whole call, written back once after the loop.
        (P00, P01, P02, P03), (P10, P11, P12, P13), (P20, P21, P22, P23), (P30, P31, P32, P33) = (
            self.P
        )
        drift = self.drift
        if cfg.gate_follows_doubt:
            # A filter that has widened its doubt (walls kept disagreeing) must be able to
            # take a range further off than the usual gate, or a pose more than that wrong
            # is never pulled back; never past max_doubt_m (walls 45 cm apart blur).
            spread = math.sqrt(max(0.0, P00 + P11))
            gate = max(gate, min(cfg.max_doubt_m, cfg.gate_sigmas * spread))
        cos, sin = math.cos, math.sin
        fixes = 0
        for (beta, radius, narrow), cone, beam_tan, z_cm in zip(
            self._sensor_geometry, self._cones, self._spreads, ranges_cm, strict=True
        ):
            z = z_cm / 100.0
            if z > reach or not (narrow or cone is not None) or z_cm < floor_cm:
                continue  # nothing near enough to be a known wall (or nearer than it reads)
            alpha = th + beta
            ca, sa = cos(alpha), sin(alpha)
            sx, sy = x + radius * ca, y + radius * sa
            post = None
            if z <= post_reach and beta != 0.0 and narrow and min(abs(ca), abs(sa)) < _ALONG_GRID:
                post = _post_face(gmap, cell_m, half_t, sx, sy, ca, sa, z, beam_tan)
            if post is not None:
                # h = (post − sensor)·ray − half_t: moving the robot moves the sensor with it
                h, across = post
                H0, H1, H2 = -ca, -sa, across
            elif cone is not None:
                foot = _cone_foot(
                    gmap, cell_m, half_t, sx, sy, alpha, cone, max_range, post_margin, borders
                )
                if foot is None:
                    continue
                h, vertical, towards = foot
                # h = towards·(face − sensor), the sensor radius·(cos α, sin α) off the centre
                if vertical:
                    H0, H1, H2 = -towards, 0.0, towards * radius * sa
                else:
                    H0, H1, H2 = 0.0, -towards, -towards * radius * ca
            else:
                hit = _cast(gmap, cell_m, half_t, sx, sy, ca, sa, max_range, post_margin, borders)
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
            PH3 = P30 * H0 + P31 * H1 + P32 * H2  # a range does not see the drift: H3 = 0
            S = H0 * PH0 + H1 * PH1 + H2 * PH2 + r
            if innovation * innovation > gate2 * S:
                rejected += 1
                continue
            K0, K1, K2, K3 = PH0 / S, PH1 / S, PH2 / S, PH3 / S
            x += K0 * innovation
            y += K1 * innovation
            th += K2 * innovation
            drift += K3 * innovation
            n00, n01, n02, n03 = P00 - K0 * PH0, P01 - K0 * PH1, P02 - K0 * PH2, P03 - K0 * PH3
            n10, n11, n12, n13 = P10 - K1 * PH0, P11 - K1 * PH1, P12 - K1 * PH2, P13 - K1 * PH3
            n20, n21, n22, n23 = P20 - K2 * PH0, P21 - K2 * PH1, P22 - K2 * PH2, P23 - K2 * PH3
            n30, n31, n32, n33 = P30 - K3 * PH0, P31 - K3 * PH1, P32 - K3 * PH2, P33 - K3 * PH3
            # symmetric
            P00, P01, P02 = (n00 + n00) / 2, (n01 + n10) / 2, (n02 + n20) / 2
            P10, P11, P12 = (n10 + n01) / 2, (n11 + n11) / 2, (n12 + n21) / 2
            P20, P21, P22 = (n20 + n02) / 2, (n21 + n12) / 2, (n22 + n22) / 2
            P03, P13, P23 = (n03 + n30) / 2, (n13 + n31) / 2, (n23 + n32) / 2
            P30, P31, P32, P33 = P03, P13, P23, n33
            used += 1
            fixes += post is not None
        if used:
            self.P = [
                [P00, P01, P02, P03],
                [P10, P11, P12, P13],
                [P20, P21, P22, P23],
                [P30, P31, P32, P33],
            ]
            limit = cfg.drift_max_rad_per_m
            self.drift = max(-limit, min(limit, drift))
        self.used += used
        self.rejected += rejected
        self.post_fixes += fixes
        # More ranges rejected than used counts, not only all of them: 5 cm off sideways,
        # both side cones read past the gate while the front one, along the error, still
        # agreed; the pose stayed wrong for good and a stalled CiberRato run scraped along
        # a wall.  One against one is no majority: counted, it made the MR32 doubt itself
        # over a single misread post and lose itself (8x8-tree-a, seed 6, high noise).
        self._doubt = self._doubt + 1 if rejected > used else 0
        if self._doubt >= cfg.reacquire_after:
            # The walls keep disagreeing with a confident filter: it is the
            # filter that is wrong (an unmodelled slip, a bump).  Widen it so
            # the next ranges can pull the pose back.
            if self.P[0][0] + self.P[1][1] < 2 * cfg.max_doubt_m**2:  # never past doubt itself
                self._inflate(cfg.reacquire_inflation)
                self.reacquired += 1
            self._doubt = 0
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
            self.P = self._initial()  # numerical trouble: forget, keep odometry
            self.drift = 0.0
            return pose
        if (x, y, th) == (pose.x, pose.y, pose.theta):
            return pose
        return Pose(x, y, math.remainder(th, math.tau))

    def doubt(self) -> None:
        """Forget most of the confidence: the next wall ranges weigh far more than odometry."""
        cfg = self.config
        self._inflate(cfg.reacquire_inflation)
        limit = cfg.max_doubt_m**2
        for i in (0, 1):
            self.P[i][i] = max(self.P[i][i], min(limit, 4 * self.P[i][i]))
        self.reacquired += 1

    def _inflate(self, factor: float) -> None:
        """Doubt the pose ``factor`` times more (variances), not the drift: D·P·D, with
        D = diag(√factor, √factor, √factor, 1), which keeps P a covariance."""
        root = math.sqrt(factor)
        *pose, drift = self.P
        self.P = [[v * factor for v in row[:3]] + [row[3] * root] for row in pose]
        self.P.append([v * root for v in drift[:3]] + [drift[3]])

    @property
    def sigma(self) -> tuple[float, float, float]:
        return tuple(math.sqrt(max(0.0, self.P[i][i])) for i in range(3))  # type: ignore[return-value]
