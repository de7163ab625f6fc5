"""Traffic round the start cells: who gives way to whom (see also test_obstacles.py's
TestWaitedForWhenNear: what is not waited for again)."""

from agent_helpers import GEOMETRY, at, open_all

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.config import AgentConfig, ObstacleConfig
from pathfinder.agent.motion import WheelTargets
from pathfinder.agent.step import Agent
from pathfinder.arena import Arena
from pathfinder.types import Heading


def _held_for(agent: Agent, seconds: float) -> None:
    """Held by something 5 cm ahead for ``seconds`` of 40 ms cycles."""
    agent.ctx.pose = at((1, 0), Heading.E)
    agent.ctx.ahead_cm = 5.0
    for i in range(round(seconds / 0.04)):
        agent._govern(WheelTargets(50.0, 50.0), i * 0.04)


class TestRightOfWay:
    """A robot driving home gave way, again and again, to robots still searching round the
    start cells, and timed out a few cells from home (the real simulator, five robots)."""

    def _agent(self, phase: Phase, **obstacles: object) -> Agent:
        config = AgentConfig(obstacles=ObstacleConfig(rank=5, **obstacles))
        agent = Agent(config, Arena(5, 1, (0, 0), Heading.E, GEOMETRY))
        open_all(agent.map)
        agent.ctx.phase = phase
        return agent

    def test_on_its_way_home_it_outwaits_every_rank_of_searching_robot(self):
        returning = self._agent(Phase.RETURNING, returning_wait_s=8.0)  # rank 5: 2 s by rank
        cfg = returning.config.obstacles
        longest_search = cfg.patience_s + cfg.rank_wait_s * (cfg.ranks - 1)  # rank 1
        _held_for(returning, longest_search + 0.5)
        assert returning.ctx.give_way is None  # the searching robot has given way by now
        _held_for(returning, cfg.patience_s + cfg.returning_wait_s + 0.2)
        assert returning.ctx.give_way == (2, 0)  # still bounded: no deadlock

    def test_searching_it_gives_way_by_its_rank(self):
        searching = self._agent(Phase.SEARCHING, returning_wait_s=8.0)
        _held_for(searching, searching.config.obstacles.patience_s + 0.2)  # rank 5: 2 s
        assert searching.ctx.give_way == (2, 0)

    def test_off_the_rank_alone_decides(self):
        returning = self._agent(Phase.RETURNING)  # off: the default
        _held_for(returning, returning.config.obstacles.patience_s + 0.2)
        assert returning.ctx.give_way == (2, 0)
