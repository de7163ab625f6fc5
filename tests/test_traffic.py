"""Traffic round the start cells: who gives way to whom, and what is not waited for."""

from agent_helpers import GEOMETRY, at, context, open_all

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.behaviours.explore_labyrinth import ExploreLabyrinth
from pathfinder.agent.config import AgentConfig, ObstacleConfig
from pathfinder.agent.motion import WheelTargets
from pathfinder.agent.step import Agent
from pathfinder.arena import Arena
from pathfinder.types import EdgeState, Heading

WALL = EdgeState.OCCUPIED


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


class TestNotWaitedForAgain:
    """An explorer waited, again and again, next to a robot that was home (it stands in its
    start cell for good) for the one cell behind it, and timed out with the target unseen."""

    def _held(self, times: int, **obstacles: object):  # type: ignore[no-untyped-def]
        # A corridor along y = 1, (0, 1) .. (8, 1) seen, (7, 0) a place to pass; the robot
        # at (8, 1) finds (9, 1) beyond it held.  The other field left: (0, 1)'s north side.
        config = AgentConfig(obstacles=ObstacleConfig(**obstacles))
        ctx = context(at((8, 1), Heading.E), size=(10, 3), config=config)
        gmap = ctx.map
        for x in range(9):
            gmap.visit((x, 1))
            gmap.set_connection((x, 1), Heading.E, EdgeState.FREE, 3)
            if x != 0:
                gmap.set_connection((x, 1), Heading.N, WALL, 3)
            gmap.set_connection((x, 1), Heading.S, EdgeState.FREE if x == 7 else WALL, 3)
        gmap.visit((7, 0))
        for side in (Heading.E, Heading.S, Heading.W):
            gmap.set_connection((7, 0), side, WALL, 3)
        ctx.elapsed = 100.0
        ctx.obstacle_at = 99.0
        for _ in range(times - 1):  # found there before, and lifted
            gmap.block((9, 1), until=ctx.elapsed, since=ctx.elapsed - 1.0)
            gmap.unblock((9, 1))
        # a block that lifts soon (within wait_near_s): worth waiting for, the first time
        gmap.block((9, 1), until=ctx.elapsed + config.obstacles.block_s, since=ctx.elapsed)
        return ctx, ExploreLabyrinth()

    def test_found_held_again_the_far_field_is_explored_instead(self):
        ctx, behaviour = self._held(times=2)
        behaviour.execute(ctx)
        assert ctx.give_way is None and behaviour.cells and behaviour.cells[-1] == (0, 1)

    def test_found_held_the_first_time_it_is_waited_for(self):
        ctx, behaviour = self._held(times=1)
        behaviour.execute(ctx)
        assert ctx.give_way == (9, 1) and not behaviour.cells  # makes room, then waits

    def test_off_any_block_that_lifts_soon_is_waited_for(self):
        ctx, behaviour = self._held(times=2, wait_near_times=0)
        behaviour.execute(ctx)
        assert ctx.give_way == (9, 1) and not behaviour.cells
