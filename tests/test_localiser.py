import math

import pytest
from agent_helpers import at, centre

from pathfinder.agent.config import AgentConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.localiser import Localiser, cast_known
from pathfinder.config import ArenaConfig
from pathfinder.types import EdgeState, Heading, Pose

CFG = AgentConfig()
BEAM = CFG.survey.max_beam_deg  # beams wider than this are cones
HALF_T = 0.01
GEOMETRY = ArenaConfig(wall_thickness_m=2 * HALF_T)


def corridor() -> GridMap:
    """3x3 with the east and west walls of the middle column known, north-south open."""
    m = GridMap(3, 3, (1, 0))
    for y in range(3):
        m.visit((1, y))
        m.set_connection((1, y), Heading.E, EdgeState.OCCUPIED, 3)
        m.set_connection((1, y), Heading.W, EdgeState.OCCUPIED, 3)
        if y < 2:
            m.set_connection((1, y), Heading.N, EdgeState.FREE, 3)
    return m


def ranges(m: GridMap, pose: Pose) -> tuple[float, float, float]:
    """Noise-free IR ranges (cm) of the three sensors from ``pose``."""
    out = []
    for s in CFG.robot.ir_sensors:
        a = pose.theta + math.radians(s.angle_deg)
        hit = cast_known(
            m,
            0.45,
            HALF_T,
            pose.x + s.radius_m * math.cos(a),
            pose.y + s.radius_m * math.sin(a),
            a,
            0.7,
            0.0,
        )
        out.append(70.0 if hit is None else hit.distance * 100)
    return tuple(out)  # type: ignore[return-value]


def test_cast_known_hits_known_walls_and_stops_at_unknowns():
    m = corridor()
    x, y = centre((1, 1))
    hit = cast_known(m, 0.45, HALF_T, x, y, 0.0, 0.7, 0.0)
    assert hit is not None and hit.vertical and hit.distance == pytest.approx(0.225 - HALF_T)
    assert (
        cast_known(m, 0.45, HALF_T, x, y, math.pi / 2, 0.3, 0.0) is None
    )  # open, nothing in range
    m2 = GridMap(3, 3, (1, 1))
    assert cast_known(m2, 0.45, HALF_T, x, y, 0.0, 0.7, 0.0) is None  # unknown: no prediction


def test_side_walls_pull_a_lateral_error_back():
    m = corridor()
    loc = Localiser(CFG.localiser, CFG.robot.ir_sensors, GEOMETRY, BEAM)
    truth = at((1, 1), Heading.N, dx=0.015, dy=-0.12)
    believed = at((1, 1), Heading.N, dy=-0.12)
    for _ in range(20):
        loc.predict(believed, Pose(believed.x, believed.y + 0.001, believed.theta))
        believed = loc.correct(m, believed, ranges(m, truth))
    assert believed.x == pytest.approx(truth.x, abs=0.004)
    assert loc.used > 0


def test_uncertainty_grows_with_distance_so_larger_drift_is_accepted():
    m = corridor()
    loc = Localiser(CFG.localiser, CFG.robot.ir_sensors, GEOMETRY, BEAM)
    start = at((1, 0), Heading.N)
    loc.predict(start, Pose(start.x, start.y + 3.0, start.theta))  # 3 m of driving
    truth = at((1, 1), Heading.N, dx=0.03, dy=-0.12)
    believed = at((1, 1), Heading.N, dy=-0.12)
    for _ in range(10):
        believed = loc.correct(m, believed, ranges(m, truth))
    assert believed.x == pytest.approx(truth.x, abs=0.004)


def test_readings_far_from_the_prediction_are_ignored():
    m = corridor()
    loc = Localiser(CFG.localiser, CFG.robot.ir_sensors, GEOMETRY, BEAM)
    pose = at((1, 1), Heading.N, dy=-0.12)
    left, front, right = ranges(m, pose)
    out = loc.correct(m, pose, (left + 15, front, right))  # 15 cm off: an outlier
    assert out.x == pytest.approx(pose.x, abs=0.003)
    assert loc.rejected >= 1


