"""Obstacles that are not walls: seen, kept out of the map, slowed for, waited for, given way to."""

import pytest
from agent_helpers import CELL, GEOMETRY, at, context, open_all, perception

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.behaviours.explore_labyrinth import ExploreLabyrinth
from pathfinder.agent.behaviours.give_way import GiveWay
from pathfinder.agent.behaviours.return_home import ReturnHome
from pathfinder.agent.behaviours.stop_at_starting_position import StopAtStartingPosition
from pathfinder.agent.config import AgentConfig, ObstacleConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.motion import WheelTargets
from pathfinder.agent.obstacles import ObstacleWatch
from pathfinder.agent.planner import path_home, prove_route
from pathfinder.agent.proof import RouteProof
from pathfinder.agent.step import Agent
from pathfinder.agent.survey import FRONT, Surveyor
from pathfinder.arena import Arena
from pathfinder.config import RobotConfig
from pathfinder.robots.ciberrato import ROBOT as CIBERRATO
from pathfinder.types import EdgeState, Heading, Pose


def _corridor(length: int = 5) -> GridMap:
    """A one-cell corridor, west to east, every cell visited and its way open."""
    gmap = GridMap(length, 1, (0, 0))
    open_all(gmap)
    return gmap


class TestBlockedCells:
    def test_a_blocked_cell_is_no_way_but_no_wall(self):
        gmap = _corridor()
        assert gmap.block((2, 0), until=10.0)
        assert not gmap.passable((1, 0), Heading.E)
        assert gmap.connection((1, 0), Heading.E) is EdgeState.FREE  # the wall map is untouched
        assert path_home(gmap, (4, 0)) is None
        assert gmap.cell_json((2, 0))["blocked"] == {"since": 10.0, "until": 10.0}

    def test_the_proof_counts_walls_only(self):
        gmap = _corridor()
        gmap.block((2, 0), until=10.0)
        assert prove_route(gmap, [(4, 0)]).proven  # the obstacle does not lengthen the route

    def test_blocks_lift_when_their_time_is_up(self):
        gmap = _corridor()
        gmap.block((2, 0), until=10.0)
        version = gmap.version
        assert not gmap.expire_blocks(9.9)
        assert gmap.expire_blocks(10.0)
        assert gmap.passable((1, 0), Heading.E) and gmap.version > version
        assert "blocked" not in gmap.cell_json((2, 0))


class TestObstacleWatch:
    def _watch(self) -> ObstacleWatch:
        return ObstacleWatch(ObstacleConfig(), GEOMETRY, RobotConfig().ir_sensors)

    def test_a_known_open_corridor_lets_the_beam_run_far(self):
        gmap = _corridor()
        watch = self._watch()
        front = [s.name for s in watch.sensors].index("front")
        assert watch.free_range_m(gmap, at((0, 0), Heading.E), front) > 0.8

    def test_something_nearer_than_any_wall_is_an_obstacle(self):
        gmap = _corridor()
        watch = self._watch()
        pose = at((0, 0), Heading.E)
        readings = (70.0, 20.0, 70.0)  # left, front, right: 20 cm ahead in an open corridor
        watch.update(gmap, pose, readings)
        watch.update(gmap, pose, readings)  # two cycles in a row: not a noise spike
        assert watch.ahead_cm == 20.0
        assert [s.cell for s in watch.sightings] == [(1, 0)]

    def test_a_wall_where_the_map_allows_one_is_not(self):
        gmap = GridMap(3, 1, (0, 0))
        open_all(gmap)
        gmap.set_connection((0, 0), Heading.E, EdgeState.UNDEFINED, 3)
        watch = self._watch()
        pose = at((0, 0), Heading.E)
        for _ in range(2):
            watch.update(gmap, pose, (70.0, 11.5, 70.0))  # the unknown side may be a wall
        assert watch.sightings == [] and watch.ahead_cm is None

    def test_something_pressed_against_the_robot_stands_in_the_next_cell(self):
        # 4 cm ahead of a robot 3 cm past its cell's centre: the beam's end is still in the
        # robot's own cell, but what it met (another robot) stands mostly in the next one
        # (with obstacles.pressed_next_door; off by default, the robot's own cell).
        gmap = _corridor()
        pose = at((1, 0), Heading.E, dx=0.03)
        for on, cell in ((True, (2, 0)), (False, (1, 0))):
            watch = ObstacleWatch(
                ObstacleConfig(pressed_next_door=on), GEOMETRY, RobotConfig().ir_sensors
            )
            for _ in range(2):
                watch.update(gmap, pose, (70.0, 4.0, 70.0))
            assert [s.cell for s in watch.sightings] == [cell]

    def _coming(self, on: bool, x: int, step_m: float, ranges: tuple[float, ...]) -> list:
        """A robot in cell (x, 0) driving east at ``step_m`` a cycle; (1, 0) E not yet seen."""
        gmap = GridMap(3, 1, (0, 0))
        open_all(gmap)
        gmap.set_connection((1, 0), Heading.E, EdgeState.UNDEFINED, 3)
        config = ObstacleConfig(coming_cm=3.0 if on else 0.0)
        watch = ObstacleWatch(config, GEOMETRY, RobotConfig().ir_sensors)
        seen = []
        for k, cm in enumerate(ranges):
            watch.update(gmap, at((x, 0), Heading.E, dx=k * step_m), (70.0, cm, 70.0))
            seen.append(watch.coming_cm)
            assert watch.ahead_cm is None  # nothing the margins above call an obstacle
        return seen

    def test_something_coming_the_other_way_is_ahead_though_a_wall_could_stand_there(self):
        # Standing at the centre of (1, 0), its east side not yet seen 12 cm ahead: another
        # robot beyond it reads like the wall that may stand there, nearer each cycle.
        # Closing over two cycles with the robot still, it is coming (obstacles.coming_cm)
        # and the approach limit has it.
        ranges = (44.0, 38.0, 32.0, 26.0, 20.0)
        assert self._coming(True, 1, 0.0, ranges) == [None, None, None, 26.0, 20.0]
        assert self._coming(False, 1, 0.0, ranges) == [None] * 5

    def test_a_wall_driven_at_is_not_coming(self):
        # From (0, 0) at 5 cm a cycle towards (1, 0) E: the range falls by what the robot
        # drives (up to closing_share more: noise), as a wall's does
        assert self._coming(True, 0, 0.05, (44.0, 39.0, 34.0, 28.0, 24.0)) == [None] * 5
        # nor is a range that jumps about (far CiberRato readings are coarse) coming
        assert self._coming(True, 1, 0.0, (44.0, 30.0, 37.0, 29.0, 40.0)) == [None] * 5

    def test_one_spike_is_not_a_sighting(self):
        gmap = _corridor()
        watch = self._watch()
        pose = at((0, 0), Heading.E)
        watch.update(gmap, pose, (70.0, 70.0, 70.0))
        watch.update(gmap, pose, (70.0, 15.0, 70.0))
        assert watch.sightings == []


