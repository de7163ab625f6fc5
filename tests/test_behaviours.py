"""Each behaviour's test and execute, on hand-built situations."""

import pytest
from agent_helpers import at, centre, context, open_all

from pathfinder.agent.behaviours.avoid_collision import AvoidCollision
from pathfinder.agent.behaviours.blackboard import Phase, ProofStatus
from pathfinder.agent.behaviours.correct_position import CorrectPosition
from pathfinder.agent.behaviours.explore_labyrinth import ExploreLabyrinth, dead_end_short_m
from pathfinder.agent.behaviours.follow_path import FollowPath
from pathfinder.agent.behaviours.return_home import ReturnHome
from pathfinder.agent.behaviours.stop_at_beacon_area import StopAtBeaconArea
from pathfinder.agent.behaviours.stop_at_starting_position import StopAtStartingPosition
from pathfinder.agent.config import AgentConfig, Strategy
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.motion import STOP
from pathfinder.agent.planner import PathPurpose
from pathfinder.agent.step import Agent
from pathfinder.agent.survey import FRONT, SIDE
from pathfinder.arena import Arena
from pathfinder.robots.ciberrato import ROBOT as CIBERRATO
from pathfinder.robots.mr32 import ROBOT as MR32
from pathfinder.types import EdgeState, Heading


class TestAvoidCollision:
    def test_quiet_with_room_around(self):
        assert not AvoidCollision().test(context(at((1, 1), Heading.N), ir_cm=(20, 11.5, 20)))

    def test_backs_off_a_front_wall(self):
        b = AvoidCollision()
        ctx = context(at((1, 1), Heading.N), ir_cm=(20, 10, 20))
        assert b.test(ctx)
        b.initialise(ctx)
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0

    def test_turns_away_from_the_nearer_side(self):
        b = AvoidCollision()
        side = AgentConfig().behaviours.avoid_side_cm
        ctx = context(at((1, 1), Heading.N), ir_cm=(side - 0.5, 40, 25))
        assert b.test(ctx)
        t = b.execute(ctx)
        assert t.left > t.right  # turning right, away from the left wall

    def test_held_behind_it_turns_towards_the_room_instead_of_backing(self):
        # A wall too close in front and another robot behind, within what the approach
        # limit stops for: backing would be held at zero for good.
        b = AvoidCollision()
        ctx = context(at((1, 1), Heading.N), ir_cm=(30, 4, 15))
        ctx.behind_cm = 14.0
        assert b.test(ctx)
        b.initialise(ctx)
        t = b.execute(ctx)
        assert t.left < 0 < t.right  # turning left, where there is more room
        assert "held behind" in b.detail
        ctx.behind_cm = 40.0  # far enough behind: backing off as before
        t = b.execute(ctx)
        assert t.left < 0 and t.right < 0

    def test_lets_go_only_with_a_margin(self):
        b = AvoidCollision()
        ctx = context(at((1, 1), Heading.N), ir_cm=(20, 10, 20))
        b.initialise(ctx)
        b.execute(ctx)
        assert b.test(context(at((1, 1), Heading.N), ir_cm=(20, 11, 20)))  # still within the margin
        b.terminate(ctx)
        assert not b.test(context(at((1, 1), Heading.N), ir_cm=(20, 11, 20)))


