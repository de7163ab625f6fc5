"""The target's dead end with company: no second trip into it, and no jam at its exit.

On the default PathFinder lab the target is a one-cell dead end at the end of the long
corridor.  A robot whose proof was done drove back into it to start home, though CiberRato
had taken its return there already; and a robot sent by GiveWay to a place to pass, held
up on the way by a third, waited in the dead end's only exit while the robot inside
waited for it (docs/agent.md, eleventh round).
"""

from __future__ import annotations

import test_obstacles
from agent_helpers import at, context
from test_obstacles import _corridor_with_a_side

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.behaviours.explore_labyrinth import ExploreLabyrinth
from pathfinder.agent.behaviours.follow_path import FollowPath
from pathfinder.agent.behaviours.give_way import GiveWay
from pathfinder.agent.behaviours.return_home import ReturnHome
from pathfinder.agent.config import AgentConfig, ReturnFrom
from pathfinder.agent.planner import PathPurpose
from pathfinder.agent.proof import _fits
from pathfinder.types import EdgeState, Heading

WALL = EdgeState.OCCUPIED


def _config(**changes: object) -> AgentConfig:
    config = AgentConfig()
    behaviours = {k: v for k, v in changes.items() if k == "return_from"}
    obstacles = {k: v for k, v in changes.items() if k != "return_from"}
    return config.model_copy(
        update={
            "behaviours": config.behaviours.model_copy(update=behaviours),
            "obstacles": config.obstacles.model_copy(update=obstacles),
        }
    )


def _proven_outside_the_target(config: AgentConfig, *, credited: bool, company: bool):  # type: ignore[no-untyped-def]
    """The corridor along y = 1 from the start (0, 1) to the target (9, 1), a dead end;
    (7, 0) a place to pass.  The proof is complete with the robot at (8, 1)."""
    ctx, _explorer = test_obstacles.TestRoomMadeWhileWaiting()._back_to_the_target(make_room=False)
    ctx.map.unblock((9, 1))  # nothing stands at the target this time
    ctx.config = config
    ctx.return_credited, ctx.company = credited, company
    return ctx


class TestNoSecondTrip:
    def test_with_the_return_credited_and_company_it_goes_home_from_where_it_stands(self):
        ctx = _proven_outside_the_target(AgentConfig(), credited=True, company=True)
        ExploreLabyrinth().execute(ctx)
        assert ctx.phase is Phase.RETURNING
        assert any("not via the target" in line for line in ctx.log_lines)
        ReturnHome().execute(ctx)
        assert ctx.path_purpose is PathPurpose.HOME
        assert (9, 1) not in ctx.path and ctx.path[0] == (7, 1) and ctx.path[-1] == (0, 1)

    def test_alone_it_drives_back_to_the_target_first(self):
        # Single-robot runs stay exactly as they were (the default: with company only).
        ctx = _proven_outside_the_target(AgentConfig(), credited=True, company=False)
        ExploreLabyrinth().execute(ctx)
        assert ctx.phase is Phase.PROVING
        assert ctx.path_purpose is PathPurpose.TO_TARGET and ctx.path == [(9, 1)]

    def test_where_the_arena_never_credits_the_return_it_drives_back_to_the_target(self):
        # Our simulator and the serial link never set Observation.return_credited.
        ctx = _proven_outside_the_target(AgentConfig(), credited=False, company=True)
        ExploreLabyrinth().execute(ctx)
        assert ctx.path_purpose is PathPurpose.TO_TARGET

    def test_the_setting_chooses(self):
        always = _config(return_from=ReturnFrom.always)
        ctx = _proven_outside_the_target(always, credited=True, company=False)
        ExploreLabyrinth().execute(ctx)
        assert ctx.phase is Phase.RETURNING
        target = _config(return_from=ReturnFrom.target)
        ctx = _proven_outside_the_target(target, credited=True, company=True)
        ExploreLabyrinth().execute(ctx)
        assert ctx.path_purpose is PathPurpose.TO_TARGET

    def test_company_met_on_the_way_back_to_the_target_sends_it_home_from_there(self):
        # Alone when the proof ended, it set off back to the target; another robot seen on
        # the way gives it company, and the way back is dropped for the way home.
        ctx = _proven_outside_the_target(AgentConfig(), credited=True, company=False)
        ExploreLabyrinth().execute(ctx)
        assert ctx.path_purpose is PathPurpose.TO_TARGET
        follow = FollowPath()
        follow.execute(ctx)
        assert ctx.path_purpose is PathPurpose.TO_TARGET  # alone: on to the target
        ctx.company = True
        follow.execute(ctx)
        assert ctx.path_purpose is PathPurpose.NONE
        ExploreLabyrinth().execute(ctx)
        assert ctx.phase is Phase.RETURNING
        ReturnHome().execute(ctx)
        assert ctx.path_purpose is PathPurpose.HOME and (9, 1) not in ctx.path

    def test_the_time_budget_times_the_way_home_from_the_legs_end(self):
        # A leg from (8, 1) to (7, 0) and home from there, against the same leg, back to
        # the target and home from there: 4 cells more.  Given time for the first only, the
        # leg fits only when the robot goes home from where it ends.
        ctx = _proven_outside_the_target(AgentConfig(), credited=True, company=True)
        leg = ((8, 1), (7, 1), (7, 0))
        timer = ctx.timer
        direct = timer.route_s(leg, ctx.heading, known=False) + timer.route_s(
            ((7, 0), (7, 1), (6, 1), (5, 1), (4, 1), (3, 1), (2, 1), (1, 1), (0, 1)), Heading.S
        )
        limit = ctx.elapsed + direct + ctx.config.budget.margin_s + 0.5
        ctx.config = ctx.config.model_copy(
            update={"budget": ctx.config.budget.model_copy(update={"time_limit_s": limit})}
        )
        assert _fits(ctx, leg, None)
        ctx.company = False  # alone: back to the target first, which does not fit
        from pathfinder.agent.planner import path_between

        home = path_between(ctx.map, (9, 1), (0, 1))
        assert not _fits(ctx, leg, home)


