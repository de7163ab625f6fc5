from agent_helpers import at, perception

from pathfinder.agent.config import SurveyConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.survey import Surveyor
from pathfinder.config import ArenaConfig
from pathfinder.types import EdgeState, Heading


def test_side_and_approach_looks_while_driving_into_a_cell():
    m = GridMap(3, 3, (1, 0))
    s = Surveyor(SurveyConfig(), ArenaConfig())
    for ahead in (0.15, 0.12, 0.10, 0.08):
        pose = at((1, 1), Heading.N, dy=-ahead)
        # left wall ≈20 cm, right open, far (north) wall 11.5 cm beyond the centre
        s.observe(m, perception(pose, (20.0, 11.5 + ahead * 100, 45.0)), pose, 0)
    pose = at((1, 1), Heading.N, dy=-0.03)
    s.observe(m, perception(pose, (20.0, 14.5, 45.0)), pose, 0)  # past the windows: verdicts
    assert m.connection((1, 1), Heading.W) is EdgeState.OCCUPIED
    assert m.connection((1, 1), Heading.E) is EdgeState.FREE
    assert m.connection((1, 1), Heading.N) is EdgeState.OCCUPIED


def test_ambiguous_readings_decide_nothing():
    m = GridMap(3, 3, (1, 0))
    s = Surveyor(SurveyConfig(), ArenaConfig())
    for ahead in (0.15, 0.12, 0.10, 0.08, 0.03):
        pose = at((1, 1), Heading.N, dy=-ahead)
        s.observe(m, perception(pose, (28.5, 70.0, 28.5)), pose, 0)
    assert m.connection((1, 1), Heading.W) is EdgeState.UNDEFINED
    assert m.connection((1, 1), Heading.E) is EdgeState.UNDEFINED


def test_front_look_needs_the_robot_settled_at_the_centre():
    m = GridMap(3, 3, (1, 1))
    s = Surveyor(SurveyConfig(), ArenaConfig())
    pose = at((1, 1), Heading.E)
    s.observe(m, perception(pose, (70, 11.5, 70)), pose, still_cycles=1)
    assert m.connection((1, 1), Heading.E) is EdgeState.UNDEFINED
    s.observe(m, perception(pose, (70, 11.5, 70)), pose, still_cycles=5)
    assert m.connection((1, 1), Heading.E) is EdgeState.OCCUPIED
    assert m.confidence((1, 1), Heading.E) == 3


def test_no_looks_while_turning():
    m = GridMap(3, 3, (1, 1))
    s = Surveyor(SurveyConfig(), ArenaConfig())
    pose = at((1, 1), Heading.E)
    turning = type(pose)(pose.x, pose.y, pose.theta + 0.5)
    s.observe(m, perception(turning, (70, 11.5, 70)), turning, still_cycles=9)
    assert m.undefined_sides((1, 1)) == [Heading.N, Heading.E, Heading.S, Heading.W]