class TestStopAtBeaconArea:
    def test_black_in_the_start_cell_is_not_the_target(self):
        assert not StopAtBeaconArea().test(context(at((0, 0), Heading.E), black=True))

    def test_black_elsewhere_stops_and_switches_phase(self):
        b = StopAtBeaconArea()
        ctx = context(at((1, 0), Heading.E), black=True)
        assert b.test(ctx)
        assert b.execute(ctx) == STOP
        assert ctx.target_cell == (1, 0) and (1, 0) in ctx.map.targets
        assert ctx.phase is Phase.SEARCHING  # not until the robot stands still
        ctx.still_cycles = 1
        b.execute(ctx)
        assert ctx.phase is Phase.PROVING

    def test_the_paper_strategy_returns_at_once(self):
        b = StopAtBeaconArea()
        ctx = context(
            at((1, 0), Heading.E), black=True, config=AgentConfig(strategy=Strategy.paper)
        )
        ctx.still_cycles = 3
        b.execute(ctx)
        assert ctx.phase is Phase.RETURNING

    def test_uses_the_cell_under_the_line_sensors(self):
        b = StopAtBeaconArea()
        # the body is still in (0,0), 3 cm before the boundary; the sensors,
        # 6 cm ahead, are already over (1,0)
        ctx = context(at((0, 0), Heading.E, dx=0.195), black=True)
        assert b.test(ctx)
        b.execute(ctx)
        assert ctx.target_cell == (1, 0)

    def test_only_while_searching(self):
        assert not StopAtBeaconArea().test(
            context(at((1, 0), Heading.E), black=True, phase=Phase.RETURNING)
        )


class TestStopAtStartingPosition:
    def test_stops_at_the_start_centre_on_the_way_home(self):
        b = StopAtStartingPosition()
        ctx = context(at((0, 0), Heading.S, dy=0.004), phase=Phase.RETURNING)
        assert b.test(ctx)
        ctx.still_cycles = ctx.config.behaviours.home_settle_cycles  # on it, and still
        assert b.execute(ctx) == STOP
        assert ctx.phase is Phase.HOME

    def test_not_while_searching_or_off_centre(self):
        assert not StopAtStartingPosition().test(context(at((0, 0), Heading.N)))
        assert not StopAtStartingPosition().test(
            context(at((0, 0), Heading.N, dy=0.15), phase=Phase.RETURNING)
        )


class TestFollowPath:
    def test_needs_a_path(self):
        ctx = context(at((0, 0), Heading.N))
        assert not FollowPath().test(ctx)
        ctx.set_path([(0, 1)], PathPurpose.PROVE)
        assert FollowPath().test(ctx)

    def test_skips_collinear_waypoints(self):
        b = FollowPath()
        ctx = context(at((0, 0), Heading.N), size=(3, 3))
        open_all(ctx.map)
        ctx.set_path([(0, 1), (0, 2), (1, 2)], PathPurpose.PROVE)
        b.initialise(ctx)
        b.execute(ctx)
        # one straight to (0,2) and its corner there: no point (so no stop) at (0,1)
        assert b.state is FollowPath.State.DRIVING
        assert b.driver is not None
        assert b.driver.points == [ctx.centre((0, 0)), ctx.centre((0, 2)), ctx.centre((1, 2))]
        assert b.shown == "(0, 0)→(1, 2)"  # what the dashboard says about it

    def test_a_dropped_path_is_logged_in_the_frame_every_other_log_uses(self):
        # A start-frame map (CiberRato's): the log said "(19, 6)… next to (21, 7)" where
        # every other line of the run said (7, 0).
        b = FollowPath()
        ctx = context(at((2, 2), Heading.N), size=(5, 5), start=(2, 2))
        ctx.map = GridMap(5, 5, (2, 2), extent=(3, 3))
        open_all(ctx.map)
        ctx.set_path([(4, 4), (4, 3)], PathPurpose.HOME)
        b.initialise(ctx)
        b.execute(ctx)
        dropped = [line for line in ctx.log_lines if "does not start next to" in line]
        assert dropped == [
            "FollowPath: path [(2, 2), (2, 1)]… does not start next to (0, 0); dropped"
        ]
        assert ctx.path == []

    def test_entering_cells_pops_them_off_the_path(self):
        b = FollowPath()
        ctx = context(at((0, 0), Heading.N), size=(3, 3))
        open_all(ctx.map)
        ctx.set_path([(0, 1), (0, 2), (1, 2)], PathPurpose.PROVE)
        b.initialise(ctx)
        b.execute(ctx)
        for cell, left in (((0, 1), [(0, 2), (1, 2)]), ((0, 2), [(1, 2)])):
            ctx.pose = at(cell, Heading.N)
            b.execute(ctx)
            assert ctx.path == left
        assert b.state is FollowPath.State.DRIVING  # the same route: no new start

    def test_a_u_turn_ends_the_route_there(self):
        b = FollowPath()
        ctx = context(at((0, 0), Heading.N), size=(3, 3))
        open_all(ctx.map)
        ctx.set_path([(0, 1), (0, 0), (1, 0)], PathPurpose.PROVE)
        b.initialise(ctx)
        b.execute(ctx)
        assert b.driver is not None and b.driver.goal == ctx.centre((0, 1))

    @pytest.mark.parametrize(
        ("purpose", "cruise"), [(PathPurpose.HOME, 100.0), (PathPurpose.PROVE, 90.0)]
    )
    def test_a_known_route_runs_at_the_known_route_cruise(
        self, purpose: PathPurpose, cruise: float
    ):
        """Home and back to the target every cell is mapped: full speed, not exploring's."""
        b = FollowPath()
        ctx = context(at((0, 0), Heading.N), size=(1, 6))
        open_all(ctx.map)
        ctx.speed = 0.5  # rolling along the corridor already
        ctx.set_path([(0, 1), (0, 2), (0, 3), (0, 4), (0, 5)], purpose)
        b.initialise(ctx)
        t = b.execute(ctx)
        assert (t.left + t.right) / 2 == pytest.approx(cruise, abs=0.5)

    def test_drops_a_blocked_path(self):
        b = FollowPath()
        ctx = context(at((0, 0), Heading.N))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED)
        ctx.set_path([(0, 1)], PathPurpose.PROVE)
        b.initialise(ctx)
        assert b.execute(ctx) == STOP
        assert ctx.path == []

    def test_drives_towards_the_next_waypoint(self):
        b = FollowPath()
        ctx = context(at((0, 0), Heading.N))
        open_all(ctx.map)
        ctx.set_path([(0, 1)], PathPurpose.PROVE)
        b.initialise(ctx)
        t = b.execute(ctx)
        assert t.left > 0 and t.right > 0


