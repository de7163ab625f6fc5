"""Moving looks (predicted from the pose, voted on) and the front look."""

import pytest
from agent_helpers import at, perception

from pathfinder.agent.config import AgentConfig, ObstacleConfig, SurveyConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.survey import APPROACH, Surveyor
from pathfinder.config import ArenaConfig
from pathfinder.types import EdgeState, Heading

CONFIG = AgentConfig()


def surveyor(config: SurveyConfig | None = None) -> Surveyor:
    return Surveyor(
        config or SurveyConfig(),
        ArenaConfig(),
        CONFIG.robot.ir_sensors,
        (CONFIG.ir.min_range_cm, CONFIG.filter.ir_max_cm),
    )


def test_the_prediction_is_the_wall_geometry():
    s = surveyor()
    left = s.sensors["left"]
    # 15 cm before the centre of (1, 1), facing north: the +45° sensor sits 7.1 cm left
    # and ahead of the centre and meets the west wall's face (x = 0.46) after 20.4 cm
    p = s.predict(at((1, 1), Heading.N, dy=-0.15), left, (1, 1), Heading.W)
    assert p is not None
    assert p.wall_cm == pytest.approx(20.41, abs=0.01)
    # open, the ray crosses the west neighbour and leaves it through its north side
    assert p.open_cm == pytest.approx(100 * (0.9 - 0.5957) / 0.7071 - 1.0, abs=0.1)


def test_side_and_approach_looks_while_driving_into_a_cell():
    m = GridMap(3, 3, (1, 0))
    s = surveyor()
    for ahead in (0.15, 0.12, 0.10):
        pose = at((1, 1), Heading.N, dy=-ahead)
        # left wall ≈20 cm, right open, far (north) wall 11.5 cm beyond the centre
        s.observe(m, perception(pose, (20.0, 11.5 + ahead * 100, 45.0)), pose, 0)
    assert m.connection((1, 1), Heading.W) is EdgeState.OCCUPIED
    assert m.connection((1, 1), Heading.E) is EdgeState.FREE
    assert m.connection((1, 1), Heading.N) is EdgeState.OCCUPIED
    assert m.confidence((1, 1), Heading.N) == APPROACH


def test_an_off_centre_robot_still_reads_its_walls():
    """4 cm east of the line the west wall reads 26 cm: the prediction moves with the pose."""
    m = GridMap(3, 3, (1, 0))
    s = surveyor()
    for ahead in (0.20, 0.17, 0.14):
        pose = at((1, 1), Heading.N, dx=0.04, dy=-ahead)
        s.observe(m, perception(pose, (26.1, 70.0, 14.7)), pose, 0)
    assert m.connection((1, 1), Heading.W) is EdgeState.OCCUPIED
    assert m.connection((1, 1), Heading.E) is EdgeState.OCCUPIED


def test_ambiguous_readings_decide_nothing():
    m = GridMap(3, 3, (1, 0))
    s = surveyor()
    for ahead in (0.15, 0.12, 0.10, 0.08, 0.03):
        pose = at((1, 1), Heading.N, dy=-ahead)
        s.observe(m, perception(pose, (30.0, 70.0, 30.0)), pose, 0)
    assert m.connection((1, 1), Heading.W) is EdgeState.UNDEFINED
    assert m.connection((1, 1), Heading.E) is EdgeState.UNDEFINED


def test_votes_must_agree():
    m = GridMap(3, 3, (1, 0))
    s = surveyor()
    for ahead, left in ((0.2, 20.0), (0.17, 45.0), (0.14, 20.0), (0.11, 45.0)):
        pose = at((1, 1), Heading.N, dy=-ahead)
        s.observe(m, perception(pose, (left, 70.0, 45.0)), pose, 0)
    assert m.connection((1, 1), Heading.W) is EdgeState.UNDEFINED  # two against two


def test_a_ray_at_a_post_is_not_a_look():
    s = surveyor()
    # 42 cm before the centre the left ray meets the west side 2 cm from its south post
    pose = at((1, 1), Heading.N, dy=-0.42)
    assert s.predict(pose, s.sensors["left"], (1, 1), Heading.W) is None


