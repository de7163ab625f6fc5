"""The paper's movement module: motion primitives and the slew limiter.

Primitives turn a goal (a heading, a waypoint, a curve) into wheel-speed
*targets*; every target then passes the one slew limiter before it reaches the
motors, so speed changes by at most 5 units per cycle and the two wheels
arrive at their targets together (the side that must change more sets the
pace, the other follows in proportion), which keeps the odometry honest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from pathfinder.agent.config import MotionConfig
from pathfinder.config import FULL_SPEED
from pathfinder.types import Pose, wrap_angle


@dataclass(frozen=True, slots=True)
class WheelTargets:
    """Wheel-speed targets ±``FULL_SPEED`` (100), before slew limiting."""

    left: float
    right: float

    @classmethod
    def stop(cls) -> WheelTargets:
        return cls(0.0, 0.0)

    def clamped(self, limit: float = FULL_SPEED) -> WheelTargets:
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
        units_per_mps = FULL_SPEED / max_speed_mps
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
        return self.max_speed_mps / FULL_SPEED

    def stopping_speed(self, distance_m: float, end_speed: float = 0.0) -> float:
        """The fastest command that can still slow to ``end_speed`` within ``distance_m``."""
        return math.sqrt(end_speed * end_speed + self.linear_brake**2 * max(0.0, distance_m))


def rotate_in_place(
    theta: float,
    target: float,
    motion: Motion,
    omega: float = 0.0,
    tolerance: float | None = None,
) -> tuple[WheelTargets, bool]:
    """Spin towards ``target`` (radians); done when within ``tolerance`` (``align_rad``).

    ``omega`` (rad/s, counter-clockwise) is how fast the robot turns now: the
    motors' lag still turns it ``omega·turn_lead_s`` after a stop, so the
    braking plans with what is left after that, and it coasts once the lag
    alone carries it into line.  Otherwise a fast spin that brakes late swings
    through the target and the robot sets off askew.
    """
    cfg = motion.config
    align = cfg.align_rad if tolerance is None else max(cfg.align_rad, tolerance)
    error = wrap_angle(target - theta)
    if abs(error) <= align:
        return STOP, True
    ahead = error - omega * cfg.turn_lead_s
    if abs(ahead) <= align:
        return STOP, False  # the lag carries it into line: coast
    speed = min(cfg.rotate_max, motion.turn_brake * math.sqrt(abs(ahead) - align))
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


def creep_onto(
    pose: Pose,
    goal: tuple[float, float],
    axis: float,
    motion: Motion,
    *,
    precision_m: float,
    cap: float,
    omega: float = 0.0,
    speed_mps: float = 0.0,
) -> tuple[WheelTargets, bool]:
    """Forwards or backwards along ``axis`` (radians) until the goal is within ``precision_m``
    along it; done then.

    The last few centimetres onto a point the robot must end on: no turn (the
    offset left across the axis is not worth two turns in place), the speed
    capped by what can still stop in the distance left after the motors' lag,
    and never below what still moves the wheels.  Holding the axis heading
    keeps a reverse creep from swinging round.
    """
    cfg = motion.config
    ux, uy = math.cos(axis), math.sin(axis)
    along = (goal[0] - pose.x) * ux + (goal[1] - pose.y) * uy
    if abs(along) <= precision_m:
        return STOP, True
    left = abs(along) - precision_m - speed_mps * cfg.brake_lead_s
    if left <= 0:
        return STOP, False  # the lag alone carries the robot there: coast
    speed = min(cap, cfg.min_drive + motion.stopping_speed(left))
    speed = math.copysign(speed, along)
    error = wrap_angle(axis - pose.theta)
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
            distance = math.hypot(gx - pose.x, gy - pose.y)
            if distance <= cfg.arrive_m:
                self.phase = LegPhase.ARRIVED
                return STOP
            # aim along the line, or straight at the goal when the line is behind us
            aim, direct = self._aim(pose, motion)
            targets, done = rotate_in_place(
                pose.theta, aim, motion, omega, self._slack(distance, cfg)
            )
            if not done:
                return targets
            if direct:
                # Faced the goal itself: the line is the one from here.  The old line's
                # heading, which straight_line holds this near the goal, is not the one
                # the robot now faces, and it turned back to it, then to the goal again.
                self.start = (pose.x, pose.y)
            self.phase = LegPhase.DRIVING
        targets, done = straight_line(pose, self.start, self.goal, motion, moving=True, omega=omega)
        if done:
            self.phase = LegPhase.ARRIVED
        elif targets.left * targets.right < 0:  # straight_line chose to turn: square up again
            self.phase = LegPhase.TURNING
        return targets

    @staticmethod
    def _slack(distance: float, cfg: MotionConfig) -> float:
        """How far off the goal's bearing the turn may end: a miss of half ``arrive_m``.

        A few centimetres from the goal, the bearing swings by more than ``align_rad`` with
        every millimetre the pose moves while turning (a spin on the spot shifts it, and
        the walls' fixes pull it), so squaring up exactly to it never ended: CorrectPosition
        turned back and forth 3 cm from a centre for 20 s until the watchdog stopped it.
        Half ``arrive_m`` of miss is what driving the leg still reaches.  ``distance`` is
        more than ``arrive_m`` (nearer, the leg has arrived).
        """
        return math.asin(cfg.arrive_m / (2 * distance))

    def _aim(self, pose: Pose, motion: Motion) -> tuple[float, bool]:
        """The heading to turn to, and whether it is the goal's own bearing."""
        cfg = motion.config
        seg = self.heading(pose)
        ux, uy = math.cos(seg), math.sin(seg)
        gx, gy = self.goal
        dx, dy = gx - pose.x, gy - pose.y
        along = dx * ux + dy * uy
        if along < cfg.hold_line_m:  # the goal is beside or behind: face it directly
            return math.atan2(dy, dx), True
        cross = -dx * uy + dy * ux
        correction = math.atan(cfg.cross_track_gain * cross)
        return wrap_angle(
            seg + max(-cfg.max_correction_rad, min(cfg.max_correction_rad, correction))
        ), False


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
