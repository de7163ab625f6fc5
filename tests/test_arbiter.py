from agent_helpers import at, context

from pathfinder.agent.behaviours.avoid_collision import AvoidCollision
from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.behaviours.priority_arbiter import Arbiter
from pathfinder.agent.config import AgentConfig, BehaviourConfig
from pathfinder.types import Heading

CFG = AgentConfig()


def test_searching_list_until_the_target_then_returning_list():
    arb = Arbiter(CFG.behaviours)
    ctx = context(at((0, 0), Heading.N))
    _, snap = arb.tick(ctx)
    assert snap.list_name == "searching"
    assert snap.priorities == CFG.behaviours.searching
    assert snap.active == "ExploreLabyrinth"
    assert set(snap.tests) == set(CFG.behaviours.searching)  # every behaviour is tested
    ctx.phase = Phase.RETURNING
    ctx.target_cell = (0, 0)
    _, snap = arb.tick(ctx)
    assert snap.list_name == "returning"
    assert snap.priorities == CFG.behaviours.returning
    assert "ExploreLabyrinth" not in snap.tests


def test_the_highest_passing_behaviour_wins():
    arb = Arbiter(CFG.behaviours)
    ctx = context(at((1, 1), Heading.N), ir_cm=(20, 9.0, 20))
    targets, snap = arb.tick(ctx)
    assert snap.tests["AvoidCollision"] and snap.tests["ExploreLabyrinth"]
    assert snap.active == "AvoidCollision"
    assert targets.left < 0  # backing off
    assert snap.to_json()["active"] == "AvoidCollision"


def test_priorities_are_data():
    config = BehaviourConfig(searching=("ExploreLabyrinth", "AvoidCollision"))
    arb = Arbiter(config)
    ctx = context(at((1, 1), Heading.N), ir_cm=(20, 9.0, 20))
    _, snap = arb.tick(ctx)
    assert snap.active == "ExploreLabyrinth"  # now it outranks the reflex


def test_losing_control_terminates_the_behaviour():
    arb = Arbiter(CFG.behaviours)
    ctx = context(at((1, 1), Heading.N), ir_cm=(20, 9.0, 20))
    arb.tick(ctx)
    assert arb.behaviours["AvoidCollision"].state is AvoidCollision.State.CLEARING
    ctx.perception = context(at((1, 1), Heading.N), ir_cm=(20, 40, 20)).perception
    _, snap = arb.tick(ctx)
    assert snap.active == "ExploreLabyrinth"
    assert arb.behaviours["AvoidCollision"].state is AvoidCollision.State.IDLE


def test_unknown_behaviour_names_are_refused():
    import pytest
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="unknown behaviour 'Dance'"):
        AgentConfig(behaviours=BehaviourConfig(searching=("Dance",)))