@pytest.mark.parametrize("follows", [True, False])
def test_a_filter_that_doubts_itself_can_be_pulled_back_from_beyond_the_gate(follows):
    """9 cm off sideways: the 45° rays read 12.7 cm off, past the 10 cm gate.  Once the walls
    have disagreed long enough the filter widens its doubt; the gate must widen with it, or
    the pose is never corrected (how a run at speed lost itself for good)."""
    m = corridor()
    config = CFG.localiser.model_copy(update={"gate_follows_doubt": follows})
    loc = Localiser(config, CFG.robot.ir_sensors, GEOMETRY, BEAM)
    truth = at((1, 1), Heading.N, dx=0.09, dy=-0.12)
    believed = at((1, 1), Heading.N, dy=-0.12)
    for _ in range(60):
        believed = loc.correct(m, believed, ranges(m, truth))
    if follows:
        assert believed.x == pytest.approx(truth.x, abs=0.01)
    else:
        assert believed.x == pytest.approx(at((1, 1), Heading.N).x, abs=0.001)


def cone_ranges(m: GridMap, pose: Pose, sensors) -> tuple[float, ...]:
    """What wide cones read (cm): the nearest known wall anywhere inside each cone."""
    out = []
    for s in sensors:
        axis = pose.theta + math.radians(s.angle_deg)
        half = math.radians(s.beam_half_angle_deg)
        sx, sy = pose.x + s.radius_m * math.cos(axis), pose.y + s.radius_m * math.sin(axis)
        nearest = 0.8
        for i in range(61):
            hit = cast_known(m, 0.45, HALF_T, sx, sy, axis - half + i * half / 30, 0.8, 0.0)
            if hit is not None:
                nearest = min(nearest, hit.distance)
        out.append(nearest * 100)
    return tuple(out)


def ciberrato_like():
    from pathfinder.robots.ciberrato import ROBOT

    robot = ROBOT.config
    assert all(s.beam_half_angle_deg > BEAM for s in robot.ir_sensors)
    return robot.ir_sensors


@pytest.mark.parametrize("wide_beams", [True, False])
def test_wide_cones_pull_a_lateral_error_back_in_a_corridor(wide_beams):
    """A cone reads the nearest wall point: with the wall's normal inside it, its foot."""
    sensors = ciberrato_like()
    config = CFG.localiser.model_copy(update={"wide_beams": wide_beams})
    m = corridor()
    loc = Localiser(config, sensors, GEOMETRY, BEAM)
    truth = at((1, 1), Heading.N, dx=0.03, dy=-0.05)
    believed = at((1, 1), Heading.N, dy=-0.05)
    for _ in range(20):
        loc.predict(believed, Pose(believed.x, believed.y + 0.001, believed.theta))
        believed = loc.correct(m, believed, cone_ranges(m, truth, sensors))
    if wide_beams:
        assert believed.x == pytest.approx(truth.x, abs=0.004)
        assert loc.used > 0
    else:  # dead reckoning alone: the error stays
        assert believed.x == pytest.approx(truth.x - 0.03, abs=1e-9)
        assert loc.used == 0


def test_a_cone_that_sees_an_opening_corrects_nothing():
    sensors = ciberrato_like()
    m = corridor()
    m.set_connection((1, 2), Heading.E, EdgeState.FREE, 3)  # an opening east, just ahead
    loc = Localiser(CFG.localiser, sensors, GEOMETRY, BEAM)
    # 3.5 cm short of (1, 2), 3 cm east of the line: the east cone's footprint reaches the
    # opening, the west one's (wider: that wall is further) stays on a wall past the post
    pose = Pose(0.675 + 0.03, 0.865, math.pi / 2)
    used = loc.used
    loc.correct(m, pose, cone_ranges(m, pose, sensors))
    assert loc.used - used == 1  # the west cone only


