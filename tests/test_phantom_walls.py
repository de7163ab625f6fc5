"""No phantom walls: another robot standing across a cell line is not written as its wall.

Every phantom wall of the last real-simulator tries (pathFinderDefault_lab, 3 and 5
robots) was another robot next door, read by a robot standing at a cell centre or
driving past: 2-7.5 cm, where the wall of that side would read 9-14 from where the
robot stood.  Four of them shut a robot off from the target until its time ran out.
"""

from dataclasses import replace

from agent_helpers import at, context

from pathfinder.agent.behaviours.explore_labyrinth import ExploreLabyrinth
from pathfinder.agent.config import AgentConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.survey import FRONT
from pathfinder.robots.ciberrato import ROBOT as CIBERRATO
from pathfinder.types import EdgeState, Heading

WALL_CM = 10.25  # what the CiberRato robot's front sensor reads of a wall, from the centre


def _settle(
    front_cm: float,
    short_m: float,
    company: bool,
    doubted_s: float | None = None,
    near_share: float = 0.7,
):
    """The explorer stopped at (0, 0) facing east, ``short_m`` short of the centre, looking
    at its east side until the look settles, the front sensor reading ``front_cm``.
    ``doubted_s``: that side already a wall doubted that long ago."""
    config = CIBERRATO.agent_config(AgentConfig())
    obstacles = config.obstacles.model_copy(update={"near_share": near_share})
    config = config.model_copy(update={"obstacles": obstacles})
    ctx = context(
        at((0, 0), Heading.E, dx=-short_m), config=config, ir_cm=(front_cm, 70.0, 70.0, 70.0)
    )
    assert ctx.perception is not None  # the helper's named ranges are the MR32's order
    ctx.perception = replace(ctx.perception, front_cm=front_cm, left_cm=70.0)
    ctx.map.set_connection((0, 0), Heading.N, EdgeState.OCCUPIED, FRONT)
    ctx.map.set_connection((0, 0), Heading.S, EdgeState.OCCUPIED, FRONT)
    ctx.map.set_connection((0, 0), Heading.W, EdgeState.OCCUPIED, FRONT)
    ctx.elapsed = 13.0
    if company:
        ctx.obstacle_at = 12.0
        ctx.company = True
    if doubted_s is not None:
        ctx.map.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 1)
        ctx.map.doubt((0, 0), Heading.E, ctx.elapsed - doubted_s)
    b = ExploreLabyrinth()
    b._discover(ctx, Heading.E)
    survey = config.survey
    for _ in range((survey.look_cycles + 1) * survey.max_front_looks):
        b.execute(ctx)
        ctx.elapsed += 0.01
    return ctx.map


class TestARobotAcrossTheLine:
    def test_with_company_a_reading_far_nearer_than_the_wall_is_something_standing_there(self):
        # The real simulator, five robots: 1.5 cm short of the centre, where the wall
        # would read 10.5 cm, robot 2 standing across the line read 5.6.  Written as the
        # wall, it stood across the corridor to the end (robot 3 of 22n's m1-5x50 timed
        # out behind such a wall).
        gmap = _settle(5.6, short_m=0.015, company=True)
        assert gmap.connection((0, 0), Heading.E) is not EdgeState.OCCUPIED
        assert gmap.is_blocked((1, 0))  # the thing is waited for, not walled in

    def test_the_wall_itself_is_still_a_wall(self):
        # read from where the robot stands, or from the centre (the pose 4 cm off along
        # the way it faces: our emulator)
        for front_cm, short_m in ((14.25, 0.04), (10.25, 0.04), (10.25, 0.0), (7.25, -0.03)):
            gmap = _settle(front_cm, short_m=short_m, company=True)
            assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED

    def test_alone_a_reading_that_near_is_the_wall_from_a_pose_gone_wrong(self):
        gmap = _settle(5.6, short_m=0.015, company=False)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED
        # and with the rule off (obstacles.near_share 0), company or not
        gmap = _settle(5.6, short_m=0.015, company=True, near_share=0.0)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED


class TestADoubtIsNotConfirmedByTheStopThatWroteIt:
    def test_a_wall_doubted_a_moment_ago_stays_doubted(self):
        # The same stop read the wall (with company near: doubted) and then settled its
        # undecided looks as the wall: that confirmed the doubt 0.35 s after it was
        # written, and nothing looked at the phantom again.
        gmap = _settle(WALL_CM, short_m=0.0, company=True, doubted_s=0.1)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED
        assert gmap.doubted((0, 0), Heading.E)

    def test_a_doubt_looked_at_again_later_is_confirmed(self):
        gmap = _settle(WALL_CM, short_m=0.0, company=True, doubted_s=5.0)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED
        assert not gmap.doubted((0, 0), Heading.E)


def test_a_doubt_is_kept_by_the_map_until_confirmed():
    gmap = GridMap(2, 1, (0, 0))
    gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, FRONT)
    gmap.doubt((0, 0), Heading.E, 1.0)
    assert gmap.doubtful((1, 0), Heading.W, FRONT)
    assert gmap.confirm((0, 0), Heading.E) and not gmap.doubted((1, 0), Heading.W)


class TestADoubtedWallIsLookedAtAgain:
    def _explore(self, recheck: bool, doubted_s: float = 10.0):  # type: ignore[no-untyped-def]
        # 3 x 2: the robot at (1, 0) has seen (0, 0) and (1, 0); (1, 0) E, towards (2, 0)
        # never visited, is a wall read with company near (doubted); (0, 0) N is unknown.
        config = AgentConfig()
        config = config.model_copy(
            update={"obstacles": config.obstacles.model_copy(update={"recheck_doubts": recheck})}
        )
        ctx = context(at((1, 0), Heading.W), size=(3, 2), config=config)
        gmap = ctx.map
        gmap.visit((0, 0))
        gmap.visit((1, 0))
        gmap.set_connection((0, 0), Heading.E, EdgeState.FREE, FRONT)
        gmap.set_connection((0, 0), Heading.W, EdgeState.OCCUPIED, FRONT)
        gmap.set_connection((1, 0), Heading.N, EdgeState.OCCUPIED, FRONT)
        gmap.set_connection((1, 0), Heading.E, EdgeState.OCCUPIED, FRONT)
        ctx.elapsed = 50.0
        ctx.obstacle_at = 30.0
        ctx.company = True
        gmap.doubt((1, 0), Heading.E, ctx.elapsed - doubted_s)
        behaviour = ExploreLabyrinth()
        behaviour.execute(ctx)
        return ctx, behaviour

    def test_a_doubted_wall_towards_cells_never_visited_is_looked_at_like_an_unknown_side(self):
        # The real simulator, five robots: a robot standing across the target's corridor,
        # doubted, kept another robot searching the far end of the lab for 200 s.
        ctx, behaviour = self._explore(recheck=True)
        assert behaviour.state is ExploreLabyrinth.State.DISCOVERING
        assert behaviour.side is Heading.E
        # ...once per doubt: afterwards the rest of the lab comes first again
        behaviour.state = ExploreLabyrinth.State.FINDING
        behaviour.execute(ctx)
        assert behaviour.state is ExploreLabyrinth.State.MOVING
        assert behaviour.next_cell == (0, 0)

    def test_not_before_the_doubt_is_a_moment_old_nor_with_the_rule_off(self):
        for recheck, doubted_s in ((True, 0.5), (False, 10.0)):
            _ctx, behaviour = self._explore(recheck=recheck, doubted_s=doubted_s)
            assert behaviour.state is ExploreLabyrinth.State.MOVING
