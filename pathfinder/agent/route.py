"""Routes: the cells a behaviour drives through, and the driver that drives them in one go.

Every behaviour that drives through cells (the explorer on its own way on,
FollowPath on a path another behaviour set, GiveWay backing off) builds its
driver here, from the cells (``RouteDriver.through``), and asks the same rule
whether the way ahead is still open (``first_blocked``).  The motion laws the
driver uses (straight-line tracking, turning on the spot, braking) are
``motion.py``'s.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from pathfinder.agent.config import MotionConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.motion import STOP, Motion, WheelTargets, rotate_in_place, straight_line
from pathfinder.agent.planner import turning_cells
from pathfinder.types import Cell, Heading, Pose, wrap_angle


def first_blocked(gmap: GridMap, here: Cell, ahead: Sequence[Cell]) -> tuple[Cell, Cell] | None:
    """The first step of the way ``ahead`` (from ``here``, next first) the map shows shut.

    A look on the way may shut a side the route was planned through; the
    route is then dropped and whoever set it plans again.  A gap in the way
    (the robot pushed off it into a neighbouring cell) ends the check: the
    driver steers back onto the line.
    """
    prev = here
    for cell in ahead:
        if cell == prev:
            continue
        try:
            side = Heading.between(prev, cell)
        except ValueError:
            return None
        if not gmap.passable(prev, side):
            return prev, cell
        prev = cell
    return None


@dataclass(frozen=True, slots=True)
class _Straight:
    start: tuple[float, float]
    end: tuple[float, float]
    last: bool  # the route ends here (stop); otherwise an arc follows


@dataclass(frozen=True, slots=True)
class _Arc:
    centre: tuple[float, float]  # the corner cell's inner corner
    radius: float
    sign: int  # +1 turning left (counter-clockwise), -1 right
    entry_angle: float  # bearing of the entry point from the centre
    sweep: float = math.pi / 2  # how far it turns: a corner's quarter, a diagonal's eighth


class RouteDriver:
    """Drive a route of cell centres in one go: straights joined by quarter-circle arcs.

    A corner is taken on the arc of radius half a cell that runs from the middle
    of the corner cell's entry edge to the middle of its exit edge.  Its centre
    is the cell's inner corner, so the body keeps the same clearance from the
    inner post and the outer walls all the way round, and it leaves the arc on
    the grid line of the next straight, where the wall looks and the localiser
    expect it.  Straights are tracked like a leg (heading PD plus cross-track
    correction) and brake only to the arc speed; arcs are tracked on their
    radius with the curvature fed forward.  Compared with braking to a stop,
    turning on the spot and starting again, a corner costs about a second less.
    The route must not reverse (a U-turn is a stop and a turn on the spot: the
    caller splits routes there).  From rest it first squares up to the first
    straight, like a leg.
    """

    def __init__(
        self,
        points: list[tuple[float, float]],
        radius: float,
        *,
        start: Pose | None = None,
        rejoin_m: float = 0.05,
        diagonals: bool = False,
        eighth_radius: float | None = None,
        diagonal_corners: int = 3,
        wide_radius: float | None = None,
    ) -> None:
        points = [p for i, p in enumerate(points) if i == 0 or math.dist(p, points[i - 1]) > 1e-6]
        if len(points) < 2:
            raise ValueError("a route needs two distinct points")
        self.points = points
        self.radius = radius
        self.radii: dict[int, float] = {}  # point index → a corner tighter than ``radius``
        self.diagonals = diagonals  # staircases on the diagonal (known routes)
        self.eighth_radius = eighth_radius or 2 * radius  # the turns onto and off a diagonal
        self.diagonal_corners = diagonal_corners  # the fewest corners driven on one
        # A corner with a long enough straight either side (known routes) is taken on an arc
        # up to this wide: faster, with the outer wheel at the half-cell arc's speed.
        self.wide_radius = max(radius, wide_radius or radius)
        self._along_first = 0.0  # how far along the first straight the robot set off
        self.staircases: list[tuple[int, int]] = []  # first and last corner of each, as built
        self._on_diagonal: set[int] = set()  # piece indices onto, along and off a diagonal
        self.pieces: list[_Straight | _Arc] = []
        self.index = 0
        self.turning = True  # from rest: square up to the first straight
        self.arrived = False
        # Set off from well away from the first straight's line (pushed there by a reflex,
        # or stopped short of a centre): first drive to its start, stop, then square up.
        # (The piece stays first in ``pieces`` once done, so indices never shift.)
        self.rejoin: _Straight | None = None
        self._ramps: dict[float, float] = {}  # _ramp_m's answers by radius
        self._ramp_key: tuple[Motion, float] | None = None  # …for these settings
        if start is not None and len(points) > 2 and _late_for_arc(start, points, radius):
            # Setting off (from rest: after a reflex, say) at the first corner's arc, the wheels
            # cannot come up to the arc's speed, and an arc driven from rest only turns the
            # robot on the spot, round past the exit.  Start from the corner cell instead.
            self.points = points = points[1:]
        if start is not None and _off_line(start, points[0], points[1], radius / 2) > rejoin_m:
            self.rejoin = _Straight((start.x, start.y), points[0], True)
        if start is not None and self.rejoin is None:
            ux, uy = _unit(points[0], points[1])
            along = (start.x - points[0][0]) * ux + (start.y - points[0][1]) * uy
            self._along_first = max(0.0, along)
        self._build()

    @classmethod
    def through(
        cls,
        cells: Sequence[Cell],
        centre: Callable[[Cell], tuple[float, float]],
        radius: float,
        *,
        start: Pose | None = None,
        rejoin_m: float = 0.05,
        diagonals: bool = False,
        eighth_radius: float | None = None,
        diagonal_corners: int = 3,
        wide_radius: float | None = None,
    ) -> RouteDriver:
        """The driver for a way of cells: through their centres, a corner at each turn.

        The way is driven up to its first U-turn, if it has one: a U-turn is a
        stop and a turn on the spot, so the caller drives the rest afresh.
        """
        return cls(
            [centre(c) for c in turning_cells(list(cells))],
            radius,
            start=start,
            rejoin_m=rejoin_m,
            diagonals=diagonals,
            eighth_radius=eighth_radius,
            diagonal_corners=diagonal_corners,
            wide_radius=wide_radius,
        )

    def _build(self) -> None:
        if self.rejoin is not None:
            self.pieces.append(self.rejoin)
        pts = self.points
        units = [_unit(a, b) for a, b in itertools.pairwise(pts)]
        turns = [0] + [_turn(units[i - 1], units[i]) for i in range(1, len(pts) - 1)]
        stairs = dict(self._staircases(turns)) if self.diagonals else {}
        self.staircases = sorted(stairs.items())
        self._on_diagonal = set()
        start = pts[0]
        used: dict[int, float] = {}  # corner index → the radius its arc was given
        ends = set(stairs.values())
        i = 1
        while i < len(pts) - 1:
            (ux, uy), (vx, vy) = units[i - 1], units[i]
            last = stairs.get(i)
            if last is not None:
                start = self._diagonal(start, i, last, units, turns)
                i = last + 1
                continue
            r = self.radii.get(i) or self._wide(i, used, stairs, ends)
            used[i] = r
            cx, cy = pts[i]
            entry = (cx - ux * r, cy - uy * r)
            centre = (entry[0] + vx * r, entry[1] + vy * r)
            if math.dist(start, entry) > 1e-6:  # two corners a cell apart: arc into arc
                self.pieces.append(_Straight(start, entry, False))
            bearing = math.atan2(entry[1] - centre[1], entry[0] - centre[0])
            self.pieces.append(_Arc(centre, r, turns[i], bearing))
            start = (cx + vx * r, cy + vy * r)
            i += 1
        self.pieces.append(_Straight(start, pts[-1], True))

    def _wide(
        self, i: int, used: dict[int, float], stairs: dict[int, int], ends: set[int]
    ) -> float:
        """Corner ``i``'s arc: as wide as ``wide_radius`` while the straights either side hold it.

        Before it, the previous corner's arc (or, at the route's start, half a cell to
        come up to speed) must still fit; after it, half a cell (the next corner's arc,
        or the room to stop at the route's end).  A wider arc runs faster for the same
        outer wheel speed and turns on a longer, straighter path, and it still leaves on
        the next straight's grid line; it passes the inner post closer (``√2·(r − half
        a cell)`` nearer), which is why it is capped.  Next to a diagonal: half a cell.
        """
        half, wide = self.radius, self.wide_radius
        if wide <= half or (i - 1) in ends or (i + 1) in stairs:
            return half
        pts = self.points
        before = math.dist(pts[i - 1], pts[i]) - used.get(i - 1, half)
        if i == 1:
            before -= self._along_first
        after = math.dist(pts[i], pts[i + 1]) - half
        r = min(wide, before, after)
        return r if r > half + 1e-6 else half

    def _staircases(self, turns: list[int]) -> list[tuple[int, int]]:
        """The runs of corners one cell apart that turn left and right in turn (first, last).

        Such a run's corner cells are crossed from edge middle to edge middle on one
        straight line, 45° to the grid: the diagonal.  It needs ``diagonal_corners``
        corners or more (the eighth turns onto and off it cost about what two half-cell
        arcs do; each corner more saves about 0.3 s), and a straight on either side of
        it of two cells or more for the eighth turns onto and off it: a corner one cell
        before or after it (turning the same way) leaves no room, nor does the route's
        start or end a cell away, and the run is then taken on quarter arcs.
        Corners tighter than half a cell (decided late) are never part of one.
        """
        pts, cell = self.points, 2 * self.radius
        runs: list[tuple[int, int]] = []
        i = 1
        while i < len(pts) - 1:
            j = i
            while (
                j + 1 < len(pts) - 1
                and turns[j + 1] == -turns[j]
                and abs(math.dist(pts[j], pts[j + 1]) - cell) < 1e-6
                and j + 1 not in self.radii
            ):
                j += 1
            first, last = i, j
            # a corner a cell before the run's first (or after its last) turns the same way
            # and leaves no straight for the eighth turn; a start or an end a cell away
            # leaves 4 cm (set off from rest into the turn, or stop from its speed): no
            # diagonal there
            before = math.dist(pts[first - 1], pts[first]) > 1.5 * cell
            after = math.dist(pts[last], pts[last + 1]) > 1.5 * cell
            long = last - first + 1 >= self.diagonal_corners
            if long and before and after and first not in self.radii:
                runs.append((first, last))
            i = j + 1
        return runs

    def _diagonal(
        self,
        start: tuple[float, float],
        first: int,
        last: int,
        units: list[tuple[float, float]],
        turns: list[int],
    ) -> tuple[float, float]:
        """The pieces of one staircase: onto the diagonal, along it, off it; where they end.

        The diagonal runs from the middle of the first corner cell's entry edge to the
        middle of the last one's exit edge, through every corner cell's edge middles in
        between (the half-cell arcs' ends), and the eighth turns onto and off it are arcs
        round those two points (``eighth_radius``: a cell, so that the wheels' swing in and
        out, at the slew limit, is a small part of the turn; on half a cell it was all of
        it, the robot came out 10° short and drifted 4 cm off the diagonal into a post).
        """
        pts, r = self.points, self.radius
        ux, uy = units[first - 1]
        a = (pts[first][0] - ux * r, pts[first][1] - uy * r)
        vx, vy = units[last]
        b = (pts[last][0] + vx * r, pts[last][1] + vy * r)
        d = _unit(a, b)
        cut = self.eighth_radius * math.tan(math.pi / 8)  # where an eighth meets its lines
        entry = self._eighth(start, a, (ux, uy), d, turns[first], cut)
        onto = len(self.pieces) - 1
        off = (b[0] - d[0] * cut, b[1] - d[1] * cut)
        self.pieces.append(_Straight(entry, off, False))
        self._eighth(None, b, d, (vx, vy), turns[last], cut)
        self._on_diagonal.update(range(onto, len(self.pieces)))
        return (b[0] + vx * cut, b[1] + vy * cut)

    def _eighth(
        self,
        start: tuple[float, float] | None,
        vertex: tuple[float, float],
        a: tuple[float, float],
        b: tuple[float, float],
        sign: int,
        cut: float,
    ) -> tuple[float, float]:
        """An eighth turn from direction ``a`` to ``b`` round ``vertex`` (after a straight
        from ``start``, if given); where it ends."""
        r = self.eighth_radius
        entry = (vertex[0] - a[0] * cut, vertex[1] - a[1] * cut)
        if start is not None and math.dist(start, entry) > 1e-6:
            self.pieces.append(_Straight(start, entry, False))
        centre = (entry[0] - sign * a[1] * r, entry[1] + sign * a[0] * r)
        bearing = math.atan2(entry[1] - centre[1], entry[0] - centre[0])
        self.pieces.append(_Arc(centre, r, sign, bearing, math.pi / 4))
        return (vertex[0] + b[0] * cut, vertex[1] + b[1] * cut)

    @property
    def on_diagonal(self) -> bool:
        """Whether the robot is turning onto, driving along or turning off a diagonal."""
        return not self.arrived and self.index in self._on_diagonal

    @property
    def goal(self) -> tuple[float, float]:
        return self.points[-1]

    def _left_on_last(self, pose: Pose) -> float | None:
        """How far the route's end is ahead along its last straight, if the robot is on it."""
        if not isinstance(self.pieces[self.index], _Straight) or self.index != len(self.pieces) - 1:
            return None
        ux, uy = _unit(self.points[-2], self.points[-1])
        return (self.points[-1][0] - pose.x) * ux + (self.points[-1][1] - pose.y) * uy

    def corner_radius(
        self,
        pose: Pose,
        motion: Motion,
        wheel_base_m: float,
        speed_mps: float,
        omega: float = 0.0,
        turn: int = 1,
    ) -> float | None:
        """The widest arc a corner at the route's end can still be taken on from here, if any.

        Half a cell (``radius``) needs the robot that radius, half the wheels' swing and
        2 cm before the end.  A corner decided later (the cell's sides seen only once
        the robot was in it, or just after an arc) is taken on a tighter arc down to
        ``motion.tight_corner_m``, slower by √(r / radius) (the same sideways pull),
        when the room left also holds the extra braking to that speed and the wheels'
        swing from the turn the robot is still in (``omega``, counter-clockwise: just
        out of an arc the other way, an S-bend) to the arc's (``turn`` +1 left, −1
        right).  Stopping, turning on the spot and setting off again costs about a
        second more.
        """
        left = self._left_on_last(pose)
        if left is None:
            return None
        half = wheel_base_m / 2
        need = self.radius + self._ramp_m(motion, half, self.radius) / 2 + _CORNER_MARGIN_M
        if left >= need:
            return self.radius
        cfg = motion.config
        tightest = min(cfg.tight_corner_m, self.radius)
        if tightest >= self.radius:
            return None
        # Braking beyond what the half-cell arc needs, at the full slew limit, from the
        # speed the robot has now (wheel command units): the half-cell arc has always
        # been entered with what braking to its speed leaves over.
        full = motion.linear_brake**2 / cfg.brake_share  # units² per metre of braking
        now = speed_mps / motion.mps_per_unit
        usual = max(0.0, now * now - motion.corner_speed**2) / full
        steps = _TIGHT_STEPS
        for k in range(1, steps + 1):
            r = self.radius - (self.radius - tightest) * k / steps
            v = motion.corner_speed * self._share(r)
            extra = max(0.0, max(0.0, now * now - v * v) / full - usual)
            swing = abs(turn * v / r - omega / motion.mps_per_unit) * half  # units, per wheel
            ramp = swing / cfg.slew_step * motion.cycle_s * max(now, v) * motion.mps_per_unit
            if left >= r + ramp / 2 + _CORNER_MARGIN_M + extra:
                return r
        return None

    def end_short(self, metres: float) -> None:
        """End the route ``metres`` before its last point, along its last straight.

        For a dead end: what there is to see in it (its floor) is seen from there.
        """
        (ax, ay), (bx, by) = self.points[-2], self.points[-1]
        length = math.hypot(bx - ax, by - ay)
        if metres <= 0 or length <= metres:
            return
        ux, uy = (bx - ax) / length, (by - ay) / length
        self.points[-1] = (bx - ux * metres, by - uy * metres)
        self.pieces = []
        self._build()

    def before_end(self, pose: Pose) -> bool:
        """Whether the robot is on the route's last straight and not yet past its end."""
        left = self._left_on_last(pose)
        return left is not None and left > 0

    def append(self, point: tuple[float, float], radius: float | None = None) -> None:
        """Drive on to ``point``: a longer last straight if it lies ahead on it, else a corner.

        The corner is on the half-cell arc unless ``radius`` (from ``corner_radius``)
        says a tighter one.
        """
        ux, uy = _unit(self.points[-2], self.points[-1])
        vx, vy = _unit(self.points[-1], point)
        if abs(ux * vy - uy * vx) < 1e-9 and ux * vx + uy * vy > 0:
            self.points[-1] = point
        else:
            if radius is not None and radius < self.radius:
                self.radii[len(self.points) - 1] = radius
            self.points.append(point)
        self.pieces = []
        self._build()
        self.arrived = False

    def step(
        self,
        pose: Pose,
        motion: Motion,
        *,
        wheel_base_m: float,
        omega: float = 0.0,
        speed_mps: float = 0.0,
    ) -> WheelTargets:
        if self.arrived:
            return STOP
        for _ in range(len(self.pieces)):  # a finished piece hands over within the cycle
            piece = self.pieces[self.index]
            if isinstance(piece, _Arc):
                targets = self._arc(piece, pose, motion, wheel_base_m / 2, omega)
            else:
                targets = self._straight(piece, pose, motion, wheel_base_m / 2, omega, speed_mps)
            if targets is not None:
                return targets
            if piece is self.rejoin:  # at the route's start now: square up to it
                self.turning = True
            self.index += 1
            if self.index >= len(self.pieces):
                self.arrived = True
                return STOP
        return STOP  # pragma: no cover - every piece either drives or hands over

    def _arc_speed(self, motion: Motion, half_base: float, radius: float) -> float:
        """Round an arc: the half-cell arc's sideways pull, and on a wider one (onto a
        diagonal) no more on the outer wheel than the half-cell arc asks of it."""
        share = self._share(radius)
        if radius > self.radius:
            share = min(share, (1 + half_base / self.radius) / (1 + half_base / radius))
        return motion.corner_speed * share

    def _share(self, radius: float) -> float:
        """An arc's share of corner_speed: the half-cell arc's sideways pull on a tighter one."""
        return math.sqrt(radius / self.radius)

    def _ramp_m(self, motion: Motion, half_base: float, radius: float) -> float:
        """How far the robot rolls while the slew limiter swings its wheels into an arc."""
        key = self._ramp_key
        if key is None or key[0] is not motion or key[1] != half_base:
            self._ramps = {}  # asked every cycle of the same (frozen) motion settings
            self._ramp_key = (motion, half_base)
        known = self._ramps.get(radius)
        if known is not None:
            return known
        cfg = motion.config
        speed = self._arc_speed(motion, half_base, radius)
        change = speed * half_base / radius
        ramp = change / cfg.slew_step * motion.cycle_s * speed * motion.mps_per_unit
        self._ramps[radius] = ramp
        return ramp

    def _reverses(self, arc: _Arc) -> bool:
        """Whether the piece after ``arc`` is an arc turning the other way (an S-bend)."""
        i = self.index + 1
        nxt = self.pieces[i] if i < len(self.pieces) else None
        return isinstance(nxt, _Arc) and nxt.sign != arc.sign

    def _straight(
        self,
        piece: _Straight,
        pose: Pose,
        motion: Motion,
        half_base: float,
        omega: float,
        speed_mps: float,
    ) -> WheelTargets | None:
        cfg = motion.config
        last = piece.last
        if self.turning:
            if last and math.dist((pose.x, pose.y), piece.end) <= cfg.arrive_m:
                return None
            seg = math.atan2(piece.end[1] - piece.start[1], piece.end[0] - piece.start[0])
            if speed_mps > cfg.turn_below_mps:
                # Still rolling, and maybe still turning (handed over by a reflex in the
                # middle of an arc): the turn goes on while the slew limiter swings the
                # wheels level and the motors lag behind, about half the swing's time plus
                # the lag.  Judged by the heading now, the robot set off 6° off its line
                # and swung to 30° off at full speed, into the wall ahead.
                swing_s = abs(omega) * half_base / motion.mps_per_unit / cfg.slew_step
                coast = omega * (swing_s * motion.cycle_s / 2 + cfg.turn_lead_s)
                if abs(wrap_angle(seg - pose.theta - coast)) > cfg.rotate_first_rad:
                    return STOP  # a turn now would swerve
            else:  # at rest: square up fully, so the looks on the way see the grid squarely
                aim = seg if cfg.square_up else _towards_line(piece, pose, cfg)
                targets, done = rotate_in_place(pose.theta, aim, motion, omega)
                if not done:
                    return targets
            self.turning = False
        if last:
            targets, done = straight_line(
                pose, piece.start, piece.end, motion, moving=True, omega=omega, speed_mps=speed_mps
            )
            return None if done else targets
        # run on into the arc: brake only to its speed, and hand over early by half
        # the distance the wheels need to swing round
        arc = self.pieces[self.index + 1]
        assert isinstance(arc, _Arc)
        ex, ey = piece.end
        ux, uy = _unit(piece.start, piece.end)
        left = (ex - pose.x) * ux + (ey - pose.y) * uy
        if left <= self._ramp_m(motion, half_base, arc.radius) / 2 + speed_mps * cfg.arc_lead_s:
            return None
        cross = -(ex - pose.x) * uy + (ey - pose.y) * ux
        correction = math.atan(cfg.cross_track_gain * cross)
        correction = max(-cfg.max_correction_rad, min(cfg.max_correction_rad, correction))
        error = wrap_angle(math.atan2(uy, ux) + correction - pose.theta)
        lead = speed_mps * cfg.brake_lead_s
        arc_speed = self._arc_speed(motion, half_base, arc.radius)
        speed = min(cfg.cruise, motion.stopping_speed(left - lead, arc_speed))
        speed = max(speed, cfg.min_drive) * max(0.0, math.cos(error))
        steer = cfg.heading_gain * error - cfg.heading_damping * omega
        return WheelTargets(speed - steer, speed + steer).clamped()

    def _arc(
        self, arc: _Arc, pose: Pose, motion: Motion, half_base: float, omega: float
    ) -> WheelTargets | None:
        cfg = motion.config
        ox, oy = arc.centre
        rho = math.hypot(pose.x - ox, pose.y - oy)
        bearing = math.atan2(pose.y - oy, pose.x - ox)
        swept = arc.sign * wrap_angle(bearing - arc.entry_angle)
        # hand over early by half the wheels' swing into what follows: an arc the other
        # way round swings them twice as far as a straight does
        swing = 2.0 if self._reverses(arc) else 1.0
        exit_early = swing * self._ramp_m(motion, half_base, arc.radius) / 2 / arc.radius
        if swept >= arc.sweep - exit_early:
            return None
        # ...or once the heading is as near the exit's as the turn still runs on: while the
        # wheels swing out of the arc's turn (``exit_swing_share`` of that swing: the
        # straight after it speeds up meanwhile) and the motors lag behind them.  Into an
        # arc the other way it is the same: there the turn rate passes zero after that
        # swing.  Waiting for the bearing alone swung the robot 14° past the next line
        # (20° when wide of the arc, where the bearing lags the heading), out to a wall.
        v = self._arc_speed(motion, half_base, arc.radius)
        change = v * half_base / arc.radius  # each wheel's command off v round the arc
        exit_heading = arc.entry_angle + arc.sign * (math.pi / 2 + arc.sweep)
        heading_left = arc.sign * wrap_angle(exit_heading - pose.theta)
        swing_s = change * (motion.cycle_s / cfg.slew_step)
        if heading_left <= abs(omega) * (cfg.exit_swing_share * swing_s + cfg.brake_lead_s):
            return None
        tangent = bearing + arc.sign * math.pi / 2
        outside = rho - arc.radius  # positive: wide of the arc, steer in towards its centre
        correction = math.atan(cfg.cross_track_gain * outside)
        correction = max(-cfg.max_correction_rad, min(cfg.max_correction_rad, correction))
        error = wrap_angle(tangent + arc.sign * correction - pose.theta)
        feed = arc.sign * change
        expected_omega = arc.sign * v * motion.mps_per_unit / arc.radius
        steer = cfg.heading_gain * error - cfg.heading_damping * (omega - expected_omega)
        return WheelTargets(v - feed - steer, v + feed + steer).clamped()


_CORNER_MARGIN_M = 0.02  # a corner is decided at least this far before its arc's hand-over
_TIGHT_STEPS = 5  # arcs tried between half a cell and motion.tight_corner_m


def _turn(u: tuple[float, float], v: tuple[float, float]) -> int:
    """+1 for a quarter turn left from direction ``u`` to ``v``, −1 for one right."""
    turn = u[0] * v[1] - u[1] * v[0]
    if abs(turn) < 0.5:
        raise ValueError("a route's corners must be quarter turns")
    return 1 if turn > 0 else -1


def _towards_line(piece: _Straight, pose: Pose, cfg: MotionConfig) -> float:
    """The heading that steers back onto ``piece``'s line from ``pose``, as driving it does."""
    (sx, sy), (ex, ey) = piece.start, piece.end
    ux, uy = _unit(piece.start, piece.end)
    cross = -(ex - pose.x) * uy + (ey - pose.y) * ux
    correction = math.atan(cfg.cross_track_gain * cross)
    correction = max(-cfg.max_correction_rad, min(cfg.max_correction_rad, correction))
    return wrap_angle(math.atan2(ey - sy, ex - sx) + correction)


def _late_for_arc(pose: Pose, points: list[tuple[float, float]], radius: float) -> bool:
    """Whether ``pose`` is less than half a radius before the first corner's arc (or past it).

    From a cell's centre next to the corner the arc is a whole radius away, room
    enough to come up to its speed; from much nearer there is none.
    """
    a, b = points[0], points[1]
    ux, uy = _unit(a, b)
    along = (pose.x - a[0]) * ux + (pose.y - a[1]) * uy
    return math.dist(a, b) - radius - along < radius / 2


def _off_line(
    pose: Pose, a: tuple[float, float], b: tuple[float, float], near: float = 0.0
) -> float:
    """How far ``pose`` is from the line a→b, counting being behind ``a`` as off it too.

    A robot already past ``a`` and less than ``near`` off the line (pushed aside
    by a reflex, half-way into the next cell) is on it: it squares up and steers
    back onto the line as it drives.  Sending it back to ``a`` drove it into the
    cell it had just left, which counted two cells more on the way home.
    """
    ux, uy = _unit(a, b)
    dx, dy = pose.x - a[0], pose.y - a[1]
    along = dx * ux + dy * uy
    lateral = abs(-dx * uy + dy * ux)
    if along > 0 and lateral < near:
        return 0.0
    return max(lateral, -along)


def _unit(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    length = math.dist(a, b)
    return (b[0] - a[0]) / length, (b[1] - a[1]) / length