class TestSurveyKeepsObstaclesOutOfTheMap:
    def _surveyor(self, config: AgentConfig) -> Surveyor:
        return Surveyor(
            config.survey,
            GEOMETRY,
            config.robot.ir_sensors,
            (config.ir.min_range_cm, config.filter.ir_max_cm),
            config.obstacles,
        )

    def test_a_stopped_look_between_wall_and_opening_decides_nothing(self):
        config = AgentConfig()
        gmap = GridMap(3, 1, (0, 0))
        surveyor = self._surveyor(config)
        wall_cm = 11.5
        assert not surveyor._front_look(gmap, (0, 0), Heading.E, 22.0, wall_cm)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.UNDEFINED
        assert surveyor.obstacle_looks == 1
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, wall_cm)  # a real wall
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED

    def test_a_wall_seen_open_later_is_open(self):
        config = AgentConfig()
        gmap = GridMap(3, 1, (0, 0))
        gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, FRONT)
        surveyor = self._surveyor(config)
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 70.0, 11.5)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.FREE
        # and the robot standing there again cannot close it
        assert not surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)

    def test_a_wall_read_just_before_an_obstacle_is_taken_back(self):
        config = AgentConfig()
        gmap = GridMap(3, 1, (0, 0))
        surveyor = self._surveyor(config)
        surveyor.now = 1.0
        assert surveyor._wall(gmap, (0, 0), Heading.E, 2)  # a moving look's wall verdict
        surveyor.now = 1.3
        x, y = GEOMETRY.centre((1, 0))
        assert surveyor.obstacle_seen(gmap, [(x - 0.1, y)])  # the thing, nearer now
        assert gmap.connection((0, 0), Heading.E) is EdgeState.UNDEFINED
        assert not surveyor._wall(gmap, (0, 0), Heading.E, 2)  # nor written while it is near

    def test_without_obstacles_the_survey_is_unchanged(self):
        config = AgentConfig(obstacles=ObstacleConfig(enabled=False))
        gmap = GridMap(3, 1, (0, 0))
        surveyor = self._surveyor(config)
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 22.0, 11.5)  # the old threshold
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED


class TestWallsReadWithCompanyNear:
    """A robot standing just beyond a side reads like its wall: such walls stay in doubt."""

    def _surveyor(self, config: AgentConfig) -> Surveyor:
        return TestSurveyKeepsObstaclesOutOfTheMap._surveyor(self, config)  # type: ignore[arg-type]

    def _company_two_cells_on(self) -> tuple[AgentConfig, GridMap, Surveyor, float]:
        """Another robot seen two cells east at 1 s; the surveyor's clock at 3 s."""
        config = AgentConfig()
        gmap = GridMap(4, 1, (0, 0))
        surveyor = self._surveyor(config)
        surveyor.now = 1.0
        x, y = GEOMETRY.centre((2, 0))
        surveyor.obstacle_seen(gmap, [(x + 0.1, y)])
        surveyor.now = 3.0  # no longer a suspect (a moment ago, a cell away)
        return config, gmap, surveyor, y

    def test_a_wall_read_with_company_near_is_doubted_until_a_later_look(self):
        config, gmap, surveyor, y = self._company_two_cells_on()  # a wall read now...
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED
        assert gmap.doubtful((0, 0), Heading.E, 0)  # ...but in doubt: maybe that robot
        assert gmap.passable((0, 0), Heading.E, optimistic=True)  # a proof looks again
        assert not gmap.passable((0, 0), Heading.E)  # driving treats it as the wall it reads
        surveyor.now = 3.0 + config.obstacles.suspect_s / 2
        surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)  # the same look: too soon
        assert gmap.doubted((0, 0), Heading.E)
        surveyor.now = 3.0 + config.obstacles.doubt_s / 2
        surveyor.obstacle_seen(gmap, [(0.5 * CELL + 0.3, y)])  # something beyond it just now
        surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)  # can't tell
        assert gmap.doubted((0, 0), Heading.E)
        surveyor.now = 3.0 + config.obstacles.doubt_s
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)  # still there: a wall
        assert not gmap.doubted((0, 0), Heading.E)

    def test_a_doubted_wall_looked_at_again_from_the_centre_with_nothing_near_is_confirmed(self):
        # The explorer would settle it as the wall after its undecided looks all the same,
        # a second later each time a proof looks at it.
        config, gmap, surveyor, _ = self._company_two_cells_on()
        surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)
        assert gmap.doubted((0, 0), Heading.E)
        surveyor.now = 3.0 + config.obstacles.suspect_s  # a later look, nothing near now
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)
        assert not gmap.doubted((0, 0), Heading.E)

    def test_a_confirmed_doubt_redraws_both_cells_of_its_wall(self):
        # The map's JSON lists a doubted line in both cells; the dashboard's delta must
        # carry both when the doubt goes, or one side stays drawn as doubted.
        gmap = GridMap(3, 1, (0, 0))
        gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 3)
        gmap.doubt((0, 0), Heading.E, since=1.0)
        assert gmap.cell_json((1, 0))["doubted"] == ["W"]
        gmap.changed.clear()
        assert gmap.confirm((0, 0), Heading.E)
        assert gmap.changed == {(0, 0), (1, 0)}
        assert "doubted" not in gmap.cell_json((1, 0))

    def test_alone_a_wall_is_not_doubted(self):
        gmap = GridMap(4, 1, (0, 0))
        surveyor = self._surveyor(AgentConfig())
        surveyor.now = 3.0
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)
        assert not gmap.doubtful((0, 0), Heading.E, 0)

    def test_a_glanced_wall_a_look_from_the_centre_sees_an_obstacle_behind_is_unknown(self):
        config = AgentConfig()
        gmap = GridMap(4, 1, (0, 0))
        surveyor = self._surveyor(config)
        surveyor.obstacle_seen(gmap, [GEOMETRY.centre((3, 0))])  # company, far off
        gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 2)  # glanced on the move
        surveyor.now = 30.0
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 22.0, 11.5)  # a robot beyond
        assert gmap.connection((0, 0), Heading.E) is EdgeState.UNDEFINED


class TestABeamThroughAGlancedWall:
    """Another robot waiting just beyond a side reads exactly like its wall to a glance; a
    robot that then turns there (on the spot, on an arc) never looks squarely again."""

    def _turned_at_centre(self, company: bool, reading_cm: float) -> GridMap:
        config = AgentConfig()
        gmap = GridMap(4, 1, (0, 0))
        surveyor = TestSurveyKeepsObstaclesOutOfTheMap._surveyor(self, config)  # type: ignore[arg-type]
        if company:
            surveyor.obstacle_seen(gmap, [GEOMETRY.centre((3, 0))])  # met long ago, far off
        gmap.set_connection((1, 0), Heading.E, EdgeState.OCCUPIED, 1)  # glanced on the move
        surveyor.now = 60.0
        centre = at((1, 0), Heading.E)
        turning = type(centre)(centre.x, centre.y, centre.theta + 0.3)  # askew: no look
        p = perception(turning, (reading_cm,) * 3)
        surveyor.observe(gmap, p, turning, still_cycles=0)
        return gmap

    def test_with_company_a_beam_running_clearly_through_it_makes_it_unknown(self):
        gmap = self._turned_at_centre(company=True, reading_cm=60.0)
        assert gmap.connection((1, 0), Heading.E) is EdgeState.UNDEFINED

    def test_a_beam_that_reads_the_wall_keeps_it(self):
        gmap = self._turned_at_centre(company=True, reading_cm=13.0)
        assert gmap.connection((1, 0), Heading.E) is EdgeState.OCCUPIED

    def test_alone_nothing_changes(self):
        gmap = self._turned_at_centre(company=False, reading_cm=60.0)
        assert gmap.connection((1, 0), Heading.E) is EdgeState.OCCUPIED