class TestReturnHome:
    def test_always_ready_and_routes_from_the_target(self):
        b = ReturnHome()
        ctx = context(at((2, 2), Heading.N), phase=Phase.RETURNING)
        open_all(ctx.map)
        ctx.target_cell = (2, 2)
        assert b.test(ctx)
        assert b.execute(ctx) == STOP
        assert ctx.path[-1] == (0, 0) and len(ctx.path) == 4

    def test_route_starts_at_the_target_when_stopped_short_of_it(self):
        b = ReturnHome()
        ctx = context(at((1, 2), Heading.E, dx=0.19), phase=Phase.RETURNING)
        open_all(ctx.map)
        ctx.target_cell = (2, 2)
        b.execute(ctx)
        assert ctx.path[0] == (2, 2) and ctx.path[-1] == (0, 0)

    def test_away_from_the_target_the_route_starts_where_the_robot_is(self):
        # A real-simulator run (the laptop stalling) was moved off its route on the way
        # home; every cycle ReturnHome routed it from the target again, FollowPath dropped
        # that route ("does not start next to"), and the robot stood there to the timeout.
        b = ReturnHome()
        ctx = context(at((0, 2), Heading.S), phase=Phase.RETURNING)
        open_all(ctx.map)
        ctx.target_cell = (2, 2)
        b.state = ReturnHome.State.NO_WAY_HOME  # the last try, from here, found nothing
        b.execute(ctx)
        assert ctx.path == [(0, 1), (0, 0)]