def test_front_look_needs_the_robot_settled_at_the_centre():
    m = GridMap(3, 3, (1, 1))
    s = surveyor()
    pose = at((1, 1), Heading.E)
    s.observe(m, perception(pose, (70, 11.5, 70)), pose, still_cycles=1)
    assert m.connection((1, 1), Heading.E) is EdgeState.UNDEFINED
    s.observe(m, perception(pose, (70, 11.5, 70)), pose, still_cycles=5)
    assert m.connection((1, 1), Heading.E) is EdgeState.OCCUPIED
    assert m.confidence((1, 1), Heading.E) == 3


def test_no_looks_while_turning():
    m = GridMap(3, 3, (1, 1))
    s = surveyor()
    pose = at((1, 1), Heading.E)
    turning = type(pose)(pose.x, pose.y, pose.theta + 0.5)
    s.observe(m, perception(turning, (70, 11.5, 70)), turning, still_cycles=9)
    assert m.undefined_sides((1, 1)) == [Heading.N, Heading.E, Heading.S, Heading.W]


# -- a robot with four wide-beam sensors (the CiberRato profile) ----------------------


def _ciberrato_surveyor():
    from pathfinder.robots.ciberrato import ROBOT

    cfg = ROBOT.agent_config(AgentConfig())
    return (
        Surveyor(
            cfg.survey,
            ROBOT.arena,
            cfg.robot.ir_sensors,
            (cfg.ir.min_range_cm, cfg.filter.ir_max_cm),
        ),
        ROBOT.arena,
    )


def _four(pose, front, left, right, back):
    p = perception(pose, (front, left, right))
    from dataclasses import replace

    return replace(p, ir_cm=(front, left, right, back), ir_latest_cm=(front, left, right, back))


def test_a_stop_with_four_sensors_sees_every_side_of_its_cell():
    s, arena = _ciberrato_surveyor()
    m = GridMap(3, 3, (1, 1))
    x, y = arena.centre((1, 1))
    from pathfinder.types import Pose

    pose = Pose(x, y, Heading.E.angle)  # facing east: front E, left N, right S, back W
    for _ in range(3):
        s.observe(m, _four(pose, 9.0, 45.0, 9.0, 45.0), pose, still_cycles=5)
    assert m.connection((1, 1), Heading.E) is EdgeState.OCCUPIED
    assert m.connection((1, 1), Heading.N) is EdgeState.FREE
    assert m.connection((1, 1), Heading.S) is EdgeState.OCCUPIED
    assert m.connection((1, 1), Heading.W) is EdgeState.FREE


def test_a_wide_cone_takes_no_look_where_it_would_see_a_post():
    """A ±30° cone 23 cm from a side meets it ±13 cm wide: near the side's end, a post."""
    s, arena = _ciberrato_surveyor()
    x, y = arena.centre((1, 1))
    from pathfinder.types import Pose

    left = s.sensors["left"]
    centred = s.predict(Pose(x, y, Heading.E.angle), left, (1, 1), Heading.N)
    assert centred is not None  # at the centre the cone meets the north side between its posts
    assert centred.wall_cm == pytest.approx(100 * (0.225 - 0.0225 - 0.1125), abs=0.1)
    # …and an opening reads at least where the cone leaves the neighbour cell, not its far wall
    assert centred.open_cm < 100 * (0.45 + 0.225 - 0.1125)
    near_post = s.predict(Pose(x + 0.15, y, Heading.E.angle), left, (1, 1), Heading.N)
    assert near_post is None


def test_moving_looks_that_disagree_leave_the_side_to_a_front_look():
    """A glance said open; the front sensor, from afar, says wall: neither decides it.

    Taking the later, surer-looking verdict wrote false walls at high noise (a
    robot askew after a turn on the spot reads the far side of the next cell
    through the post); the side is unknown again, and only a front look settles it.
    """
    m = GridMap(3, 3, (1, 0))
    m.set_connection((1, 1), Heading.N, EdgeState.FREE, 1)  # a glance from the side
    s = surveyor()
    for ahead in (0.15, 0.12, 0.10, 0.08, 0.05):
        pose = at((1, 1), Heading.N, dy=-ahead)
        s.observe(m, perception(pose, (20.0, 11.5 + ahead * 100, 45.0)), pose, 0)
    assert m.connection((1, 1), Heading.N) is EdgeState.UNDEFINED
    assert m.confidence((1, 1), Heading.N) == APPROACH  # disputed: no moving look decides it
    pose = at((1, 1), Heading.N)
    s.observe(m, perception(pose, (20.0, 11.5, 45.0)), pose, still_cycles=5)
    assert m.connection((1, 1), Heading.N) is EdgeState.OCCUPIED


