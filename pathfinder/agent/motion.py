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
        return WheelTargets(_clamp(self.left, limit), _clamp(self.right, limit))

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


def rotate_in_place(theta: float, target: float, cfg: MotionConfig) -> tuple[WheelTargets, bool]:
    """Spin towards ``target`` (radians); done when within ``align_rad``."""
    error = wrap_angle(target - theta)
    if abs(error) <= cfg.align_rad:
        return STOP, True
    speed = max(-cfg.rotate_max, min(cfg.rotate_max, cfg.rotate_gain * error))
    speed = _at_least(speed, cfg.rotate_min)
    return WheelTargets(-speed, speed), False


def straight_line(
    pose: Pose,
    start: tuple[float, float],
    goal: tuple[float, float],
    cfg: MotionConfig,
    *,
    stop_at_goal: bool = True,
) -> tuple[WheelTargets, bool]:
    """Follow the segment ``start → goal``, steering back onto it; done at ``goal``.

    The robot aims at the segment direction corrected by its cross-track
    error, so it drives *along the line* rather than curving to the point.
    With ``stop_at_goal`` the speed falls with the distance left.
    """
    sx, sy = start
    gx, gy = goal
    seg = math.atan2(gy - sy, gx - sx) if (gx, gy) != (sx, sy) else pose.theta
    ux, uy = math.cos(seg), math.sin(seg)
    dx, dy = gx - pose.x, gy - pose.y
    along = dx * ux + dy * uy  # distance left along the segment
    cross = -dx * uy + dy * ux  # positive: the line is to the robot's left
    if along <= cfg.arrive_m and abs(cross) <= 2 * cfg.arrive_m:
        return STOP, True
    if along < -cfg.arrive_m:  # overshot: back up along the line
        speed = -cfg.min_drive - cfg.back_gain * min(cfg.back_max_m, -along)
        return WheelTargets(speed, speed), False
    desired = wrap_angle(seg + math.atan(cfg.cross_track_gain * cross))
    if along < cfg.hold_line_m:  # too close for the aim-point to mean anything: hold the line
        desired = seg
    error = wrap_angle(desired - pose.theta)
    if abs(error) > cfg.rotate_first_rad:
        return rotate_in_place(pose.theta, desired, cfg)[0], False
    speed = cfg.cruise
    if stop_at_goal:
        speed = min(speed, cfg.min_drive + cfg.approach_gain * max(0.0, along))
    steer = cfg.heading_gain * error
    return WheelTargets(speed - steer, speed + steer).clamped(), False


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