class TestCorrectPosition:
    def test_acts_only_at_rest_and_more_than_5cm_off(self):
        b = CorrectPosition()
        ctx = context(at((1, 1), Heading.N, dx=0.06))
        assert not b.test(ctx)  # moving: no
        ctx.resting_cycles = 3
        assert not b.test(ctx)  # turning on the spot (another behaviour's turn): no
        ctx.still_cycles = 3
        assert b.test(ctx)
        near = context(at((1, 1), Heading.N, dx=0.04))
        near.still_cycles = near.resting_cycles = 3
        assert not b.test(near)

    def test_corrects_once_per_cell_visit(self):
        b = CorrectPosition()
        ctx = context(at((1, 1), Heading.N, dy=-0.07))
        ctx.still_cycles = 3
        b.initialise(ctx)
        ctx.pose = at((1, 1), Heading.N, dy=-0.06)  # the walls still say 6 cm off after it
        b.state = CorrectPosition.State.SQUARING
        b.execute(ctx)
        assert b.state is CorrectPosition.State.IDLE
        assert not b.test(ctx)  # not again in this cell: back and forth would not help
        b.terminate(ctx)  # losing control does not forget it either
        assert not b.test(ctx)
        ctx.pose = at((1, 2), Heading.N, dy=-0.07)
        assert b.test(ctx)  # a new cell: yes

    def test_drives_back_to_the_centre_then_squares_up(self):
        b = CorrectPosition()
        ctx = context(at((1, 1), Heading.N, dy=-0.07))
        ctx.still_cycles = 3
        b.initialise(ctx)
        t = b.execute(ctx)
        assert t.left > 0 and t.right > 0  # the centre is straight ahead
        ctx.pose = at((1, 1), Heading.N)
        assert b.execute(ctx) == STOP
        assert b.state is CorrectPosition.State.IDLE