def test_a_ray_the_poses_doubt_could_move_onto_a_post_is_not_a_look():
    """Unsure where it is along the corridor, the robot does not trust rays near posts.

    15 cm before the centre the left ray meets the west side 16 cm from its north
    post: a clear look for a robot sure of its pose, not for one 7 cm unsure.
    """
    sure, unsure = GridMap(3, 3, (1, 0)), GridMap(3, 3, (1, 0))
    for m, doubt in ((sure, (0.0, 0.0, 0.0)), (unsure, (0.0, 0.07, 0.0))):
        s = surveyor()
        for ahead in (0.15, 0.14, 0.13):
            pose = at((1, 1), Heading.N, dy=-ahead)
            s.observe(m, perception(pose, (20.0, 70.0, 45.0)), pose, 0, doubt)
    assert sure.connection((1, 1), Heading.W) is EdgeState.OCCUPIED
    assert unsure.connection((1, 1), Heading.W) is EdgeState.UNDEFINED


def test_an_open_side_is_seen_as_soon_as_it_reads_well_beyond_the_wall():
    """A ray through an open side meets what stands beyond it, nearer than predicted.

    Waiting for the open prediction decided open sides too late for the corner's arc.
    """
    m = GridMap(3, 3, (1, 0))
    s = surveyor()
    left = s.sensors["left"]
    for ahead in (0.34, 0.31, 0.28):
        pose = at((1, 1), Heading.N, dy=-ahead)
        p = s.predict(pose, left, (1, 1), Heading.W)
        assert p is not None and p.open_cm - 5.0 > 40.0 > p.wall_cm + 15.0
        s.observe(m, perception(pose, (40.0, 70.0, 20.0)), pose, 0)
    assert m.connection((1, 1), Heading.W) is EdgeState.FREE
    assert m.connection((1, 1), Heading.E) is EdgeState.OCCUPIED


def _two_left_looks(offset_in_tolerances: float, config: SurveyConfig | None = None):
    """Two cycles at cruise (2.3 cm apart) towards (1, 1), the left sensor reading the
    west side at the predicted wall plus ``offset_in_tolerances`` of its tolerance."""
    m = GridMap(3, 3, (1, 0))
    s = surveyor(config)
    cfg = s.config
    left = s.sensors["left"]
    for ahead in (0.20, 0.177):
        pose = at((1, 1), Heading.N, dy=-ahead)
        p = s.predict(pose, left, (1, 1), Heading.W)
        assert p is not None
        tolerance = cfg.wall_tolerance_cm + cfg.wall_tolerance_rel * p.wall_cm
        reading = p.wall_cm + offset_in_tolerances * tolerance
        s.observe(m, perception(pose, (reading, 70.0, 45.0)), pose, 0)
    return m.connection((1, 1), Heading.W)


def test_two_sure_wall_votes_decide_a_wall_a_cycle_sooner():
    """Two readings well inside the wall's tolerance decide it (three were needed), so the
    explorer knows 2.3 cm sooner at cruise that there is no corner to take there."""
    assert _two_left_looks(0.0) is EdgeState.OCCUPIED
    assert _two_left_looks(-0.4) is EdgeState.OCCUPIED
    assert _two_left_looks(0.4) is EdgeState.OCCUPIED
    off = SurveyConfig(sure_samples=3)
    assert _two_left_looks(0.0, off) is EdgeState.UNDEFINED


@pytest.mark.parametrize("offset", [0.8, -0.9])
def test_wall_votes_near_the_tolerance_edge_wait_for_the_third(offset):
    """The false wall votes at high noise: an open side read past a post into the next
    cell (near the tolerance's edge) or a post across the beam (short of the wall).
    Two of them decide nothing."""
    assert _two_left_looks(offset) is EdgeState.UNDEFINED


def test_two_openings_read_far_beyond_the_wall_decide_an_open_side():
    m = GridMap(3, 3, (1, 0))
    s = surveyor()
    for ahead in (0.34, 0.317):
        pose = at((1, 1), Heading.N, dy=-ahead)
        s.observe(m, perception(pose, (45.0, 70.0, 20.0)), pose, 0)  # 45: ≥3 tolerances out
    assert m.connection((1, 1), Heading.W) is EdgeState.FREE