class TestGovernor:
    def _agent(self, **obstacles: object) -> Agent:
        config = AgentConfig(obstacles=ObstacleConfig(**obstacles))
        agent = Agent(config, Arena(5, 1, (0, 0), Heading.E, GEOMETRY))
        open_all(agent.map)
        return agent

    def test_approach_slows_and_stops_short(self):
        agent = self._agent()
        stop = agent.config.obstacles.stop_cm
        agent.ctx.ahead_cm = 40.0
        slowed = agent._govern(WheelTargets(90.0, 90.0), 0.0)
        assert 0 < slowed.left < 90.0 and slowed.left == slowed.right
        agent.ctx.ahead_cm = stop
        assert agent._govern(WheelTargets(90.0, 90.0), 0.0) == WheelTargets(0.0, 0.0)

    def test_nothing_ahead_changes_nothing(self):
        agent = self._agent()
        assert agent._govern(WheelTargets(90.0, 80.0), 0.0) == WheelTargets(90.0, 80.0)

    def test_held_up_past_patience_blocks_the_cell_and_asks_to_give_way(self):
        agent = self._agent(rank=4, ranks=5, patience_s=1.0, rank_wait_s=1.0)  # waits 1 + 1 s
        agent.ctx.pose = at((1, 0), Heading.E)
        agent.ctx.ahead_cm = 5.0
        for i in range(40):  # 1.6 s of 40 ms cycles: not yet
            agent._govern(WheelTargets(50.0, 50.0), i * 0.04)
        assert agent.ctx.give_way is None
        for i in range(40, 60):
            agent._govern(WheelTargets(50.0, 50.0), i * 0.04)
        assert agent.ctx.give_way == (2, 0) and agent.map.is_blocked((2, 0))

    def test_a_higher_rank_waits_longer(self):
        assert self._agent(rank=1)._patience_s > self._agent(rank=2)._patience_s


class TestTouchedAgainAndAgain:
    """A robot that rubbed a post (or pushed another) on the same line again and again,
    backing off a little each time, stayed pinned for minutes: 323 collisions in one run."""

    def _spells(self, agent: Agent, touches: int, again_after: float) -> list[float]:
        """How long (s) the agent acts on each touch, touched again this long after each
        spell ends."""
        from dataclasses import replace

        ctx = agent.ctx
        quiet = perception(at((1, 0), Heading.E))
        touch = replace(quiet, observation=replace(quiet.observation, collision=True))
        spells: list[float] = []
        since: float | None = None
        next_touch, t = 1.0, 0.0
        while len(spells) < touches:
            ctx.elapsed, ctx.ahead_cm = t, None
            agent._bumped(touch if abs(t - next_touch) < 1e-9 else quiet, ctx)
            if ctx.ahead_cm == 0.0 and since is None:
                since = t
            elif ctx.ahead_cm is None and since is not None:
                spells.append(round(t - since, 2))
                since, next_touch = None, round(t + again_after, 2)
            t = round(t + 0.05, 2)
        return spells

    def test_a_touch_again_soon_holds_twice_as_long_up_to_a_bound(self):
        agent = Agent(AgentConfig(), Arena(5, 1, (0, 0), Heading.E, GEOMETRY))
        cfg = agent.config.obstacles
        hold = cfg.bump_hold_s
        spells = self._spells(agent, 6, again_after=0.5)
        assert spells[:3] == [
            pytest.approx(hold + 0.05),
            pytest.approx(2 * hold + 0.05),
            pytest.approx(4 * hold + 0.05),
        ]
        assert spells[-1] == pytest.approx(cfg.bump_hold_max_s + 0.05)  # and no longer

    def test_a_touch_after_a_quiet_spell_starts_over(self):
        agent = Agent(AgentConfig(), Arena(5, 1, (0, 0), Heading.E, GEOMETRY))
        cfg = agent.config.obstacles
        spells = self._spells(agent, 3, again_after=cfg.bump_repeat_s + 1.0)
        assert spells == [pytest.approx(cfg.bump_hold_s + 0.05)] * 3


