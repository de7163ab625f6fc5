"""The time budget (route estimates, a proof cut short) and the progress watchdog."""

from __future__ import annotations

import dataclasses
import itertools

import pytest
from agent_helpers import at, context, open_all, perception

from pathfinder.agent.behaviours.blackboard import Phase, ProofStatus
from pathfinder.agent.behaviours.explore_labyrinth import ExploreLabyrinth
from pathfinder.agent.behaviours.recover import Recover
from pathfinder.agent.config import AgentConfig, BudgetConfig, WatchdogConfig
from pathfinder.agent.planner import PathPurpose, prove_route
from pathfinder.agent.step import Agent
from pathfinder.agent.survey import FRONT, SIDE
from pathfinder.arena import Arena
from pathfinder.runtime.arbiter import budget_json
from pathfinder.types import EdgeState, Heading


def timer():
    return context(at((0, 0), Heading.N)).timer


class TestRouteTimer:
    def test_a_long_straight_costs_less_per_cell_than_a_short_one(self):
        t = timer()
        one, four = (
            t.route_s([(0, 0), (0, 1)], Heading.N),
            t.route_s([(0, 0), (0, 1), (0, 2), (0, 3), (0, 4)], Heading.N),
        )
        assert 0 < one < four < 4 * one  # driven in one go, not stop by stop

    def test_turns_cost_time_and_a_u_turn_more(self):
        t = timer()
        straight = t.route_s([(0, 0), (0, 1), (0, 2)], Heading.N)
        corner = t.route_s([(0, 0), (0, 1), (1, 1)], Heading.N)
        assert corner > straight
        facing_away = t.route_s([(0, 0), (0, 1), (0, 2)], Heading.S)
        facing_side = t.route_s([(0, 0), (0, 1), (0, 2)], Heading.E)
        assert facing_away > facing_side > straight

    def test_known_routes_are_timed_with_the_known_route_profile(self):
        """Home is driven at the known-route profile's speeds; a leg to explore is not."""
        route = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (1, 4)]
        t = timer()
        home, leg = t.route_s(route, Heading.N), t.route_s(route, Heading.N, known=False)
        assert home < 0.9 * leg
        off = AgentConfig().motion.known_route.model_copy(update={"enabled": False})
        motion = AgentConfig().motion.model_copy(update={"known_route": off})
        plain = context(at((0, 0), Heading.N), config=AgentConfig(motion=motion)).timer
        assert plain.route_s(route, Heading.N) == pytest.approx(leg)

    def test_a_known_staircase_is_timed_on_the_diagonal_it_is_driven_on(self):
        """Four corners a cell apart, left and right in turn: the way home takes them on
        the diagonal (RouteDriver), and the estimate follows the drive."""
        from test_motion import _staircase_drive

        route = [(0, 0), (0, 1), (0, 2), (1, 2), (1, 3), (2, 3), (2, 4), (2, 5)]
        arcs = AgentConfig(budget=BudgetConfig(estimate_factor=1.0))  # diagonals: off by default
        raw = arcs.model_copy(
            update={
                "motion": arcs.motion.model_copy(
                    update={
                        "known_route": arcs.motion.known_route.model_copy(
                            update={"diagonals": True}
                        )
                    }
                )
            }
        )
        on_diagonal = context(at((0, 0), Heading.N), config=raw).timer.route_s(route, Heading.N)
        on_arcs = context(at((0, 0), Heading.N), config=arcs).timer.route_s(route, Heading.N)
        assert on_diagonal < on_arcs
        _route, driven = _staircase_drive(True)
        assert on_diagonal == pytest.approx(len(driven) * 0.04, rel=0.05)

    def test_estimates_err_on_the_slow_side(self):
        route = [(0, 0), (0, 1), (0, 2)]
        cfg = AgentConfig(budget=BudgetConfig(estimate_factor=1.0))
        raw = context(at((0, 0), Heading.N), config=cfg).timer
        assert timer().route_s(route, Heading.N) == pytest.approx(
            raw.route_s(route, Heading.N) * BudgetConfig().estimate_factor
        )


def proving_context(limit: float | None, elapsed: float):
    """3x3, home (0, 0), target (2, 2).  Known: the 6-move way round the west; unknown:
    (2, 1)-(2, 0), which would make the 4-move east side open."""
    cfg = AgentConfig(budget=BudgetConfig(time_limit_s=limit))
    ctx = context(at((2, 2), Heading.S), phase=Phase.PROVING, config=cfg)
    gmap = ctx.map
    for cell in gmap.cells():
        gmap.visit(cell)
    known = [(2, 2), (1, 2), (0, 2), (0, 1), (1, 1), (1, 0), (0, 0)]
    for a, b in itertools.pairwise(known):
        gmap.set_connection(a, Heading.between(a, b), EdgeState.FREE, 3)
    gmap.set_connection((2, 2), Heading.S, EdgeState.FREE, 3)
    for cell, side in [
        ((0, 1), Heading.S),
        ((1, 2), Heading.S),
        ((1, 1), Heading.E),
    ]:
        gmap.set_connection(cell, side, EdgeState.OCCUPIED, 3)
    ctx.target_cell = (2, 2)
    ctx.elapsed = elapsed
    return ctx


