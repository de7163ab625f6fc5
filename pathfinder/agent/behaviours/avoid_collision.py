"""AvoidCollision: the reflex that keeps the body off the walls.

Active when an IR sensor says a wall is very close; it stops, backs off from a
front wall or turns away from the nearer side wall, and lets go only once
there is room again (with a margin, so it does not flicker on and off).

With something behind that the approach limit stops for (another robot in the
way back), backing is held at zero: the robot stood "clearing front" for good
(the real simulator, five robots, a robot at the target with a wall 3.6 cm in
front and another robot behind).  It then turns in place towards the side with
more room instead: the round body sweeps nothing, and once the front sensor
looks elsewhere the reflex lets go.

A collision counts as something against the front (``Agent._bumped``), so a
robot whose back or side is pressed against a wall or post went on backing
into it: the flag stayed on, every cycle renewed the bump's hold, and it stood
there wedged for a minute (the real simulator, three robots, two cells from
home, 41 collisions).  With the flag on ``behaviours.avoid_wedged_cycles``
cycles running while clearing the front, the front sensor clear and a back or
side sensor touching, the touch is measured where it is: the robot drives away
from it (forward, arcing away from a side), bounded, and then stands until
the hold runs out.  Two robots pressed front to front read touching in front,
so nothing changes for them (the "touch while backing is something behind"
guess flipped sides every cycle there).  Backing with the flag on that long and no
sensor reading the touch (a robot behind the axle, outside the rear beam's cone:
it read 8.7 cm with the bodies 0.2 mm apart), the touch is behind all the same:
CiberRato flags a robot only while it moves towards what it hits, and it was
backing.  It drives straight on, away from it (our emulator, five robots: a robot
backed into another for 30 s, and the other, turning in place against it, took
81 collisions).

Held behind, the turn's side is kept once chosen: chosen afresh each cycle from
the side readings (8.7 against 9.8 cm, their noise larger than the difference)
the robot turned back and forth in place against another robot for half a
minute, and every flicker of its noisy forward speed towards the other was a
collision counted (our emulator, five robots).
"""

from __future__ import annotations

import math
from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import STOP, WheelTargets