class TestBlockedNotClosed:
    def test_the_way_home_blocked_by_an_obstacle_is_waited_for(self):
        ctx = context(at((4, 0), Heading.W), size=(5, 1), phase=Phase.RETURNING)
        open_all(ctx.map)
        ctx.target_cell = (4, 0)
        ctx.block((2, 0))
        behaviour = ReturnHome()
        behaviour.execute(ctx)
        assert behaviour.state is not ReturnHome.State.NO_WAY_HOME
        ctx.map.expire_blocks(ctx.elapsed + ctx.config.obstacles.block_s)
        behaviour.execute(ctx)
        assert behaviour.state is ReturnHome.State.ROUTED

    def test_head_on_in_a_corridor_backs_off_to_the_nearest_place_to_pass(self):
        # A corridor along y = 1 with one side cell (1, 0) below it: the place to pass.
        ctx = context(at((3, 1), Heading.E), size=(5, 2))
        gmap = ctx.map
        _corridor_with_a_side(gmap, 5, side=1)
        ctx.block((4, 1))
        ctx.give_way = (4, 1)
        ctx.show_route([(4, 1)])
        behaviour = GiveWay()
        assert behaviour.test(ctx)
        behaviour.execute(ctx)
        assert behaviour.state is GiveWay.State.BACKING
        assert behaviour.detail == f"to {gmap.report((1, 0))}"
        # there, it waits, then lifts the block so the robot tries its way again
        behaviour._wait(ctx)
        ctx.elapsed += ctx.config.obstacles.give_way_wait_s
        behaviour.execute(ctx)
        assert behaviour.state is GiveWay.State.IDLE and not gmap.is_blocked((4, 1))

    def test_with_a_way_round_it_does_not_back_off(self):
        ctx = context(at((0, 0), Heading.E), size=(3, 3))
        open_all(ctx.map)
        ctx.block((1, 0))
        ctx.give_way = (1, 0)
        ctx.path = [(1, 0), (2, 0)]
        behaviour = GiveWay()
        behaviour.execute(ctx)
        assert behaviour.state is GiveWay.State.IDLE  # the path's owner re-plans round it

    def test_held_up_again_where_it_went_round_it_makes_room(self):
        # Two robots head-on that both see a way round would re-plan into each other for
        # ever: held up by the same cell from the same place, the second time it backs off.
        ctx = context(at((0, 0), Heading.E), size=(3, 3))
        open_all(ctx.map)
        ctx.path = [(1, 0), (2, 0)]
        behaviour = GiveWay()
        ctx.block((1, 0))
        ctx.give_way = (1, 0)
        behaviour.execute(ctx)
        assert behaviour.state is GiveWay.State.IDLE
        ctx.give_way = (1, 0)
        behaviour.execute(ctx)
        assert behaviour.state is not GiveWay.State.IDLE  # backing off (or waiting)

    def test_what_stands_there_try_after_try_is_avoided_longer_each_time(self):
        # A robot that is home stays in its start cell for good (both simulators): each new
        # block of the same cell lasts longer, up to block_max_s, and is never a wall.
        ctx = context(at((0, 0), Heading.E), size=(5, 1))
        open_all(ctx.map)
        cfg = ctx.config.obstacles
        lengths = []
        for _ in range(6):
            ctx.block((2, 0))
            until = ctx.map.blocked[(2, 0)]
            lengths.append(until - ctx.elapsed)
            ctx.elapsed = until
            ctx.map.expire_blocks(ctx.elapsed)
        assert lengths[:3] == [cfg.block_s, 2 * cfg.block_s, 4 * cfg.block_s]
        assert max(lengths) == cfg.block_max_s
        assert ctx.map.connection((1, 0), Heading.E) is EdgeState.FREE

    def test_giving_way_keeps_a_repeated_block(self):
        ctx = context(at((0, 0), Heading.E), size=(5, 1))
        open_all(ctx.map)
        ctx.block((2, 0))
        ctx.map.unblock((2, 0))
        ctx.block((2, 0))  # found held a second time
        behaviour = GiveWay()
        behaviour.blocked = (2, 0)
        behaviour._done(ctx)
        assert ctx.map.is_blocked((2, 0))


class TestABlockSeenEmpty:
    """A block stands for something seen there: seen empty, it lifts at once."""

    def _watch(self) -> ObstacleWatch:
        return ObstacleWatch(ObstacleConfig(), GEOMETRY, RobotConfig().ir_sensors)

    def _looks(self, readings: tuple[float, float, float], cycles: int) -> list[list]:
        gmap = _corridor()
        gmap.block((2, 0), until=100.0)
        watch = self._watch()
        pose = at((1, 0), Heading.E)
        return [watch.seen_clear(gmap, pose, readings, readings, 0.05) for _ in range(cycles)]

    def test_a_blocked_cell_the_beam_sees_empty_is_clear(self):
        cycles = ObstacleConfig().clear_cycles
        seen = self._looks((70.0, 70.0, 70.0), cycles)
        assert seen[:-1] == [[]] * (cycles - 1)  # a glimpse is not enough
        assert seen[-1] == [(2, 0)]

    def test_something_standing_in_it_keeps_the_block(self):
        # a robot at the blocked cell's centre: its near side half a cell off, 21 cm
        assert self._looks((70.0, 21.0, 70.0), 10) == [[]] * 10

    def test_the_agent_tries_the_cell_again_at_once(self):
        agent = Agent(AgentConfig(), Arena(5, 1, (1, 0), Heading.E, GEOMETRY))
        open_all(agent.map)
        agent.map.block((2, 0), until=100.0)
        pose = at((1, 0), Heading.E)
        logs = []
        for k in range(2 * ObstacleConfig().clear_cycles + 2):  # standing, then looking
            logs += agent.step(perception(pose, t=0.05 * k)).logs
        assert not agent.map.is_blocked((2, 0))  # 100 s before its time
        assert "obstacles: (2, 0) is clear now; tried again" in logs

    def test_a_proof_does_not_look_at_a_side_an_obstacle_stands_behind(self):
        # The optimistic route home runs through a blocked cell: a look at the side into
        # it sees the obstacle and decides nothing, so the proof looks elsewhere (it looked
        # there once a second for 100 s, until the run's time was up).
        ctx = context(at((1, 1), Heading.E), size=(3, 2), phase=Phase.PROVING)
        open_all(ctx.map)
        ctx.map.set_connection((1, 1), Heading.S, EdgeState.UNDEFINED, 3)
        ctx.map.set_connection((0, 1), Heading.E, EdgeState.OCCUPIED, 3)
        ctx.map.set_connection((1, 1), Heading.E, EdgeState.OCCUPIED, 3)
        ctx.target_cell = (1, 1)
        ctx.block((1, 0))
        assert RouteProof().step(ctx) is not Heading.S