class TestProofAndBudget:
    def test_with_time_to_spare_the_proof_goes_on(self):
        ctx = proving_context(limit=None, elapsed=50.0)
        b = ExploreLabyrinth()
        b.execute(ctx)
        assert ctx.proof is None
        # the explorer drives the proof's leg to (2, 1) itself
        assert b.state is ExploreLabyrinth.State.MOVING and b.cells == [(2, 2), (2, 1)]
        ctx = proving_context(limit=600.0, elapsed=50.0)  # a limit, but plenty of time
        b = ExploreLabyrinth()
        b.execute(ctx)
        assert ctx.proof is None and b.state is ExploreLabyrinth.State.MOVING

    def test_a_proof_leg_goes_on_once_the_cell_entered_needs_no_look(self):
        ctx = proving_context(limit=None, elapsed=50.0)
        b = ExploreLabyrinth()
        b.execute(ctx)
        assert b.cells == [(2, 2), (2, 1)]
        b.execute(ctx)  # (2, 1)'s south side is still unknown: the proof looks there
        assert b.cells == [(2, 2), (2, 1)]
        # read open on the way in: what a stop in (2, 1) would choose next is known now
        ctx.map.set_connection((2, 1), Heading.S, EdgeState.FREE, SIDE)
        b.execute(ctx)
        assert b.cells == [(2, 2), (2, 1), (2, 0)] and b.next_cell == (2, 0)

    def test_a_proof_completed_on_the_way_in_heads_back_to_the_target_from_there(self):
        ctx = proving_context(limit=None, elapsed=50.0)
        b = ExploreLabyrinth()
        b.execute(ctx)  # on the way to (2, 1)
        assert b.proof.ahead(ctx, (2, 1), Heading.S) is None  # (2, 1)'s south still unknown
        ctx.map.set_connection((2, 1), Heading.S, EdgeState.FREE, SIDE)
        ctx.map.set_connection((2, 0), Heading.W, EdgeState.FREE, SIDE)
        # the 4-move east side is known open now: proven, and the leg on is back to the target
        assert b.proof.ahead(ctx, (2, 1), Heading.S) == ((2, 1), (2, 2))

    def test_without_proof_on_the_move_followpath_drives_each_leg(self):
        ctx = proving_context(limit=None, elapsed=50.0)
        ctx.config = ctx.config.model_copy(
            update={
                "behaviours": ctx.config.behaviours.model_copy(update={"proof_on_the_move": False})
            }
        )
        ExploreLabyrinth().execute(ctx)
        assert ctx.path_purpose is PathPurpose.PROVE and ctx.path == [(2, 1)]

    def test_a_proof_that_would_not_leave_time_to_get_home_is_cut_short(self):
        ctx = proving_context(limit=60.0, elapsed=50.0)  # 10 s left: not enough for anything
        b = ExploreLabyrinth()
        b.execute(ctx)
        assert ctx.proof is ProofStatus.CUT_SHORT
        assert ctx.path_purpose is not PathPurpose.PROVE
        # and the robot, at the target, now starts the return by the known route
        b.execute(ctx)
        assert ctx.phase is Phase.RETURNING

    def test_a_route_proven_at_once_needs_no_proof(self):
        ctx = context(at((2, 2), Heading.S), phase=Phase.PROVING)
        open_all(ctx.map)
        ctx.target_cell = (2, 2)
        ExploreLabyrinth().execute(ctx)
        assert ctx.proof is ProofStatus.NOT_NEEDED and ctx.phase is Phase.RETURNING


def stuck_agent(stall_s: float = 5.0) -> Agent:
    cfg = AgentConfig(watchdog=WatchdogConfig(stall_s=stall_s))
    return Agent(cfg, Arena(3, 3, (0, 0), Heading.N))