class TestExploreLabyrinth:
    def test_discovers_an_unknown_side_of_the_current_cell(self):
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N))
        assert b.test(ctx)
        b.execute(ctx)
        assert (
            b.state is ExploreLabyrinth.State.DISCOVERING and b.side is Heading.N
        )  # straight ahead first

    def test_discovering_turns_to_face_the_side(self):
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED)
        b.execute(ctx)
        assert b.side is Heading.E
        t = b.execute(ctx)
        assert t.left > 0 > t.right  # turning right, to the east

    def test_the_start_cells_only_way_out_is_taken_without_a_look(self):
        # Placed in a corner, the robot looked ahead and saw a wall: the start cell's last
        # unknown side must be its way out.  A quarter turn and a stop to look there would
        # decide nothing, so the robot sets off through it at once.
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, FRONT)
        t = b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.MOVING and b.next_cell == (1, 0)
        assert t.left > 0 > t.right  # turning right, to set off east
        assert ctx.map.connection((0, 0), Heading.E) is EdgeState.UNDEFINED  # nothing assumed
        # a look on the way still decides: a wall read there drops the route at once
        ctx.map.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, FRONT)
        assert b.execute(ctx) == STOP
        assert b.state is ExploreLabyrinth.State.FINDING

    def test_a_way_out_behind_a_glanced_wall_is_still_looked_at(self):
        # A wall only glanced at (or anywhere but in the start cell) proves nothing.
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, SIDE)
        b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.DISCOVERING and b.side is Heading.E
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N), start=(1, 1))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, FRONT)
        b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.DISCOVERING and b.side is Heading.E

    def test_a_side_sensor_looks_at_a_side_without_turning(self):
        # The CiberRato robot has sensors at ±90° and 180°: a stop sees every side.  A turn
        # to face one would cost time and change which way "straight on" is.
        config = CIBERRATO.agent_config(AgentConfig())
        b = ExploreLabyrinth()
        # front, left, right, back: the right sensor sees a wall 9 cm off, nothing else
        ctx = context(at((0, 0), Heading.N), config=config, ir_cm=(70.0, 70.0, 9.0, 70.0))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED)
        b.execute(ctx)
        assert b.side is Heading.E
        survey = config.survey
        for _ in range((survey.look_cycles + 1) * survey.max_front_looks):
            assert b.execute(ctx) == STOP  # standing still, looking with the right sensor
        # settled by what the right sensor read (the front one sees 70 cm: it would say open)
        assert ctx.map.connection((0, 0), Heading.E) is EdgeState.OCCUPIED

    @pytest.mark.parametrize("past_sides", [False, True])
    def test_drives_on_past_side_walls_its_side_sensors_will_read(self, past_sides):
        # Heading north into (1, 1): its far side is seen open and (1, 2) is new, but its
        # side walls can only be read from inside it.  Stopped there, the explorer would
        # go straight on anyway; with ``explore_past_sides`` it does so without stopping.
        config = AgentConfig()
        config = config.model_copy(
            update={
                "behaviours": config.behaviours.model_copy(
                    update={"explore_past_sides": past_sides}
                )
            }
        )
        b = ExploreLabyrinth()
        ctx = context(at((1, 0), Heading.N), size=(3, 4), start=(1, 0), config=config)
        for side in Heading:
            state = EdgeState.FREE if side is Heading.N else EdgeState.OCCUPIED
            ctx.map.set_connection((1, 0), side, state, 3)
        b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.MOVING and b.next_cell == (1, 1)
        ctx.map.set_connection((1, 1), Heading.N, EdgeState.FREE, 2)  # the approach look
        ctx.pose = at((1, 1), Heading.N, dy=-0.12)
        b.execute(ctx)
        assert b.next_cell == ((1, 2) if past_sides else (1, 1))

    def test_stops_short_of_a_dead_end_centre(self):
        # (1, 1)'s three other sides are seen shut on the approach: its floor is seen from
        # 10 cm short of its centre, and there it turns round.
        b = ExploreLabyrinth()
        ctx = context(at((1, 0), Heading.N), start=(1, 0))
        for side in Heading:
            state = EdgeState.FREE if side is Heading.N else EdgeState.OCCUPIED
            ctx.map.set_connection((1, 0), side, state, 3)
        b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.MOVING and b.next_cell == (1, 1)
        for side in (Heading.W, Heading.N, Heading.E):
            ctx.map.set_connection((1, 1), side, EdgeState.OCCUPIED, 2)
        ctx.pose = at((1, 1), Heading.N, dy=-0.3)
        b.execute(ctx)
        assert b.route is not None and b.next_cell == (1, 1)
        x, y = centre((1, 1))
        assert b.route.goal == pytest.approx((x, y - 0.1))

    def test_drives_on_to_the_frontier_when_nothing_new_is_next_to_the_cell_ahead(self):
        # Into (0, 1): shut to the north, and east of it (1, 1) is known but not all round.
        # Stopped in (0, 1) it would head for (1, 1): it turns there on the move instead.
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N), size=(3, 2))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.FREE, 3)
        ctx.map.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 3)
        ctx.map.visit((1, 1))
        b.execute(ctx)
        assert b.next_cell == (0, 1)
        ctx.map.set_connection((0, 1), Heading.N, EdgeState.OCCUPIED, 2)
        ctx.map.set_connection((0, 1), Heading.E, EdgeState.FREE, 1)
        ctx.pose = at((0, 1), Heading.N, dy=-0.35)
        b.execute(ctx)
        assert b.cells == [(0, 0), (0, 1), (1, 1)] and b.next_cell == (1, 1)
        assert b.direction is Heading.E and b.state is ExploreLabyrinth.State.MOVING

    def test_a_route_to_the_frontier_runs_with_the_known_route_profile_up_to_its_end(self):
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.E), size=(5, 1))
        for x in range(4):
            ctx.map.visit((x, 0))
            ctx.map.set_connection((x, 0), Heading.E, EdgeState.FREE, 3)
        for x in range(1, 4):
            for side in (Heading.N, Heading.S):
                ctx.map.set_connection((x, 0), side, EdgeState.OCCUPIED, 3)
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, 3)
        b.execute(ctx)  # to (4, 0), the only field with anything unknown
        assert b.cells == [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)]
        assert b._motion(ctx) is ctx.known_motion  # the cells on the way are all mapped
        ctx.pose = at((2, 0), Heading.E)
        assert b._motion(ctx) is ctx.known_motion
        ctx.pose = at((3, 0), Heading.E, dx=-0.1)  # here it reads (4, 0)'s sides: exploring
        assert b._motion(ctx) is ctx.motion

    def test_moves_into_an_unvisited_open_neighbour(self):
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N))
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.FREE)
        ctx.map.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED)
        b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.MOVING and b.next_cell == (0, 1)

    @staticmethod
    def _corridor():
        """A 3 × 1 corridor: (0, 0) and (1, 0) known, (2, 0) the nearest unexplored field."""
        ctx = context(at((0, 0), Heading.N), size=(3, 1))
        ctx.map.set_connection((0, 0), Heading.E, EdgeState.FREE)
        ctx.map.visit((1, 0))
        ctx.map.set_connection((1, 0), Heading.E, EdgeState.FREE)
        return ctx

    def test_drives_itself_to_the_nearest_unexplored_field(self):
        # It drives the route itself (not FollowPath), so that at its end it can drive on.
        b = ExploreLabyrinth()
        ctx = self._corridor()
        b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.MOVING
        assert b.cells == [(0, 0), (1, 0), (2, 0)] and b.next_cell == (2, 0)
        assert not ctx.path_to_follow and not FollowPath().test(ctx)

    def test_the_route_it_drives_itself_is_shown_as_the_way_ahead(self):
        # The dashboard draws shown_path(): the one way ahead, here the explorer's own.
        b = ExploreLabyrinth()
        ctx = self._corridor()
        b.execute(ctx)
        assert ctx.shown_path() == ([(1, 0), (2, 0)], PathPurpose.EXPLORE)
        ctx.pose = at((1, 0), Heading.E)  # on the way: the cells behind it are dropped
        b.execute(ctx)
        assert ctx.shown_path() == ([(2, 0)], PathPurpose.EXPLORE)
        b.terminate(ctx)  # a reflex took over: no way ahead to show
        assert ctx.shown_path() == ([], PathPurpose.NONE)

    def test_a_route_that_a_look_shuts_is_dropped(self):
        b = ExploreLabyrinth()
        ctx = self._corridor()
        b.execute(ctx)
        ctx.map.set_connection((1, 0), Heading.E, EdgeState.OCCUPIED, 2)
        assert b.execute(ctx) == STOP
        assert b.state is ExploreLabyrinth.State.FINDING and b.route is None

    def test_gives_up_when_everything_is_explored(self):
        b = ExploreLabyrinth()
        ctx = context(at((0, 0), Heading.N), size=(1, 1))
        b.execute(ctx)
        assert ctx.phase is Phase.EXHAUSTED and not b.test(ctx)

    def test_proving_looks_only_at_the_optimistic_route(self):
        b = ExploreLabyrinth()
        # 2x2: target (1,0); known detour via the top; the direct wall (0,0)|(1,0) unknown
        ctx = context(at((1, 0), Heading.W), size=(2, 2), phase=Phase.PROVING)
        m = ctx.map
        for cell in m.cells():
            m.visit(cell)
        m.set_connection((0, 0), Heading.N, EdgeState.FREE)
        m.set_connection((0, 1), Heading.E, EdgeState.FREE)
        m.set_connection((1, 1), Heading.S, EdgeState.FREE)
        ctx.target_cell = (1, 0)
        b.execute(ctx)
        assert b.state is ExploreLabyrinth.State.DISCOVERING and b.side is Heading.W

    def test_a_glance_that_shuts_the_target_off_is_looked_at_again(self):
        b = ExploreLabyrinth()
        # 2x1, target (1,0): the only wall between it and the start was glanced at on the
        # move (confidence 1) as a wall, a map the robot's own drive contradicts
        ctx = context(at((1, 0), Heading.E), size=(2, 1), phase=Phase.PROVING)
        ctx.map.visit((0, 0))
        ctx.map.visit((1, 0))
        ctx.map.set_connection((1, 0), Heading.W, EdgeState.OCCUPIED, 1)
        ctx.target_cell = (1, 0)
        b.execute(ctx)  # no crash: it turns to look at that wall squarely
        assert b.state is ExploreLabyrinth.State.DISCOVERING and b.side is Heading.W

    def test_a_map_that_shuts_the_target_off_for_sure_explores_on(self):
        b = ExploreLabyrinth()
        ctx = context(at((1, 0), Heading.E), size=(2, 2), phase=Phase.PROVING)
        m = ctx.map
        m.visit((0, 0))
        m.visit((1, 0))
        m.set_connection((1, 0), Heading.W, EdgeState.OCCUPIED, 3)
        m.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, 3)
        m.set_connection((1, 0), Heading.N, EdgeState.FREE, 3)
        ctx.target_cell = (1, 0)
        b.execute(ctx)
        assert ctx.path == [(1, 1)]  # on to the unexplored cell, not a crash
        assert any("shuts the start off" in line for line in ctx.log_lines)

    def test_a_proof_whose_route_was_cut_since_proves_again(self):
        b = ExploreLabyrinth()
        ctx = context(at((1, 0), Heading.W), size=(2, 2), phase=Phase.PROVING)
        m = ctx.map
        for cell in m.cells():
            m.visit(cell)
        ctx.target_cell = (1, 0)
        ctx.proof = ProofStatus.COMPLETE  # proven over the direct wall, since seen as a wall
        m.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 1)
        m.set_connection((0, 0), Heading.N, EdgeState.FREE, 3)
        b.execute(ctx)  # at the target, but no known route home: no crash, no return
        assert ctx.phase is Phase.PROVING and ctx.proof is None
        assert any("proving again" in line for line in ctx.log_lines)

    def test_proven_route_starts_the_return_at_the_target(self):
        b = ExploreLabyrinth()
        ctx = context(at((1, 0), Heading.W), size=(2, 1), phase=Phase.PROVING)
        ctx.map.set_connection((0, 0), Heading.E, EdgeState.FREE)
        ctx.map.visit((1, 0))
        ctx.target_cell = (1, 0)
        b.execute(ctx)
        assert ctx.phase is Phase.RETURNING


