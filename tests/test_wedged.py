"""A robot wedged with its back or side against a wall or post gets free (issue 22).

The real simulator, three robots: a collision counts as something against the
front, so AvoidCollision backed (-15, -15) into the wall touching its back for a
minute, the collision flag on every cycle.  Wedged, it drives away instead.
"""

from __future__ import annotations

import dataclasses

from agent_helpers import at, context

from pathfinder.agent.behaviours.avoid_collision import AvoidCollision
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.config import AgentConfig
from pathfinder.agent.motion import STOP
from pathfinder.robots.ciberrato import ROBOT as CIBERRATO
from pathfinder.types import Heading


def wedged_context(front: float, left: float, right: float, back: float) -> Context:
    """The CiberRato robot (front, left, right, back) with a collision's hold in front."""
    config = CIBERRATO.agent_config(AgentConfig())
    ctx = context(at((1, 1), Heading.S), config=config)
    touch(ctx, (front, left, right, back), collision=True)
    return ctx


def touch(ctx: Context, ir: tuple[float, float, float, float], *, collision: bool) -> None:
    p = ctx.perception
    assert p is not None
    ctx.perception = dataclasses.replace(
        p,
        ir_cm=ir,
        ir_latest_cm=ir,
        front_cm=ir[0],
        left_cm=ir[1],
        right_cm=ir[2],
        observation=dataclasses.replace(p.observation, collision=collision),
    )
    ctx.ahead_cm = 0.0  # what Agent._bumped makes of the collision


def test_backing_into_a_touch_behind_turns_into_driving_away() -> None:
    # The recording: front 18 cm, back 1 cm, the flag on, backing on and on.
    ctx = wedged_context(18.0, 22.0, 45.0, 1.0)
    b = AvoidCollision()
    cfg = ctx.config.behaviours
    assert b.test(ctx)
    b.initialise(ctx)
    for _ in range(cfg.avoid_wedged_cycles - 1):
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0  # backing, as ever, for a while
    for _ in range(cfg.avoid_wedged_away_cycles):
        t = b.execute(ctx)
        assert t.left > 0 and t.right > 0 and t.left == t.right  # away from the touch behind
        assert ctx.ahead_cm is None  # the approach limit does not hold it for the bump
        assert "wedged" in b.detail
        touch(ctx, (18.0, 22.0, 45.0, 1.0), collision=True)
    touch(ctx, (17.0, 22.0, 45.0, 4.0), collision=False)
    assert b.execute(ctx) == STOP  # bounded: then it stands until the hold runs out


def test_a_touch_on_the_right_arcs_away_to_the_left() -> None:
    ctx = wedged_context(30.0, 18.0, 1.0, 9.0)
    b = AvoidCollision()
    b.initialise(ctx)
    for _ in range(ctx.config.behaviours.avoid_wedged_cycles):
        t = b.execute(ctx)
    assert 0 < t.left < t.right


def test_pressed_front_to_front_it_backs_as_ever() -> None:
    # Two robots pressed together read touching in front: the reflex as ever.
    ctx = wedged_context(2.0, 22.0, 45.0, 1.0)
    b = AvoidCollision()
    b.initialise(ctx)
    for _ in range(3 * ctx.config.behaviours.avoid_wedged_cycles):
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0


def test_off_it_backs_as_ever() -> None:
    ctx = wedged_context(18.0, 22.0, 45.0, 1.0)
    behaviours = ctx.config.behaviours.model_copy(update={"avoid_wedged_cycles": 0})
    ctx.config = ctx.config.model_copy(update={"behaviours": behaviours})
    b = AvoidCollision()
    b.initialise(ctx)
    for _ in range(50):
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0
