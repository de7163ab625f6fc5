"""Seen too late to ramp down: the wheels stop at once (obstacles.halt_cm)."""

import asyncio
import math

from agent_helpers import GEOMETRY, open_all

from pathfinder.agent.config import AgentConfig, ObstacleConfig
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.agent.step import Agent
from pathfinder.arena import Arena
from pathfinder.ciberrato.emulator import StartPose
from pathfinder.maze.model import Maze
from pathfinder.runtime.run_config import RunConfig
from pathfinder.testing.ciberrato_runs import RobotRun, run_robots_on_emulator
from pathfinder.types import Heading


def _agent(ahead_cm: float | None, speed_mps: float, **obstacles: object) -> Agent:
    agent = Agent(
        AgentConfig(obstacles=ObstacleConfig(**obstacles)), Arena(5, 1, (0, 0), Heading.E, GEOMETRY)
    )
    open_all(agent.map)
    agent.ctx.ahead_cm = ahead_cm
    agent.ctx.speed = speed_mps
    return agent


def test_an_obstacle_seen_near_at_speed_stops_the_wheels_past_the_slew_limit() -> None:
    agent = _agent(18.0, 0.6, halt_cm=22.0)
    assert agent._govern(WheelTargets(100.0, 96.0), 0.0) == STOP
    assert agent.halt


def test_farther_off_or_slow_the_approach_limit_ramps_down_as_before() -> None:
    for ahead_cm, speed in ((30.0, 0.6), (18.0, 0.3), (None, 0.6)):
        agent = _agent(ahead_cm, speed, halt_cm=22.0)
        agent._govern(WheelTargets(100.0, 100.0), 0.0)
        assert not agent.halt, (ahead_cm, speed)


def test_backing_and_turning_on_the_spot_never_halt() -> None:
    agent = _agent(5.0, 0.6, halt_cm=22.0)
    for targets in (WheelTargets(-15.0, -15.0), WheelTargets(-50.0, 50.0)):
        agent._govern(targets, 0.0)
        assert not agent.halt


def test_off_when_zero() -> None:
    agent = _agent(18.0, 0.6, halt_cm=0.0)
    agent._govern(WheelTargets(100.0, 100.0), 0.0)
    assert not agent.halt


def _lab(width: int, target_x: int) -> Maze:
    """Row 1 a corridor, row 0 the way round below it, the target a dead end above row 1."""
    walls = []
    for x in range(width):
        if x not in (0, width - 1):
            walls.append(((x, 1), Heading.S))
        if x != target_x:
            walls.append(((x, 1), Heading.N))
    return Maze.from_walls(
        width, 3, walls, start=(0, 1), heading=Heading.E, targets=[(target_x, 2)], name="ret"
    )


def _run(halt_cm: float) -> list[RobotRun]:
    settings = RunConfig()
    settings = settings.model_copy(
        update={"obstacles": settings.obstacles.model_copy(update={"halt_cm": halt_cm})}
    )
    # robot 1 at the corridor's west end facing east; robot 2 in the far corner of the
    # way round, facing west: it comes into the corridor from the west end as robot 1,
    # the target found, drives home along it
    poses = [StartPose(1.0, 3.0, 0.0), StartPose(13.0, 1.0, math.pi)]
    return asyncio.run(run_robots_on_emulator(_lab(7, 6), 1, poses, settings=settings))


def test_a_robot_driving_home_and_one_exploring_meet_head_on_without_touching() -> None:
    # Each sees the other only about 20 cm off, where the wall that may stand ahead (or
    # the corridor's sides, in the beam's cone) would read; each needs about 10 cm to
    # stop at the slew limit, so they touch.  Stopping at once, each needs a few cm.
    without = _run(0.0)
    assert [run.collisions for run in without] == [1, 1]  # robot 1 was driving home
    runs = _run(22.0)
    for run in runs:
        assert run.summary["outcome"] == "home", (run.robot_id, run.logs)
        assert run.collisions == 0, (run.robot_id, run.collisions)