class TestClosedByWallsOnly:
    """'Target not found' only when walls close every way, not a robot standing still."""

    def _shut_off(self, company: bool):  # type: ignore[no-untyped-def]
        # 3 x 1: the robot has seen (0, 0) and (1, 0); the only way on, (1, 0) E, read as a
        # wall from the centre (a robot waiting just beyond it reads exactly like one).
        ctx = context(at((1, 0), Heading.E), size=(3, 1))
        gmap = ctx.map
        gmap.visit((0, 0))
        gmap.visit((1, 0))
        gmap.set_connection((0, 0), Heading.E, EdgeState.FREE, 3)
        gmap.set_connection((1, 0), Heading.E, EdgeState.OCCUPIED, FRONT)
        for cell in ((0, 0), (1, 0)):
            gmap.set_connection(cell, Heading.N, EdgeState.OCCUPIED, FRONT)
            gmap.set_connection(cell, Heading.S, EdgeState.OCCUPIED, FRONT)
        ctx.elapsed = 100.0
        if company:
            ctx.obstacle_at = 60.0
        behaviour = ExploreLabyrinth()
        behaviour.execute(ctx)
        return ctx, behaviour

    def test_alone_walls_all_round_end_the_search(self):
        ctx, _ = self._shut_off(company=False)
        assert ctx.phase is Phase.EXHAUSTED

    def test_with_company_the_wall_that_shuts_the_rest_off_is_looked_at_again(self):
        ctx, behaviour = self._shut_off(company=True)
        assert ctx.phase is Phase.SEARCHING
        assert behaviour.state is ExploreLabyrinth.State.DISCOVERING
        assert behaviour.side is Heading.E and ctx.map.doubted((1, 0), Heading.E)
        # the look reads the wall again, nothing seen near since: a wall, and only then
        # is the target "not found"
        ctx.map.confirm((1, 0), Heading.E)
        behaviour.state = ExploreLabyrinth.State.FINDING
        behaviour.execute(ctx)
        assert ctx.phase is Phase.EXHAUSTED

    def test_waiting_for_a_long_block_with_nothing_else_to_do_is_bounded(self):
        # The only way on is held by something found there again and again (blocked for
        # 96 s): with nothing else left, the robot tries it again after block_s.
        ctx = context(at((0, 0), Heading.E), size=(3, 1))
        gmap = ctx.map
        gmap.visit((0, 0))
        gmap.set_connection((0, 0), Heading.E, EdgeState.FREE, 3)
        gmap.block((1, 0), until=96.0, since=0.0)
        behaviour = ExploreLabyrinth()
        cfg = ctx.config.obstacles
        ctx.elapsed = cfg.block_s - 0.1
        behaviour.execute(ctx)
        assert gmap.is_blocked((1, 0)) and behaviour.detail == "waiting for an obstacle to move"
        ctx.elapsed = cfg.block_s
        behaviour.execute(ctx)
        assert not gmap.is_blocked((1, 0)) and ctx.phase is Phase.SEARCHING


class TestALookFromOffTheCentre:
    """A wall read from a robot standing short of the centre is the wall, not something beyond."""

    @pytest.mark.parametrize("off_m", [0.0, 0.08])
    def test_a_wall_read_from_short_of_the_centre_is_a_wall(self, off_m):
        # The real simulator: a robot shut in a one-cell dead end, standing 7 cm short of
        # its centre, read the walls as "an obstacle beyond" (16 cm, not 9 as from the centre)
        # and came back to look at them again and again.
        config = CIBERRATO.agent_config(AgentConfig())
        reading = 10.25 + off_m * 100.0  # the right sensor, at the east wall
        ctx = context(
            at((0, 0), Heading.N, dx=-off_m), config=config, ir_cm=(70.0, 70.0, reading, 70.0)
        )
        ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED)
        ctx.obstacle_at = 1.0
        b = ExploreLabyrinth()
        b.execute(ctx)
        assert b.side is Heading.E
        survey = config.survey
        for _ in range((survey.look_cycles + 1) * survey.max_front_looks):
            b.execute(ctx)
        assert ctx.map.connection((0, 0), Heading.E) is EdgeState.OCCUPIED
        assert not ctx.map.is_blocked((1, 0))


