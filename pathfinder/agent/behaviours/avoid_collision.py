"""AvoidCollision: the reflex that keeps the body off the walls.

Active when an IR sensor says a wall is very close; it stops, backs off from a
front wall or turns away from the nearer side wall, and lets go only once
there is room again (with a margin, so it does not flicker on and off).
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

    def test(self, ctx: Context) -> bool:
        margin = (
            ctx.config.behaviours.avoid_release_cm if self.state is not self.State.IDLE else 0.0
        )
        return self._too_close(ctx, margin) is not None

    def execute(self, ctx: Context) -> WheelTargets:
        side = self._too_close(ctx, ctx.config.behaviours.avoid_release_cm) or "front"
        speed = ctx.config.motion.reverse_speed
        self.detail = f"clearing {side}"
        if side == "front":
            return WheelTargets(-speed, -speed)
        turn = speed * ctx.config.behaviours.avoid_turn_share
        if side == "left":  # turn right, away from the left wall
            return WheelTargets(turn, -turn)
        return WheelTargets(-turn, turn)

    def terminate(self, ctx: Context) -> None:
        self.reset()

    def initialise(self, ctx: Context) -> None:
        ctx.log("AvoidCollision: too close to a wall")
        self.state, self.detail = self.State.CLEARING, ""