def long_corridor(known: int) -> GridMap:
    """The middle one of three columns, 16 cells north; the side walls of its first
    ``known`` cells known (the arena's own outer walls stand further out)."""
    m = GridMap(3, 16, (1, 0))
    for y in range(known):
        m.visit((1, y))
        m.set_connection((1, y), Heading.E, EdgeState.OCCUPIED, 3)
        m.set_connection((1, y), Heading.W, EdgeState.OCCUPIED, 3)
        m.set_connection((1, y), Heading.N, EdgeState.FREE, 3)
    return m


def drive_with_mismatched_wheels(
    learn: bool, drift: float, metres: float
) -> tuple[Localiser, Pose]:
    """Drive due north up the corridor on odometry that turns ``drift`` rad a metre.

    Walls are known for the first 3.6 m (8 cells) only: beyond them the heading
    has nothing to be corrected by but what the filter has learnt.  Each cycle
    is what Agent.step does: the odometry's step applied to the believed pose,
    the learnt drift taken out, then the ranges of the true pose.
    """
    config = CFG.localiser.model_copy(update={"learn_drift": learn})
    loc = Localiser(config, CFG.robot.ir_sensors, GEOMETRY, BEAM)
    walls = long_corridor(8)
    x0, y0 = centre((1, 0))
    step = 0.02
    believed = Pose(x0, y0, math.pi / 2)
    for i in range(1, round(metres / step) + 1):
        truth = Pose(x0, y0 + i * step, math.pi / 2)
        moved = Pose(
            believed.x + step * math.cos(believed.theta),
            believed.y + step * math.sin(believed.theta),
            believed.theta + drift * step,
        )
        loc.predict(believed, moved)
        believed = loc.correct(walls, loc.compensate(believed, moved), ranges(walls, truth))
    return loc, believed


def test_the_filter_learns_the_wheels_heading_drift_and_holds_the_heading_without_walls():
    drift = 0.05  # rad a metre: wheels 0.8 % apart on the MR32's base
    loc, believed = drive_with_mismatched_wheels(True, drift, 5.4)
    assert loc.drift == pytest.approx(-drift, rel=0.25)  # what takes the drift out
    # the believed pose is the odometry's; the truth runs up the corridor's centre line
    x0 = centre((1, 0))[0]
    assert abs(math.degrees(believed.theta - math.pi / 2)) < 2.0
    assert abs(believed.x - x0) < 0.04
    # without learning, the 1.8 m beyond the known walls turn the heading by their whole drift
    blind, unlearnt = drive_with_mismatched_wheels(False, drift, 5.4)
    assert blind.drift == 0.0
    assert abs(math.degrees(unlearnt.theta - math.pi / 2)) > 5.0
    assert abs(unlearnt.x - x0) > 0.12  # believed 12 cm off the line: a wall too near


def test_learning_nothing_leaves_the_three_state_filter():
    config = CFG.localiser.model_copy(update={"learn_drift": False})
    loc = Localiser(config, CFG.robot.ir_sensors, GEOMETRY, BEAM)
    m = corridor()
    truth = at((1, 1), Heading.N, dx=0.015)
    believed = at((1, 1), Heading.N)
    for _ in range(20):
        moved = Pose(believed.x, believed.y + 0.01, believed.theta + 0.002)
        loc.predict(believed, moved)
        assert loc.compensate(believed, moved) is moved
        believed = loc.correct(m, moved, ranges(m, truth))
    assert loc.drift == 0.0
    assert all(v == 0.0 for v in loc.P[3]) and all(row[3] == 0.0 for row in loc.P)


def _post_map() -> GridMap:
    """A wall between (0, 0) and (1, 0): its post at the grid corner (0.45, 0.45)."""
    m = GridMap(3, 3, (0, 0))
    m.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 3)
    return m