def test_two_openings_read_just_past_the_open_threshold_wait_for_the_third():
    """A pose 8 cm off read a true wall 2.1 and 2.6 tolerances long, twice: an opening
    where there is a wall, and the run lost its target (gen-8x8-seed14, seed 6, high)."""
    assert _two_left_looks(2.3) is EdgeState.UNDEFINED


# -- something moving is no wall (issue 22) --------------------------------------------


def _head_on(other_cm_per_cycle: float) -> tuple[GridMap, Surveyor]:
    """Driving north into (1, 1) at 1 cm a cycle, the front range reaching where (1, 1)'s
    north wall would read: another robot coming the other way at 2 cm a cycle, or
    (0) a wall, whose range closes with the robot's own motion only."""
    m = GridMap(3, 4, (1, 0))
    s = Surveyor(
        SurveyConfig(),
        ArenaConfig(),
        CONFIG.robot.ir_sensors,
        (CONFIG.ir.min_range_cm, CONFIG.filter.ir_max_cm),
        ObstacleConfig(closing_cycles=8),
    )
    for k in range(25):
        ahead = 0.50 - 0.01 * k
        pose = at((1, 1), Heading.N, dy=-ahead)
        wall_cm = 11.5 + ahead * 100
        front = wall_cm + other_cm_per_cycle * (8 - k)
        s.observe(m, perception(pose, (70.0, min(front, 70.0), 70.0)), pose, 0)
    return m, s


def test_a_robot_met_head_on_is_no_wall():
    """The front range passes where the far wall would read, but it closes three times as
    fast as the robot drives: something is coming the other way (the real simulator's long
    corridor, robots read as walls head-on).  With ``obstacles.closing_cycles`` set (off by
    default: docs/agent.md, eighth round) it votes nothing, and counts as company."""
    m, s = _head_on(other_cm_per_cycle=2.0)
    assert m.connection((1, 1), Heading.N) is EdgeState.UNDEFINED
    assert s.closing_looks > 0 and s.company
    wall, still = _head_on(other_cm_per_cycle=0.0)
    assert wall.connection((1, 1), Heading.N) is EdgeState.OCCUPIED
    assert still.closing_looks == 0 and not still.company


def test_a_side_closing_in_on_a_robot_standing_still_is_no_wall():
    """Stopped at a centre, a robot in the next cell west (an obstacle beyond the line,
    which decides nothing) creeps into the doorway and on to the line, reading like the
    wall (the real simulator, five robots: a phantom wall across the long corridor at
    14 s, the side range closing 17 to 12 cm in 0.45 s).  A range that closes while the
    robot stands still is something moving: no wall is written, and the run has company
    (with ``obstacles.closing_cycles`` set)."""
    from pathfinder.robots.ciberrato import ROBOT

    cfg = ROBOT.agent_config(AgentConfig())
    arena = ROBOT.arena
    s = Surveyor(
        cfg.survey,
        arena,
        cfg.robot.ir_sensors,
        (cfg.ir.min_range_cm, cfg.filter.ir_max_cm),
        cfg.obstacles.model_copy(update={"closing_cycles": 12}),
    )
    m = GridMap(3, 3, (1, 0))
    x, y = arena.centre((1, 1))
    from pathfinder.types import Pose

    pose = Pose(x, y, Heading.N.angle)  # facing north: left W, right E
    for k in range(45):
        left = 27.0 if k < 14 else max(9.0, 27.0 - 0.6 * (k - 14))
        s.observe(m, _four(pose, 45.0, left, 9.0, 45.0), pose, still_cycles=5 + k)
    assert m.connection((1, 1), Heading.E) is EdgeState.OCCUPIED  # the true wall
    assert m.connection((1, 1), Heading.W) is not EdgeState.OCCUPIED
    assert s.company


def _near_share_surveyor(obstacles: ObstacleConfig | None) -> tuple[Surveyor, ArenaConfig]:
    """A CiberRato robot's surveyor and arena; ``obstacles`` default: near_share 0.5 on."""
    from pathfinder.robots.ciberrato import ROBOT

    cfg = ROBOT.agent_config(AgentConfig())
    surveyor = Surveyor(
        cfg.survey,
        ROBOT.arena,
        cfg.robot.ir_sensors,
        (cfg.ir.min_range_cm, cfg.filter.ir_max_cm),
        obstacles or cfg.obstacles.model_copy(update={"near_share": 0.5}),
    )
    return surveyor, ROBOT.arena


