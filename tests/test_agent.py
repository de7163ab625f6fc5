"""The agent step: pose offsets in flight, the trail of cells, and the run's counters."""

from __future__ import annotations

import dataclasses

import pytest
from agent_helpers import at, centre, perception

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.config import AgentConfig, LocaliserConfig
from pathfinder.agent.step import Agent
from pathfinder.arena import Arena
from pathfinder.config import ArenaConfig
from pathfinder.types import Heading, Pose

NO_LOCALISER = AgentConfig(localiser=LocaliserConfig(enabled=False))


def agent(config: AgentConfig = NO_LOCALISER, **arena: object) -> Agent:
    return Agent(config, Arena(3, 3, (0, 0), Heading.N, **arena))  # type: ignore[arg-type]


def seen(pose: Pose, offset_seq: int = 0, t: float = 0.0):
    return dataclasses.replace(perception(pose, t=t), offset_seq=offset_seq)


def test_the_origin_is_the_start_cell_centre_facing_the_start_heading():
    a = Agent(NO_LOCALISER, Arena(4, 2, (3, 1), Heading.W, ArenaConfig(cell_m=0.5)))
    assert a.origin == Pose(1.75, 0.75, Heading.W.angle)
    assert a.map.width == 4 and a.map.start == (3, 1) and a.trail == [(3, 1)]


def test_an_offset_applies_until_the_filter_has_it():
    a = agent()
    offset = Pose(0.01, 0.0, 0.0)
    a.ctx.report_offset(offset.compose(a.ctx.pose))  # as CorrectPosition would
    first = a.step(seen(at((0, 0), Heading.N)))
    assert len(first.offsets) == 1 and first.offsets[0].x == pytest.approx(offset.x)
    # the filter has not applied it yet (offset_seq 0): the agent adds it itself
    a.step(seen(at((0, 0), Heading.N), offset_seq=0))
    assert a.ctx.pose.x == pytest.approx(centre((0, 0))[0] + 0.01)
    # the filter's perceptions now include it (offset_seq 1): not applied twice
    a.step(seen(at((0, 0), Heading.N, dx=0.01), offset_seq=1))
    assert a.ctx.pose.x == pytest.approx(centre((0, 0))[0] + 0.01)


def test_a_rebase_forgets_offsets_in_flight():
    a = agent()
    a.ctx.report_offset(Pose(0.01, 0.0, 0.0).compose(a.ctx.pose))
    a.step(seen(at((0, 0), Heading.N)))
    a.rebase()
    a.step(seen(at((0, 0), Heading.N), offset_seq=0))
    assert a.ctx.pose.x == pytest.approx(centre((0, 0))[0])


def test_a_cell_is_entered_only_well_inside_it():
    a = agent()
    margin = NO_LOCALISER.tracking.enter_margin_m
    half = a.arena.geometry.cell_m / 2
    a.step(seen(at((0, 1), Heading.N, dy=-(half - margin) - 0.005)))  # just over the line
    assert a.trail == [(0, 0)] and a.explore_cells == 0
    a.step(seen(at((0, 1), Heading.N)))
    assert a.trail == [(0, 0), (0, 1)] and a.explore_cells == 1
    assert a.map.cell_state((0, 1)).value == "free"
    a.step(seen(at((0, 1), Heading.N, dy=0.01)))  # still in it: no second entry
    assert a.trail == [(0, 0), (0, 1)] and a.explore_cells == 1


def test_cells_count_for_the_phase_they_are_entered_in():
    a = agent()
    a.ctx.target_cell = (2, 2)
    a.ctx.phase = Phase.PROVING
    a.step(seen(at((0, 1), Heading.N)))
    assert (a.explore_cells, a.prove_cells) == (0, 1)


def test_the_return_trail_starts_at_the_target_when_the_phase_turns():
    a = agent()
    a.ctx.target_cell = (1, 0)
    a.ctx.phase = Phase.RETURNING
    a._phase_changed(Phase.PROVING, t=12.5)
    assert a.return_trail == [(1, 0)] and a.found_target_at is None  # found while searching only
    a.step(seen(at((0, 1), Heading.N)))
    assert a.return_trail == [(1, 0), (0, 1)] and a.return_cells == 1


def test_finding_the_target_stamps_the_time():
    a = agent()
    a.ctx.target_cell = (2, 2)
    a.ctx.phase = Phase.PROVING
    a._phase_changed(Phase.SEARCHING, t=7.0)
    assert a.found_target_at == 7.0


def test_standing_still_is_counted_and_moving_resets_it():
    a = agent()
    pose = at((0, 0), Heading.N)
    for _ in range(3):
        a.step(seen(pose))
    assert a.ctx.still_cycles == 3 and a.ctx.resting_cycles == 3  # the first: nothing before it
    a.step(seen(at((0, 0), Heading.N, dy=0.01)))
    assert a.ctx.still_cycles == 0 and a.ctx.resting_cycles == 0


def test_a_connection_driven_through_is_open_as_surely_as_a_front_look():
    """A glance that later reads a wall there (from afar, askew) must not shut the way back.

    Only a front look can still say otherwise (the pose was wrong, pushed through a wall).
    """
    from pathfinder.agent.survey import APPROACH, FRONT
    from pathfinder.types import EdgeState

    a = agent()
    a.map.set_connection((0, 0), Heading.N, EdgeState.FREE, 1)
    a.step(seen(at((0, 0), Heading.N)))
    a.step(seen(at((0, 1), Heading.N), t=1.0))
    assert a.trail[-2:] == [(0, 0), (0, 1)]
    assert a.map.confidence((0, 0), Heading.N) == FRONT
    assert not a.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, APPROACH)
    assert a.map.connection((0, 0), Heading.N) is EdgeState.FREE
    assert a.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, FRONT)