def _junction(config: AgentConfig):  # type: ignore[no-untyped-def]
    """A corridor along y = 1 into the target's dead end (7, 1); the robot in its only exit,
    the junction (6, 1), with a place to pass on either side, (6, 0) and (6, 2)."""
    ctx = context(at((6, 1), Heading.E), size=(8, 3), start=(0, 1), config=config)
    gmap = ctx.map
    _corridor_with_a_side(gmap, 8, 6)
    gmap.set_connection((6, 1), Heading.N, EdgeState.FREE, 3)
    gmap.visit((6, 2))
    ctx.elapsed = 50.0
    ctx.block((7, 1))  # the robot at the target
    ctx.give_way = (7, 1)
    ctx.show_route([(7, 1)])
    return ctx


_ROUND = _config(pass_round=3)  # obstacles.pass_round is off by default (measured)


class TestHeldUpOnTheWayToAPlaceToPass:
    def test_it_backs_off_to_another_place_round_the_new_block(self):
        ctx = _junction(_ROUND)
        give_way = GiveWay()
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.BACKING
        first = give_way.detail
        taken = (6, 2) if first == "to (6, 2)" else (6, 0)
        # a third robot stands in that place: held up by it on the way
        ctx.block(taken)
        ctx.give_way = taken
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.BACKING
        assert give_way.detail == f"to {(6, 0) if taken == (6, 2) else (6, 2)}"

    def test_with_the_rule_off_it_waits_in_the_exit(self):
        ctx = _junction(AgentConfig())
        give_way = GiveWay()
        give_way.execute(ctx)
        taken = (6, 2) if give_way.detail == "to (6, 2)" else (6, 0)
        ctx.block(taken)
        ctx.give_way = taken
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.WAITING

    def test_with_no_other_place_it_waits_for_the_way_there_and_then_backs_off_on(self):
        # The only place to pass, (3, 0), is behind the robot that held it up at (5, 1).
        ctx = context(at((6, 1), Heading.E), size=(8, 3), start=(0, 1), config=_ROUND)
        _corridor_with_a_side(ctx.map, 8, 3)
        ctx.elapsed = 50.0
        ctx.block((7, 1))
        ctx.give_way = (7, 1)
        ctx.show_route([(7, 1)])
        give_way = GiveWay()
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.BACKING and give_way.detail == "to (3, 0)"
        ctx.block((5, 1))
        ctx.give_way = (5, 1)
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.WAITING
        ctx.elapsed += ctx.config.obstacles.give_way_wait_s + 1.0  # longer than a plain wait
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.WAITING  # the way there is still held
        ctx.map.unblock((5, 1))  # it moved off (seen empty, or the block's time was up)
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.BACKING and give_way.detail == "to (3, 0)"

    def test_with_no_place_to_pass_it_tries_again_however_often_the_cell_was_held(self):
        # The robot at the target: its only way out is the cell the other robot stands in.
        ctx = context(at((7, 1), Heading.W), size=(8, 3), start=(0, 1), config=_ROUND)
        _corridor_with_a_side(ctx.map, 8, 3)
        ctx.map.set_connection((7, 1), Heading.E, WALL, 3)
        ctx.block((6, 1))
        ctx.map.unblock((6, 1))
        ctx.block((6, 1))  # found held a second time: blocked 24 s
        ctx.give_way = (6, 1)
        give_way = GiveWay()
        give_way.execute(ctx)
        assert any("no place to pass" in line for line in ctx.log_lines)
        ctx.elapsed += ctx.config.obstacles.give_way_wait_s
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.IDLE and not ctx.map.is_blocked((6, 1))