def _pressed(
    front: float, past_cm: float, obstacles: ObstacleConfig | None = None, company: bool = True
) -> GridMap:
    """Stopped at (1, 1) facing west, ``past_cm`` beyond its centre towards the west side,
    the front sensor reading ``front`` (a wall there reads 9 cm from the centre); with
    ``company``, another robot seen far off before."""
    from pathfinder.types import Pose

    s, arena = _near_share_surveyor(obstacles)
    m = GridMap(3, 3, (1, 1))
    if company:
        s.obstacle_seen(m, [(10.0, 10.0)])
    x, y = arena.centre((1, 1))
    pose = Pose(x - past_cm / 100.0, y, Heading.W.angle)  # front W, left S, right N, back E
    for k in range(8):
        s.observe(m, _four(pose, front, 45.0, 9.0, 45.0), pose, still_cycles=5 + k)
    assert m.connection((1, 1), Heading.N) is EdgeState.OCCUPIED  # the true wall
    return m


def test_a_robot_pressed_against_the_front_is_no_wall():
    """Stopped at a centre, another robot pressed against this one's front at 3.7 cm,
    where the wall of that side would read 10.5 (the robot stands 1.5 cm short of the
    centre): the real simulator, five robots at CycleTime 50, a phantom wall written so
    and kept to the end (the robot timed out).  With ``obstacles.near_share`` 0.5 the
    look decides nothing; a true wall, even read from 3 cm past the centre (6 cm), is
    still a wall.  At 0 (the default: docs/agent.md, ninth round) the pressed robot is
    written as one."""
    assert _pressed(3.7, past_cm=-1.5).connection((1, 1), Heading.W) is EdgeState.UNDEFINED
    assert _pressed(9.0, past_cm=0.0).connection((1, 1), Heading.W) is EdgeState.OCCUPIED
    assert _pressed(6.0, past_cm=3.0).connection((1, 1), Heading.W) is EdgeState.OCCUPIED
    off = ObstacleConfig(near_share=0.0)
    assert _pressed(3.7, -1.5, off).connection((1, 1), Heading.W) is EdgeState.OCCUPIED
    # alone nothing stands there: that near, it is the wall read from a pose gone wrong
    alone = _pressed(3.7, -1.5, company=False)
    assert alone.connection((1, 1), Heading.W) is EdgeState.OCCUPIED


def _alongside(
    right: float, obstacles: ObstacleConfig | None = None, company: bool = True
) -> GridMap:
    """Driving north into (1, 1), the right (east) sensor reading ``right`` all the way
    (its east wall reads 9 cm); with ``company``, another robot seen far off before."""
    s, _ = _near_share_surveyor(obstacles)
    m = GridMap(3, 4, (1, 0))
    if company:
        s.obstacle_seen(m, [(10.0, 10.0)])
    for k in range(20):
        pose = at((1, 1), Heading.N, dy=-0.2 + 0.01 * k)
        s.observe(m, _four(pose, 45.0, 9.0, right, 45.0), pose, 0)
    assert m.connection((1, 1), Heading.W) is EdgeState.OCCUPIED  # the true wall
    return m


def test_a_robot_pressed_against_the_side_is_no_wall():
    """Driving into a cell with another robot pressed against its right side at 3 cm
    (the real simulator, five robots: read so while backing off it, a phantom wall across
    the long corridor, and the robot timed out): the margins of 25 % + 5 cm left a wall
    9 cm off room down to 2 cm, so that voted wall.  With company and
    ``obstacles.near_share`` 0.5, under half the wall's range votes nothing.  Alone it
    is the wall read from a pose off across the corridor (our emulator: 3.5 cm where 10
    were predicted), and still votes wall."""
    assert _alongside(3.0).connection((1, 1), Heading.E) is EdgeState.UNDEFINED
    assert _alongside(9.0).connection((1, 1), Heading.E) is EdgeState.OCCUPIED
    assert _alongside(3.0, company=False).connection((1, 1), Heading.E) is EdgeState.OCCUPIED
    off = ObstacleConfig(near_share=0.0)
    assert _alongside(3.0, off).connection((1, 1), Heading.E) is EdgeState.OCCUPIED