@pytest.mark.parametrize("posts", [True, False])
def test_a_post_passed_on_a_diagonal_fixes_the_pose_along_the_sensor_ray(posts):
    """On a diagonal the side sensors look along the grid: no wall is near, and the pose after
    the eighth turn was 3 cm off while the filter's σ said under 1 cm, so the body hit a post.
    The post itself, read by the right sensor (pointing east from a heading of 45°), shows where
    the robot is along the ray; off a diagonal the same reading, at a grid corner, is not used."""
    m = _post_map()
    loc = Localiser(CFG.localiser, CFG.robot.ir_sensors, GEOMETRY, BEAM, 10.0)
    right = next(s for s in CFG.robot.ir_sensors if s.angle_deg < 0)
    heading = math.pi / 4
    # the post on the right sensor's axis, 12.5 cm from it: the true pose
    sx = 0.45 - HALF_T - 0.125
    truth = Pose(sx - right.radius_m, 0.45, heading)
    believed = Pose(truth.x + 0.025, truth.y, heading)  # 2.5 cm on along the ray
    out = loc.correct(m, believed, (70.0, 70.0, 12.5), posts=posts)
    if posts:
        assert abs(out.x - truth.x) < 0.6 * 0.025
        assert loc.post_fixes == 1
    else:
        assert out == believed and loc.post_fixes == 0


def test_a_range_at_the_sensors_floor_is_not_a_fix_on_a_diagonal():
    """A range clamped at 10 cm reads the robot farther off than it is: taken as a fix there,
    it steered the robot on towards the post."""
    m = _post_map()
    loc = Localiser(CFG.localiser, CFG.robot.ir_sensors, GEOMETRY, BEAM, 10.0)
    right = next(s for s in CFG.robot.ir_sensors if s.angle_deg < 0)
    believed = Pose(0.45 - HALF_T - 0.11 - right.radius_m, 0.45, math.pi / 4)
    out = loc.correct(m, believed, (70.0, 70.0, 10.0), posts=True)
    assert out == believed and loc.used == 0


@pytest.mark.parametrize("dx", [0.05, 0.08])
def test_a_lateral_error_both_side_cones_reject_is_pulled_back_while_the_front_agrees(dx):
    """CiberRato's cones, the robot ``dx`` off sideways in a corridor with a wall ahead.

    Both side ranges read past the gate; the front one, along the error, still agrees.
    Doubt used to grow only when every range was rejected, so the pose stayed wrong for
    good: a stalled real-simulator run drove along a wall it believed 10 cm away, and its
    reflex and its path took turns there for 20 s.  Most ranges rejected is doubt enough.
    """
    sensors = ciberrato_like()
    m = corridor()
    m.set_connection((1, 2), Heading.N, EdgeState.OCCUPIED, 3)
    loc = Localiser(CFG.localiser, sensors, GEOMETRY, BEAM)
    truth = at((1, 2), Heading.N, dx=dx, dy=-0.10)
    believed = at((1, 2), Heading.N, dy=-0.10)
    for _ in range(30):
        believed = loc.correct(m, believed, cone_ranges(m, truth, sensors))
    assert believed.x == pytest.approx(truth.x, abs=0.005)
    assert loc.reacquired >= 1


def test_one_range_against_one_is_no_reason_to_doubt():
    """The MR32's three narrow sensors in a corridor: one side misreads by 15 cm (a post, a
    reflection), the other agrees.  Counted as doubt, one against one made the filter widen
    itself over a single misread and lose the robot (``8x8-tree-a``, seed 6, high noise)."""
    m = corridor()
    loc = Localiser(CFG.localiser, CFG.robot.ir_sensors, GEOMETRY, BEAM)
    pose = at((1, 1), Heading.N, dy=-0.12)
    left, front, right = ranges(m, pose)
    for _ in range(20):
        pose = loc.correct(m, pose, (left + 15, front, right))
    assert loc.reacquired == 0
    assert pose.x == pytest.approx(at((1, 1), Heading.N).x, abs=0.003)
