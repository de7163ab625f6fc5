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
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import WheelTargets


class AvoidCollision(Behaviour):
    name = "AvoidCollision"
    description = "Obstacle avoidance"

    class State(StrEnum):
        IDLE = "idle"
        CLEARING = "clearing"

    initial = State.IDLE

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
            if not self._held_behind(ctx):
                return WheelTargets(-speed, -speed)
            p = ctx.perception
            left = p is not None and p.left_cm > p.right_cm  # more room on the left
            side = "right" if left else "left"  # turn away from the side with less room
            self.detail = f"clearing front: held behind, turning {'left' if left else 'right'}"
        if side == "left":  # turn right, away from the left wall
            return WheelTargets(turn, -turn)
        return WheelTargets(-turn, turn)

    def terminate(self, ctx: Context) -> None:
        self.reset()

    def initialise(self, ctx: Context) -> None:
        ctx.log("AvoidCollision: too close to a wall")
        self.state, self.detail = self.State.CLEARING, ""