@pytest.mark.parametrize(
    "cls",
    [
        AvoidCollision,
        StopAtBeaconArea,
        StopAtStartingPosition,
        FollowPath,
        ReturnHome,
        CorrectPosition,
        ExploreLabyrinth,
    ],
)
def test_reset_returns_to_a_fresh_state(cls):
    b = cls()
    initial = b.state
    assert initial is cls.initial and isinstance(initial, cls.State)
    b.state, b.detail = list(cls.State)[-1], "something"
    b.reset()
    assert b.state is initial and b.detail == ""


def test_a_pose_outside_the_arena_still_names_a_cell_of_the_map():
    """Odometry can drift past the outer wall; behaviours must not ask for a cell not there."""
    ctx = context(at((2, 2), Heading.N, dx=0.40, dy=0.40))  # beyond the 3x3 map's corner
    assert ctx.cell == (2, 2)
    ExploreLabyrinth().execute(ctx)  # plans from the nearest cell instead of failing


@pytest.mark.parametrize("robot", [CIBERRATO, MR32], ids=lambda r: r.name)
def test_a_dead_end_is_entered_far_enough_for_its_target_to_be_seen(robot) -> None:
    # The explorer stops short of a dead end's centre, but its ground sensors must still
    # be well inside the target area there: CiberRato's target sensor, at the robot's
    # centre, fires only within 11 cm of the disc's centre, so the 10 cm an MR32 stops
    # short would leave a centimetre for the pose's error (a robot 12 cm short saw no
    # target and reported "target not found").
    config = robot.agent_config(AgentConfig())
    ctx = Agent(config, Arena.start_frame(5, 2, Heading.E, robot.arena)).ctx
    seen_within = robot.arena.area_size_m / 2 + config.robot.ground_sensor_forward_m
    short = dead_end_short_m(ctx)
    assert 0 <= short <= seen_within - config.behaviours.explore_dead_end_floor_m
    if robot is MR32:  # its black squares are seen from 23 cm: the full 10 cm is kept
        assert short == config.behaviours.explore_dead_end_m