class TestWaitedForWhenNear:
    """A block on the nearest way on is waited for when everything else is far away."""

    def _held(self, lifts_in: float, far: int = 0, before: int = 0, **obstacles: object):  # type: ignore[no-untyped-def]
        # A corridor along y = 1, (0, 1) .. (8, 1) seen, (7, 0) a place to pass; the robot
        # at (8, 1) finds (9, 1) beyond it held (a robot at the target, in a dead end),
        # found held ``before`` times already.
        # The only other field left to explore: (far, 1)'s north side, unknown.
        config = AgentConfig(obstacles=ObstacleConfig(**obstacles))
        ctx = context(at((8, 1), Heading.E), size=(10, 3), config=config)
        gmap = ctx.map
        for x in range(9):
            gmap.visit((x, 1))
            gmap.set_connection((x, 1), Heading.E, EdgeState.FREE, 3)
            if x != far:
                gmap.set_connection((x, 1), Heading.N, EdgeState.OCCUPIED, 3)
            gmap.set_connection((x, 1), Heading.S, EdgeState.FREE if x == 7 else WALL, 3)
        gmap.visit((7, 0))
        for side in (Heading.E, Heading.S, Heading.W):
            gmap.set_connection((7, 0), side, WALL, 3)
        ctx.elapsed = 100.0
        ctx.obstacle_at = 99.0
        for _ in range(before):  # found there before, and lifted
            gmap.block((9, 1), until=ctx.elapsed, since=ctx.elapsed - 1.0)
            gmap.unblock((9, 1))
        gmap.block((9, 1), until=ctx.elapsed + lifts_in, since=ctx.elapsed)
        return ctx, ExploreLabyrinth()

    def test_the_far_end_is_not_explored_while_the_near_block_lifts_soon(self):
        ctx, behaviour = self._held(lifts_in=ctx_block_s())
        behaviour.execute(ctx)
        # it makes room first (GiveWay backs off to the place to pass) ...
        assert ctx.give_way == (9, 1) and not ctx.path
        assert behaviour.state is ExploreLabyrinth.State.FINDING
        ctx.give_way = None
        # ... and, back at it, waits there rather than driving to the far end
        ctx.pose = at((7, 0), Heading.N)
        behaviour.execute(ctx)
        assert ctx.give_way is None and behaviour.detail == "waiting for an obstacle to move"
        assert behaviour.state is ExploreLabyrinth.State.FINDING and not behaviour.cells
        # once the block lifts, the nearest way on is (9, 1) again
        ctx.map.expire_blocks(ctx.elapsed + ctx_block_s())
        behaviour.execute(ctx)
        assert behaviour.cells and behaviour.cells[-1] == (9, 1)

    def test_a_field_nearly_as_near_is_explored_instead(self):
        ctx, behaviour = self._held(lifts_in=ctx_block_s(), far=6)
        behaviour.execute(ctx)
        assert ctx.give_way is None and behaviour.cells and behaviour.cells[-1] == (6, 1)

    def test_a_block_found_again_and_again_is_not_waited_for(self):
        ctx, behaviour = self._held(lifts_in=ctx_block_s() * 4)
        behaviour.execute(ctx)
        assert ctx.give_way is None and behaviour.cells and behaviour.cells[-1] == (0, 1)

    def test_found_held_again_it_is_not_waited_for_even_if_it_lifts_soon(self):
        # An explorer waited, again and again, next to a robot that was home (it stands in
        # its start cell for good) for the one cell behind it, and timed out with the
        # target unseen (obstacles.wait_near_times).
        ctx, behaviour = self._held(lifts_in=ctx_block_s(), before=1)
        behaviour.execute(ctx)
        assert ctx.give_way is None and behaviour.cells and behaviour.cells[-1] == (0, 1)

    def test_with_wait_near_times_off_any_block_that_lifts_soon_is_waited_for(self):
        ctx, behaviour = self._held(lifts_in=ctx_block_s(), before=1, wait_near_times=0)
        behaviour.execute(ctx)
        assert ctx.give_way == (9, 1) and not behaviour.cells


WALL = EdgeState.OCCUPIED


def ctx_block_s() -> float:
    return ObstacleConfig().block_s


class TestHomeIsAWayOut:
    """A robot home stands in its start cell for good: one shut in behind it is let out."""

    def _home(self) -> tuple[object, StopAtStartingPosition]:
        # A corridor along y = 1, home at (1, 1); (0, 1) west of it is a pocket whose only
        # way out is the start cell; (2, 0) below the corridor is a place to pass.
        ctx = context(at((1, 1), Heading.W), size=(4, 2), start=(1, 1), phase=Phase.RETURNING)
        _corridor_with_a_side(ctx.map, 4, side=2)
        ctx.still_cycles = 3
        return ctx, StopAtStartingPosition()

    def test_alone_at_home_it_finishes(self):
        ctx, behaviour = self._home()
        assert behaviour.test(ctx)
        behaviour.execute(ctx)
        assert ctx.phase is Phase.HOME

    def test_something_in_the_pocket_behind_home_is_let_out_first(self):
        ctx, behaviour = self._home()
        ctx.sighted = ((0, 1),)
        assert not behaviour.test(ctx)  # not done yet: room is made first
        assert ctx.give_way == (0, 1) and ctx.map.is_blocked((0, 1))
        assert ctx.phase is Phase.RETURNING
        assert not behaviour.test(ctx) and behaviour.yields == 1  # one request, not one a cycle
        give_way = GiveWay()
        assert give_way.test(ctx)
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.BACKING  # home is where it is: it backs off
        assert give_way.detail == f"to {ctx.map.report((2, 0))}"

    def test_room_being_made_is_not_taken_back_once_the_thing_is_out_of_sight(self):
        # The real simulator, three robots: robot 1 back home saw robot 2 in the pocket
        # behind it and began to make room; 0.35 s later, robot 2 out of its beams, it
        # finished there, and robot 2 was shut in until its time ran out.
        ctx, behaviour = self._home()
        ctx.obstacle_at = 12.0  # it had met the other robots on its way
        ctx.elapsed = 20.0
        ctx.sighted = ((0, 1),)
        assert not behaviour.test(ctx) and ctx.give_way == (0, 1)
        ctx.give_way, ctx.sighted = None, ()
        ctx.elapsed = 20.4
        assert not behaviour.test(ctx)  # still making room: GiveWay drives
        ctx.pose = at((2, 1), Heading.E)  # it has set off: room made
        assert not behaviour.test(ctx)
        ctx.pose = at((1, 1), Heading.W)  # home again, nothing in sight: it finishes
        ctx.elapsed = 21.0
        assert behaviour.test(ctx)

    def test_a_robot_alone_that_reads_something_once_at_home_still_finishes_there(self):
        # Our simulator, high noise (8x8-loops-b, seed 5): the only two obstacle readings of
        # the run came at home.  Holding on to the room it began to make, the robot drove a
        # cell on and back: home by 7 cells where 5 is the shortest.
        ctx, behaviour = self._home()
        ctx.elapsed = 19.9
        ctx.pose = at((2, 1), Heading.W)  # on its way in, nothing seen all run
        assert not behaviour.test(ctx)
        home = at((1, 1), Heading.W)
        ctx.pose = Pose(home.x + 0.1, home.y, home.theta)  # in the start cell, not centred
        assert not behaviour.test(ctx)
        ctx.pose = home
        ctx.elapsed = 20.0
        ctx.sighted, ctx.obstacle_at = ((0, 1),), 20.0  # read once, at home
        assert not behaviour.test(ctx)  # something there: room first, as before
        ctx.give_way, ctx.sighted = None, ()
        ctx.elapsed = 20.4
        assert behaviour.test(ctx)  # gone again: it finishes

    def test_room_is_made_a_bounded_number_of_times(self):
        ctx, behaviour = self._home()
        ctx.sighted = ((0, 1),)
        for _ in range(ctx.config.obstacles.home_yields):
            assert not behaviour.test(ctx)
            ctx.map.unblock((0, 1))
            ctx.give_way = None
            ctx.elapsed += ctx.config.obstacles.give_way_wait_s + 2.0  # room made, home again
        assert behaviour.test(ctx)  # it stays there for good: the robot finishes all the same

    def test_an_obstacle_beyond_a_wall_is_none_of_its_business(self):
        ctx, behaviour = self._home()
        ctx.sighted = ((1, 0),)  # below home, behind its wall
        assert behaviour.test(ctx)


