"""With company near, the robot drives slower: two robots that see each other late still stop."""

from agent_helpers import GEOMETRY, open_all

from pathfinder.agent.config import AgentConfig, ObstacleConfig
from pathfinder.agent.motion import WheelTargets
from pathfinder.agent.step import Agent
from pathfinder.arena import Arena
from pathfinder.types import Heading


def _agent(company: bool, **obstacles: object) -> Agent:
    agent = Agent(
        AgentConfig(obstacles=ObstacleConfig(**obstacles)), Arena(5, 1, (0, 0), Heading.E, GEOMETRY)
    )
    open_all(agent.map)
    agent.surveyor.company = company
    return agent


def test_with_company_forward_speed_is_capped_and_an_arc_keeps_its_radius() -> None:
    agent = _agent(True, company_cruise=45.0)
    capped = agent._govern(WheelTargets(100.0, 80.0), 0.0)
    assert (capped.left + capped.right) / 2 == 45.0
    assert capped.left / capped.right == 100.0 / 80.0  # the same curvature, slower


def test_alone_nothing_changes() -> None:
    agent = _agent(False, company_cruise=45.0)
    assert agent._govern(WheelTargets(100.0, 80.0), 0.0) == WheelTargets(100.0, 80.0)


def test_slower_commands_turns_on_the_spot_and_backing_are_left_alone() -> None:
    agent = _agent(True, company_cruise=45.0)
    for targets in (
        WheelTargets(40.0, 44.0),
        WheelTargets(-60.0, 60.0),
        WheelTargets(-15.0, -15.0),
    ):
        assert agent._govern(targets, 0.0) == targets


def test_the_cap_holds_only_so_long_after_the_last_sighting() -> None:
    agent = _agent(True, company_cruise=45.0, company_near_s=10.0)
    agent.ctx.obstacle_at = 5.0
    agent.ctx.elapsed = 14.0
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(45.0, 45.0)
    agent.ctx.elapsed = 16.0
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(90.0, 90.0)


def test_the_approach_limit_still_brakes_below_the_cap() -> None:
    agent = _agent(True, company_cruise=45.0)
    agent.ctx.ahead_cm = agent.config.obstacles.stop_cm
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(0.0, 0.0)


def test_off_when_zero() -> None:
    agent = _agent(True, company_cruise=0.0)
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(90.0, 90.0)
