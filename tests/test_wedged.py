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


def _backs_then_drives_straight_away(
    ctx: Context, b: AvoidCollision, ir: tuple[float, float, float, float], *, collision: bool
) -> None:
    """Backing as ever for a while, then straight away from the touch behind, bounded."""
    cfg = ctx.config.behaviours
    b.initialise(ctx)
    for _ in range(cfg.avoid_wedged_cycles - 1):
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0  # backing, as ever, for a while
    for _ in range(cfg.avoid_wedged_away_cycles):
        t = b.execute(ctx)
        assert t.left > 0 and t.right > 0 and t.left == t.right  # away from the touch behind
        assert ctx.ahead_cm is None  # the approach limit does not hold it for the bump
        assert "wedged" in b.detail
        touch(ctx, ir, collision=collision)


def test_backing_into_a_touch_behind_turns_into_driving_away() -> None:
    # The recording: front 18 cm, back 1 cm, the flag on, backing on and on.
    ctx = wedged_context(18.0, 22.0, 45.0, 1.0)
    b = AvoidCollision()
    assert b.test(ctx)
    _backs_then_drives_straight_away(ctx, b, (18.0, 22.0, 45.0, 1.0), collision=True)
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


def test_backing_into_a_touch_no_sensor_reads_drives_straight_away() -> None:
    # Our emulator, five robots: backing into another robot behind the axle, outside the
    # rear beam's cone (it read 8.7 cm with the bodies 0.2 mm apart), the flag on for 30 s.
    ctx = wedged_context(17.3, 16.1, 14.1, 8.7)
    b = AvoidCollision()
    _backs_then_drives_straight_away(ctx, b, (17.3, 16.1, 14.1, 8.7), collision=False)
    assert b.execute(ctx) == STOP  # bounded: then it stands until the hold runs out


def test_held_behind_the_turn_keeps_its_side_while_the_sides_flicker() -> None:
    # Front against another robot, something behind: it turns in place.  The side
    # readings (8.7 and 9.8 cm) swap with noise; chosen afresh each cycle, the robot
    # turned back and forth against the other, a collision counted each flicker.
    ctx = wedged_context(1.0, 8.7, 9.8, 6.6)
    ctx.behind_cm = 6.6
    b = AvoidCollision()
    b.initialise(ctx)
    turns = set()
    for k in range(20):
        left, right = (8.7, 9.8) if k % 2 else (9.8, 8.7)
        touch(ctx, (1.0, left, right, 6.6), collision=True)
        t = b.execute(ctx)
        assert t.left == -t.right != 0  # turning in place
        turns.add(t.left > 0)
    assert len(turns) == 1


def test_off_the_unseen_touch_and_the_kept_turn_are_as_before() -> None:
    ctx = wedged_context(17.3, 16.1, 14.1, 8.7)
    behaviours = ctx.config.behaviours.model_copy(
        update={"avoid_wedged_unseen": False, "avoid_keep_turn": False}
    )
    ctx.config = ctx.config.model_copy(update={"behaviours": behaviours})
    b = AvoidCollision()
    b.initialise(ctx)
    for _ in range(50):
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0  # backs on
    ctx.behind_cm = 6.6
    turns = set()
    for k in range(4):
        left, right = (8.7, 9.8) if k % 2 else (9.8, 8.7)
        touch(ctx, (1.0, left, right, 6.6), collision=True)
        turns.add(b.execute(ctx).left > 0)
    assert turns == {True, False}  # chosen afresh each cycle