def _corridor_with_a_side(gmap, width: int, side: int) -> None:  # type: ignore[no-untyped-def]
    """A mapped corridor along y = 1, ``width`` cells, with one open side cell (side, 0)."""
    for x in range(width):
        gmap.visit((x, 1))
        if x < width - 1:
            gmap.set_connection((x, 1), Heading.E, EdgeState.FREE, 3)
        gmap.set_connection((x, 1), Heading.N, EdgeState.OCCUPIED, 3)
        if x != side:
            gmap.set_connection((x, 1), Heading.S, EdgeState.OCCUPIED, 3)
    gmap.set_connection((side, 1), Heading.S, EdgeState.FREE, 3)
    gmap.visit((side, 0))


class TestRoomMadeWhileWaiting:
    """A robot waiting for a blocked cell right next to it makes room for what stands there."""

    def _back_to_the_target(self, make_room: bool = True):  # type: ignore[no-untyped-def]
        # The corridor along y = 1 from the start (0, 1) to the target (9, 1), a dead end;
        # (7, 0) a place to pass.  The proof is complete and the robot, at (8, 1), only
        # has to drive back to the target to start home, but another robot stands there
        # (blocked), with no place to pass but the cell this one stands in.
        from pathfinder.agent.behaviours.blackboard import ProofStatus

        config = AgentConfig()
        config = config.model_copy(
            update={
                "obstacles": config.obstacles.model_copy(update={"make_room_waiting": make_room})
            }
        )
        ctx = context(at((8, 1), Heading.W), size=(10, 3), start=(0, 1), config=config)
        gmap = ctx.map
        _corridor_with_a_side(gmap, 10, 7)
        gmap.set_connection((9, 1), Heading.E, WALL, 3)
        for side in (Heading.E, Heading.S, Heading.W):
            gmap.set_connection((7, 0), side, WALL, 3)
        gmap.set_connection((0, 1), Heading.W, WALL, 3)
        ctx.target_cell = (9, 1)
        ctx.phase = Phase.PROVING
        ctx.proof = ProofStatus.COMPLETE
        ctx.elapsed = 100.0
        ctx.obstacle_at = 99.0
        gmap.block((9, 1), until=ctx.elapsed + 48.0, since=ctx.elapsed)
        return ctx, ExploreLabyrinth()

    def test_a_proven_robot_waiting_to_drive_back_to_the_target_makes_room(self):
        # The real simulator, five robots: such a robot stood 100 s in the one cell out of
        # the target's dead end while the robot at the target waited for it to move.
        ctx, behaviour = self._back_to_the_target()
        behaviour.execute(ctx)
        assert ctx.give_way == (9, 1) and ctx.phase is Phase.PROVING
        # GiveWay backs off to the place to pass, (7, 0), off the line of the corridor
        give_way = GiveWay()
        assert give_way.test(ctx)
        give_way.execute(ctx)
        assert give_way.state is GiveWay.State.BACKING and give_way.detail == "to (7, 0)"
        # ... once for each block: back there, it waits
        ctx.give_way = None
        behaviour.execute(ctx)
        assert ctx.give_way is None

    def test_without_the_setting_it_stands_in_the_way(self):
        ctx, behaviour = self._back_to_the_target(make_room=False)
        behaviour.execute(ctx)
        assert ctx.give_way is None and not ctx.path
