"""The paper's movement module: motion primitives and the slew limiter.

Primitives turn a goal (a heading, a waypoint, a curve) into wheel-speed
*targets*; every target then passes the one slew limiter before it reaches the
motors, so speed changes by at most 5 units per cycle and the two wheels
arrive at their targets together (the side that must change more sets the
pace, the other follows in proportion), which keeps the odometry honest.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from enum import StrEnum

from pathfinder.agent.config import MotionConfig
from pathfinder.types import Pose, wrap_angle


@dataclass(frozen=True, slots=True)
class WheelTargets:
    """Wheel-speed targets −100…100, before slew limiting."""

    left: float
    right: float

    @classmethod
    def stop(cls) -> WheelTargets:
        return cls(0.0, 0.0)

    def clamped(self, limit: float = 100.0) -> WheelTargets:
        """Within ±limit; a non-finite side becomes 0 (``max(-100, min(100, nan))`` is +100)."""
        left, right = self.left, self.right
        if -limit <= left <= limit and -limit <= right <= limit:  # NaN fails: clamped below
            return self  # already within: the same values, no new object (twice a cycle)
        return WheelTargets(_clamp(left, limit), _clamp(right, limit))

    @property
    def finite(self) -> bool:
        return math.isfinite(self.left) and math.isfinite(self.right)


def _clamp(value: float, limit: float) -> float:
    if not math.isfinite(value):
        return 0.0
    return max(-limit, min(limit, value))


STOP = WheelTargets(0.0, 0.0)


def _at_least(value: float, floor: float) -> float:
    """Keep a small command from falling below what still moves the wheels."""
    if value == 0:
        return 0.0
    return math.copysign(max(abs(value), floor), value)


@dataclass(frozen=True, slots=True)
class Motion:
    """The motion settings plus the braking the robot's geometry and slew limit allow.

    The slew limiter changes a wheel command by at most ``slew_step`` per
    cycle, so the robot can stop from speed ``v`` only within ``v²/2a``.  A
    primitive that knows the distance (or angle) left therefore caps its speed
    at what can still stop there — ``linear_brake·√d`` — and runs flat out
    until then, instead of slowing with a fixed gain from far away.  Only
    ``brake_share`` of the slew limit is planned with, leaving room for the
    motor lag and steering.
    """

    config: MotionConfig
    linear_brake: float  # command units per √metre
    turn_brake: float  # wheel command units per √radian of rotation left
    cycle_s: float
    max_speed_mps: float

    @classmethod
    def for_robot(
        cls, config: MotionConfig, *, cycle_s: float, max_speed_mps: float, wheel_base_m: float
    ) -> Motion:
        units_per_mps = 100.0 / max_speed_mps
        decel_mps2 = config.brake_share * config.slew_step / cycle_s / units_per_mps
        linear = math.sqrt(2.0 * decel_mps2) * units_per_mps
        # A wheel of an in-place rotation travels θ·b/2 for θ of turn.
        turn = math.sqrt(2.0 * decel_mps2 * wheel_base_m / 2.0) * units_per_mps
        return cls(config, linear, turn, cycle_s, max_speed_mps)

    def with_config(self, config: MotionConfig) -> Motion:
        """The same robot driven with other settings (a known route's profile).

        The braking constants grow with √brake_share; the rest is the robot's.
        """
        scale = math.sqrt(config.brake_share / self.config.brake_share)
        return Motion(
            config,
            self.linear_brake * scale,
            self.turn_brake * scale,
            self.cycle_s,
            self.max_speed_mps,
        )

    @property
    def corner_speed(self) -> float:
        """Round a corner's arc: the configured speed, never more than cruise."""
        return min(self.config.corner_speed, self.config.cruise)

    @property
    def mps_per_unit(self) -> float:
        return self.max_speed_mps / 100.0

    def stopping_speed(self, distance_m: float, end_speed: float = 0.0) -> float:
        """The fastest command that can still slow to ``end_speed`` within ``distance_m``."""
        return math.sqrt(end_speed * end_speed + self.linear_brake**2 * max(0.0, distance_m))


def rotate_in_place(
    theta: float, target: float, motion: Motion, omega: float = 0.0
) -> tuple[WheelTargets, bool]:
    """Spin towards ``target`` (radians); done when within ``align_rad``.

    ``omega`` (rad/s, counter-clockwise) is how fast the robot turns now: the
    motors' lag still turns it ``omega·turn_lead_s`` after a stop, so the
    braking plans with what is left after that, and it coasts once the lag
    alone carries it into line.  Otherwise a fast spin that brakes late swings
    through the target and the robot sets off askew.
    """
    cfg = motion.config
    error = wrap_angle(target - theta)
    if abs(error) <= cfg.align_rad:
        return STOP, True
    ahead = error - omega * cfg.turn_lead_s
    if abs(ahead) <= cfg.align_rad:
        return STOP, False  # the lag carries it into line: coast
    speed = min(cfg.rotate_max, motion.turn_brake * math.sqrt(abs(ahead) - cfg.align_rad))
    speed = max(speed, cfg.rotate_min)
    speed = math.copysign(speed, ahead)
    return WheelTargets(-speed, speed), False


def straight_line(
    pose: Pose,
    start: tuple[float, float],
    goal: tuple[float, float],
    motion: Motion,
    *,
    stop_at_goal: bool = True,
    moving: bool = False,
    omega: float = 0.0,
    speed_mps: float = 0.0,
) -> tuple[WheelTargets, bool]:
    """Follow the segment ``start → goal``, steering back onto it; done at ``goal``.

    The robot aims at the segment direction corrected by its cross-track
    error, so it drives *along the line* rather than curving to the point; it
    turns in place only when it faces far off the line (the start of a leg),
    never for the small corrections of a long straight, which it steers out on
    the move (``moving``: the robot is rolling, not standing).  With
    ``stop_at_goal`` the speed is capped by what can still stop at the goal.
    """
    cfg = motion.config
    sx, sy = start
    gx, gy = goal
    seg = math.atan2(gy - sy, gx - sx) if (gx, gy) != (sx, sy) else pose.theta
    ux, uy = math.cos(seg), math.sin(seg)
    dx, dy = gx - pose.x, gy - pose.y
    along = dx * ux + dy * uy  # distance left along the segment
    cross = -dx * uy + dy * ux  # positive: the line is to the robot's left
    if along <= cfg.arrive_m and abs(cross) <= 2 * cfg.arrive_m:
        return STOP, True
    if along < -cfg.arrive_m:
        if abs(wrap_angle(seg - pose.theta)) <= math.pi / 2:  # overshot: back up along the line
            speed = -cfg.min_drive - cfg.back_gain * min(cfg.back_max_m, -along)
            return WheelTargets(speed, speed), False
        # Past the goal facing back towards it (turned round there, or set off from
        # beyond it): backing up would only run away from it, into a wall.  The goal is
        # ahead: make the line the one from here to it.
        seg = math.atan2(dy, dx)
        along, cross = math.hypot(dx, dy), 0.0
    correction = math.atan(cfg.cross_track_gain * cross)
    correction = max(-cfg.max_correction_rad, min(cfg.max_correction_rad, correction))
    desired = wrap_angle(seg + correction)
    if along < cfg.hold_line_m:  # too close for the aim-point to mean anything: hold the line
        desired = seg
        if abs(cross) > 2 * cfg.arrive_m:
            # Beside the goal: no drive along the line reaches it (forward and back
            # would take turns for ever).  Face the goal itself and creep onto it.
            desired = math.atan2(dy, dx)
    error = wrap_angle(desired - pose.theta)
    # Hysteresis: from rest, square up first; once rolling, steer out anything
    # short of a real change of direction (turning in place mid-straight and
    # then driving off again is what made the robot weave).
    if abs(error) > (cfg.steer_max_rad if moving else cfg.rotate_first_rad):
        return rotate_in_place(pose.theta, desired, motion, omega)[0], False
    speed = cfg.cruise
    if stop_at_goal:
        # what the motors' lag will still carry the robot is already spent
        left = along - cfg.arrive_m - speed_mps * cfg.brake_lead_s
        speed = min(speed, cfg.min_drive + motion.stopping_speed(left))
    # Far off the line's heading, slow down so the turn happens near the line.
    speed *= max(0.0, math.cos(error))
    # PD on the heading: the turn rate ``omega`` (rad/s) damps the motor lag's overshoot.
    steer = cfg.heading_gain * error - cfg.heading_damping * omega
    return WheelTargets(speed - steer, speed + steer).clamped(), False


class LegPhase(StrEnum):
    TURNING = "turning"  # squaring up in place to the leg's direction
    DRIVING = "driving"  # rolling along the line, steering, braking for the end
    ARRIVED = "arrived"


@dataclass
class Leg:
    """One straight leg, start to goal: turn in place once, then drive it in one go.

    Holding the phase is what a stateless primitive cannot do: it squares up
    fully from rest (so the robot does not set off diagonally), and once
    rolling it steers out errors instead of stopping to turn.  (Whole
    routes, with corners, are RouteDriver's; a leg is what CorrectPosition
    drives back to a centre with.)
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    phase: LegPhase = LegPhase.TURNING

    def heading(self, pose: Pose) -> float:
        (sx, sy), (gx, gy) = self.start, self.goal
        return math.atan2(gy - sy, gx - sx) if (gx, gy) != (sx, sy) else pose.theta

    def step(
        self, pose: Pose, motion: Motion, omega: float = 0.0, speed_mps: float = 0.0
    ) -> WheelTargets:
        if self.phase is LegPhase.ARRIVED:
            return STOP
        cfg = motion.config
        if self.phase is LegPhase.TURNING:
            if speed_mps > cfg.turn_below_mps:
                return STOP  # still rolling from the last leg: a turn now would swerve
            gx, gy = self.goal
            if math.hypot(gx - pose.x, gy - pose.y) <= cfg.arrive_m:
                self.phase = LegPhase.ARRIVED
                return STOP
            # aim along the line, or straight at the goal when the line is behind us
            targets, done = rotate_in_place(pose.theta, self._aim(pose, motion), motion, omega)
            if not done:
                return targets
            self.phase = LegPhase.DRIVING
        targets, done = straight_line(pose, self.start, self.goal, motion, moving=True, omega=omega)
        if done:
            self.phase = LegPhase.ARRIVED
        elif targets.left * targets.right < 0:  # straight_line chose to turn: square up again
            self.phase = LegPhase.TURNING
        return targets

    def _aim(self, pose: Pose, motion: Motion) -> float:
        cfg = motion.config
        seg = self.heading(pose)
        ux, uy = math.cos(seg), math.sin(seg)
        gx, gy = self.goal
        dx, dy = gx - pose.x, gy - pose.y
        along = dx * ux + dy * uy
        if along < cfg.hold_line_m:  # the goal is beside or behind: face it directly
            return math.atan2(dy, dx)
        cross = -dx * uy + dy * ux
        correction = math.atan(cfg.cross_track_gain * cross)
        return wrap_angle(
            seg + max(-cfg.max_correction_rad, min(cfg.max_correction_rad, correction))
        )


def curve(linear: float, radius_m: float, wheel_base_m: float) -> WheelTargets:
    """Wheel targets for an arc of ``radius_m`` (positive: to the left) at ``linear``."""
    if math.isinf(radius_m):
        return WheelTargets(linear, linear)
    half = wheel_base_m / 2
    return WheelTargets(
        linear * (radius_m - half) / radius_m, linear * (radius_m + half) / radius_m
    )


class SlewLimiter:
    """At most ``step`` units of change per cycle; both wheels arrive together."""

    def __init__(self, step: float) -> None:
        if step <= 0:
            raise ValueError("slew step must be positive")
        self.step = step
        self.left = 0.0
        self.right = 0.0
        self.non_finite = 0  # targets that were NaN or infinite: each became 0, and is counted

    def reset(self) -> None:
        self.left = self.right = 0.0

    def update(self, target: WheelTargets) -> tuple[int, int]:
        """Move the held command towards ``target``; the integer command to send."""
        if not target.finite:
            self.non_finite += 1
        target = target.clamped()
        dl, dr = target.left - self.left, target.right - self.right
        largest = max(abs(dl), abs(dr))
        scale = 1.0 if largest <= self.step else self.step / largest
        self.left += dl * scale
        self.right += dr * scale
        return round(self.left), round(self.right)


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
    share: float  # of corner_speed round it: √(radius / half a cell), the same sideways pull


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
    ) -> None:
        points = [p for i, p in enumerate(points) if i == 0 or math.dist(p, points[i - 1]) > 1e-6]
        if len(points) < 2:
            raise ValueError("a route needs two distinct points")
        self.points = points
        self.radius = radius
        self.radii: dict[int, float] = {}  # point index → a corner tighter than ``radius``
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
        self._build()

    def _build(self) -> None:
        if self.rejoin is not None:
            self.pieces.append(self.rejoin)
        pts = self.points
        units = [_unit(a, b) for a, b in itertools.pairwise(pts)]
        start = pts[0]
        for i in range(1, len(pts) - 1):
            (ux, uy), (vx, vy) = units[i - 1], units[i]
            turn = ux * vy - uy * vx
            if abs(turn) < 0.5:
                raise ValueError("a route's corners must be quarter turns")
            r = self.radii.get(i, self.radius)
            cx, cy = pts[i]
            entry = (cx - ux * r, cy - uy * r)
            centre = (entry[0] + vx * r, entry[1] + vy * r)
            if math.dist(start, entry) > 1e-6:  # two corners a cell apart: arc into arc
                self.pieces.append(_Straight(start, entry, False))
            bearing = math.atan2(entry[1] - centre[1], entry[0] - centre[0])
            self.pieces.append(_Arc(centre, r, 1 if turn > 0 else -1, bearing, self._share(r)))
            start = (cx + vx * r, cy + vy * r)
        self.pieces.append(_Straight(start, pts[-1], True))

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
        speed = motion.corner_speed * self._share(radius)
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
            off = abs(wrap_angle(seg - pose.theta))
            if speed_mps > cfg.turn_below_mps:
                if off > cfg.rotate_first_rad:
                    return STOP  # still rolling: a turn now would swerve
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
        if left <= self._ramp_m(motion, half_base, arc.radius) / 2:
            return None
        cross = -(ex - pose.x) * uy + (ey - pose.y) * ux
        correction = math.atan(cfg.cross_track_gain * cross)
        correction = max(-cfg.max_correction_rad, min(cfg.max_correction_rad, correction))
        error = wrap_angle(math.atan2(uy, ux) + correction - pose.theta)
        lead = speed_mps * cfg.brake_lead_s
        speed = min(cfg.cruise, motion.stopping_speed(left - lead, motion.corner_speed * arc.share))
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
        if swept >= math.pi / 2 - exit_early:
            return None
        # ...or once the heading is as near the exit's as the turn still runs on: while the
        # wheels swing out of the arc's turn (``exit_swing_share`` of that swing: the
        # straight after it speeds up meanwhile) and the motors lag behind them.  Into an
        # arc the other way it is the same: there the turn rate passes zero after that
        # swing.  Waiting for the bearing alone swung the robot 14° past the next line
        # (20° when wide of the arc, where the bearing lags the heading), out to a wall.
        v = motion.corner_speed * arc.share
        change = v * half_base / arc.radius  # each wheel's command off v round the arc
        heading_left = arc.sign * wrap_angle(arc.entry_angle + arc.sign * math.pi - pose.theta)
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
