"""With company near, the robot drives slower: two robots that see each other late still stop."""

from agent_helpers import CELL, GEOMETRY, at, open_all
from ciberrato_support import meet_in_the_corridor

from pathfinder.agent.config import AgentConfig, ObstacleConfig
from pathfinder.agent.motion import WheelTargets
from pathfinder.agent.step import Agent
from pathfinder.arena import Arena
from pathfinder.runtime.run_config import RunConfig
from pathfinder.testing.ciberrato_runs import RobotRun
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


def test_with_company_cells_the_cap_holds_only_near_where_company_was_seen() -> None:
    agent = _agent(False, company_cruise=45.0, company_cells=2.0)
    agent.surveyor.now = agent.ctx.elapsed = 3.0
    agent.surveyor.obstacle_seen(agent.map, [(4.2 * CELL, 0.5 * CELL)])  # company, 4 cells east
    assert agent.surveyor.company
    agent.ctx.pose = at((0, 0), Heading.E)
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(90.0, 90.0)
    agent.ctx.pose = at((3, 0), Heading.E)
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(45.0, 45.0)


def test_the_approach_limit_still_brakes_below_the_cap() -> None:
    agent = _agent(True, company_cruise=45.0)
    agent.ctx.ahead_cm = agent.config.obstacles.stop_cm
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(0.0, 0.0)


def test_off_when_zero() -> None:
    agent = _agent(True, company_cruise=0.0)
    assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(90.0, 90.0)


def _heard_corridor(cruise: float) -> list[RobotRun]:
    # The fleet channel's hearing is company from the first word (fleet.company): the two
    # robots know of each other before they meet, which the IR alone tells only at the
    # meeting itself in this corridor.
    settings = RunConfig()
    obstacles = settings.obstacles.model_copy(update={"company_cruise": cruise})
    fleet = settings.fleet.model_copy(update={"enabled": True, "company": True})
    settings = settings.model_copy(update={"obstacles": obstacles, "fleet": fleet})
    return meet_in_the_corridor(7, 1, settings)


def test_robots_that_know_of_each_other_meet_head_on_without_touching() -> None:
    # Head-on in a one-cell corridor each reads the other like the wall that may stand
    # ahead until 10-20 cm off: from exploring speed both touch before they have stopped.
    # Capped at company_cruise once they have company, the same late sighting leaves room.
    without = _heard_corridor(0.0)
    assert [run.collisions for run in without] == [1, 1]
    runs = _heard_corridor(60.0)
    for run in runs:
        assert run.summary["outcome"] == "home", (run.robot_id, run.logs)
        assert run.collisions == 0, (run.robot_id, run.collisions)