class AvoidCollision(Behaviour):
    name = "AvoidCollision"
    description = "Obstacle avoidance"

    class State(StrEnum):
        IDLE = "idle"
        CLEARING = "clearing"

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self._pressed = 0  # cycles running clearing the front with the collision flag on
        self._away = 0  # cycles driven away from a touch behind or aside (0: not wedged)
        self._unseen = False  # driving away from a touch behind that no sensor reads
        self._turn: str | None = None  # held behind: the side it turns away from, kept

    def reset(self) -> None:
        super().reset()
        self._pressed = self._away = 0
        self._unseen, self._turn = False, None

    def _wedged(self, ctx: Context) -> WheelTargets | None:
        """Driving away from a touch the backing does not end (see the module's docstring)."""
        cfg = ctx.config.behaviours
        p = ctx.perception
        if not cfg.avoid_wedged_cycles or p is None:
            return None
        collision = p.observation.collision
        if p.front_cm <= cfg.avoid_front_cm + cfg.avoid_release_cm:
            self._pressed = self._away = 0  # something really in front: the reflex as ever
            self._unseen = False
            return None
        touches = self._touches(ctx)
        if self._away and self._unseen:
            if self._away >= cfg.avoid_wedged_away_cycles:
                if collision:  # touched again standing: the reflex as ever
                    self._pressed = self._away = 0
                    self._unseen = False
                    return None
                self.detail = "wedged: standing until the touch is over"
                return STOP
            return self._drive_away(ctx, (-1.0, 0.0))
        if self._away:
            if self._away > cfg.avoid_wedged_away_cycles or touches is None:
                if collision:  # touched again standing: pushed, the reflex as ever
                    self._pressed = self._away = 0
                    return None
                self.detail = "wedged: standing until the touch is over"
                return STOP
            return self._drive_away(ctx, touches)
        self._pressed = self._pressed + 1 if collision else 0
        if self._pressed < cfg.avoid_wedged_cycles:
            return None
        if touches is None:
            if not cfg.avoid_wedged_unseen or self._held_behind(ctx):
                return None  # turning in place, not backing: the touch could be anywhere
            touches, self._unseen = (-1.0, 0.0), True  # backing into it: it is behind
        return self._drive_away(ctx, touches)

    @staticmethod
    def _touches(ctx: Context) -> tuple[float, float] | None:
        """Where the touches are (a sum of unit vectors, robot frame): the side and rear
        sensors reading touching; ``None`` if none does."""
        p = ctx.perception
        assert p is not None
        touching = ctx.config.behaviours.avoid_wedged_cm
        x = y = 0.0
        seen = False
        for sensor, cm in zip(ctx.config.robot.ir_sensors, p.ir_cm, strict=False):
            if abs(sensor.angle_deg) >= 90.0 and cm <= touching:  # abeam or behind the axle
                angle = math.radians(sensor.angle_deg)
                x, y, seen = x + math.cos(angle), y + math.sin(angle), True
        return (x, y) if seen else None

    def _drive_away(self, ctx: Context, touches: tuple[float, float]) -> WheelTargets:
        cfg = ctx.config.behaviours
        x, y = touches
        if not self._away:
            ctx.log("AvoidCollision: wedged, driving away from the touch")
        self._away += 1
        # The bump's hold put the touch in front (``ahead_cm`` 0); the front sensor reads
        # clear, so the approach limit must not hold the robot still for it.
        ctx.ahead_cm = None
        speed = ctx.config.motion.reverse_speed
        inner = speed * (1.0 - cfg.avoid_turn_share)
        if abs(y) < abs(x):
            self.detail = "wedged: driving away from the touch behind"
            return WheelTargets(speed, speed)
        if y > 0.0:  # touching on the left: arc right
            self.detail = "wedged: driving away from the touch on the left"
            return WheelTargets(speed, inner)
        self.detail = "wedged: driving away from the touch on the right"
        return WheelTargets(inner, speed)

    def _too_close(self, ctx: Context, margin: float) -> str | None:
        p = ctx.perception
        if p is None:
            return None
        cfg = ctx.config.behaviours
        ahead = ctx.ahead_cm
        # (nearer than a third of the distance the approach stops at: a robot held at that
        # distance must not be pushed back and forth by the reflex)
        touching = min(cfg.avoid_front_cm, ctx.config.obstacles.stop_cm / 3)
        if ahead is not None and ahead <= touching + margin:
            return "front"  # something that is no wall against the robot, even at rest: part
        if ctx.speed < cfg.avoid_min_speed_mps and ctx.resting_cycles:
            return None  # turning in place: the round body sweeps no wall
        left, front, right = p.left_cm, p.front_cm, p.right_cm
        if front <= cfg.avoid_front_cm + margin:
            return "front"
        side = cfg.avoid_side_cm
        if ctx.on_diagonal:  # the side sensors pass the posts close by: see the setting
            side = ctx.config.motion.known_route.diagonal_side_cm
        if left <= side + margin or right <= side + margin:
            return "left" if left <= right else "right"
        return None

    @staticmethod
    def _held_behind(ctx: Context) -> bool:
        """Whether backing would be held still: something behind within what the approach
        limit stops for (``obstacles.stop_cm`` and its margin)."""
        behind = ctx.behind_cm
        cfg = ctx.config.obstacles
        return cfg.enabled and behind is not None and behind <= cfg.stop_cm + cfg.margin_cm

    def test(self, ctx: Context) -> bool:
        margin = (
            ctx.config.behaviours.avoid_release_cm if self.state is not self.State.IDLE else 0.0
        )
        return self._too_close(ctx, margin) is not None

    def execute(self, ctx: Context) -> WheelTargets:
        side = self._too_close(ctx, ctx.config.behaviours.avoid_release_cm) or "front"
        speed = ctx.config.motion.reverse_speed
        self.detail = f"clearing {side}"
        turn = speed * ctx.config.behaviours.avoid_turn_share
        if side == "front":
            wedged = self._wedged(ctx)
            if wedged is not None:
                return wedged
            if not self._held_behind(ctx):
                return WheelTargets(-speed, -speed)
            if self._turn is None or not ctx.config.behaviours.avoid_keep_turn:
                p = ctx.perception
                left = p is not None and p.left_cm > p.right_cm  # more room on the left
                self._turn = "right" if left else "left"  # away from the side with less room
            side = self._turn
            left = side == "right"
            self.detail = f"clearing front: held behind, turning {'left' if left else 'right'}"
        if side == "left":  # turn right, away from the left wall
            return WheelTargets(turn, -turn)
        return WheelTargets(-turn, turn)

    def terminate(self, ctx: Context) -> None:
        self.reset()

    def initialise(self, ctx: Context) -> None:
        ctx.log("AvoidCollision: too close to a wall")
        self.state, self.detail = self.State.CLEARING, ""
        self._pressed = self._away = 0
        self._unseen, self._turn = False, None