class TestWatchdog:
    def test_no_progress_for_stall_s_raises_a_recovery_once(self):
        a = stuck_agent(stall_s=5.0)
        pose = at((0, 0), Heading.N)
        for n in range(400):  # 16 s standing still with nothing new to learn
            a.step(dataclasses.replace(perception(pose, (11.5, 11.5, 11.5)), t=n * 0.04))
            if a.ctx.recovering:
                break
        assert a.recoveries == 1 and a.ctx.recovering
        assert 5.0 <= n * 0.04 < 6.5

    def test_moving_into_new_cells_is_progress(self):
        a = stuck_agent(stall_s=1.0)
        cells = [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]
        t = 0.0
        for cell in cells:
            for _ in range(20):  # 0.8 s in each cell
                a.step(dataclasses.replace(perception(at(cell, Heading.N)), t=t))
                t += 0.04
        assert a.recoveries == 0

    def test_recover_stops_relocalises_squares_up_and_replans(self):
        ctx = context(at((1, 1), Heading.N))
        ctx.pose = dataclasses.replace(ctx.pose, theta=ctx.pose.theta + 0.4)
        ctx.set_path([(1, 2)], PathPurpose.HOME)
        ctx.recovering = True
        b = Recover()
        assert b.test(ctx)
        b.initialise(ctx)
        ctx.still_cycles = 1
        for _ in range(ctx.config.watchdog.settle_cycles):
            b.execute(ctx)
        assert b.state is Recover.State.SQUARING
        t = b.execute(ctx)
        assert t.left > 0 > t.right  # turning back onto the grid heading (north)
        ctx.pose = at((1, 1), Heading.N)
        b.execute(ctx)
        assert not ctx.recovering and ctx.path == []  # the path's owner plans again

    @staticmethod
    def _backing_off_a_wall_in_front(theta_off: float = 0.0):  # type: ignore[no-untyped-def]
        """A Recover settled and backing off the wall 9 cm in front of the robot."""
        ctx = context(at((1, 1), Heading.N), ir_cm=(20.0, 9.0, 20.0))
        ctx.pose = dataclasses.replace(ctx.pose, theta=ctx.pose.theta + theta_off)
        ctx.recovering = True
        b = Recover()
        b.initialise(ctx)
        ctx.still_cycles = 1
        for _ in range(ctx.config.watchdog.settle_cycles):
            b.execute(ctx)
        assert b.state is Recover.State.BACKING_OFF
        return ctx, b

    def test_recover_backs_off_a_wall_in_front(self):
        ctx, b = self._backing_off_a_wall_in_front()
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0

    def test_recover_held_still_while_backing_off_squares_up_after_a_while(self):
        # Another robot behind holds it at zero speed (the approach limit): backing off
        # never gets anywhere, and it used to stand "backing off" until the time ran out.
        ctx, b = self._backing_off_a_wall_in_front(theta_off=0.4)
        cycles = int(ctx.config.watchdog.backoff_max_s * 1000 / ctx.config.robot.cycle_ms) + 1
        for _ in range(cycles):  # ctx.speed stays 0: held still
            b.execute(ctx)
        assert b.state is Recover.State.SQUARING


@pytest.mark.parametrize("limit", [None, 30.0])
def test_budget_status_says_what_a_competitor_wants_to_know(limit):
    cfg = AgentConfig(budget=BudgetConfig(time_limit_s=limit))
    a = Agent(cfg, Arena(3, 3, (0, 0), Heading.N))
    a.step(dataclasses.replace(perception(at((0, 0), Heading.N)), t=0.0))
    a.step(dataclasses.replace(perception(at((0, 0), Heading.N)), t=4.0))
    status = budget_json(a.budget_status())  # as the arbiter message carries it
    assert status["elapsed_s"] == 4.0
    assert status["limit_s"] == limit
    assert status["left_s"] == (None if limit is None else 26.0)
    assert status["recoveries"] == 0 and status["proof"] is None


class TestGlancedWalls:
    def test_a_wall_only_glanced_at_is_looked_at_again_before_giving_up(self):
        """The only way on is a wall the moving looks decided: look at it, do not give up."""
        ctx = context(at((0, 0), Heading.N), size=(2, 1))
        gmap = ctx.map
        gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, SIDE)  # a glance
        b = ExploreLabyrinth()
        b.execute(ctx)
        assert ctx.phase is not Phase.EXHAUSTED
        assert b.state is ExploreLabyrinth.State.DISCOVERING and b.side is Heading.E
        # a front look confirms it: now, and only now, the search is over
        gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, FRONT)
        b.execute(ctx)
        b.execute(ctx)
        assert ctx.phase is Phase.EXHAUSTED

    def test_a_careful_proof_counts_glanced_walls_as_possibly_open(self):
        # 2x2, home (0, 0), target (1, 0): the way round is open, the direct side a wall
        def maze(direct_confidence: int):
            ctx = context(at((0, 0), Heading.N), size=(2, 2))
            for cell in ctx.map.cells():
                ctx.map.visit(cell)
            for cell, side in (((0, 0), Heading.N), ((0, 1), Heading.E), ((1, 1), Heading.S)):
                ctx.map.set_connection(cell, side, EdgeState.FREE, FRONT)
            ctx.map.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, direct_confidence)
            return ctx.map

        looked = maze(FRONT)
        assert prove_route(looked, [(1, 0)], doubt_below=FRONT).proven  # seen squarely: a wall
        glanced = maze(SIDE)
        assert prove_route(glanced, [(1, 0)]).proven  # the quick proof believes the glance
        careful = prove_route(glanced, [(1, 0)], doubt_below=FRONT)
        assert not careful.proven and careful.optimistic.moves == 1  # the careful one looks
