import math

import pytest

from pathfinder.agent.config import MotionConfig
from pathfinder.agent.motion import SlewLimiter, WheelTargets, curve, rotate_in_place, straight_line
from pathfinder.types import Pose

CFG = MotionConfig()


def test_slew_limits_change_to_five_per_cycle():
    s = SlewLimiter(5)
    seq = [s.update(WheelTargets(20, 20)) for _ in range(5)]
    assert seq == [(5, 5), (10, 10), (15, 15), (20, 20), (20, 20)]


def test_the_side_that_changes_more_sets_the_pace():
    s = SlewLimiter(5)
    seq = [s.update(WheelTargets(50, 10)) for _ in range(11)]
    # the left wheel needs 50, the right 10: the right follows at a fifth of the pace
    assert seq[:4] == [(5, 1), (10, 2), (15, 3), (20, 4)]
    assert seq[9] == (50, 10)
    assert seq[10] == (50, 10)


def test_slew_reverses_through_zero_and_clamps():
    s = SlewLimiter(5)
    s.left = s.right = 10
    assert [s.update(WheelTargets(-10, 10)) for _ in range(4)] == [
        (5, 10),
        (0, 10),
        (-5, 10),
        (-10, 10),
    ]
    s = SlewLimiter(5)
    s.left = s.right = 98
    assert s.update(WheelTargets(150, 150)) == (100, 100)


def test_rotate_in_place_turns_the_short_way():
    targets, done = rotate_in_place(0.0, math.pi / 2, CFG)  # turn left
    assert not done and targets.left < 0 < targets.right
    targets, done = rotate_in_place(0.1, -3.0, CFG)  # −171° is shorter the right way
    assert targets.left > 0 > targets.right
    assert rotate_in_place(0.0, 0.01, CFG) == (WheelTargets(0, 0), True)


def test_straight_line_steers_back_onto_the_line():
    # the line runs north along x = 0.225; the robot is 3 cm east of it, facing north
    targets, done = straight_line(
        Pose(0.255, 0.3, math.pi / 2), (0.225, 0.225), (0.225, 0.675), CFG
    )
    assert not done
    assert targets.right > targets.left  # steer left, towards the line
    assert targets.left > 0


def test_straight_line_slows_near_the_goal_and_stops_there():
    far, _ = straight_line(Pose(0.225, 0.3, math.pi / 2), (0.225, 0.225), (0.225, 1.125), CFG)
    near, _ = straight_line(Pose(0.225, 1.05, math.pi / 2), (0.225, 0.225), (0.225, 1.125), CFG)
    assert far.left == pytest.approx(CFG.cruise)
    assert near.left < far.left
    assert straight_line(Pose(0.225, 1.12, math.pi / 2), (0.225, 0.225), (0.225, 1.125), CFG)[1]


def test_curve_wheel_ratio():
    assert curve(40, math.inf, 0.165) == WheelTargets(40, 40)
    c = curve(40, 0.5, 0.165)
    assert c.right > c.left
    assert (c.left + c.right) / 2 == pytest.approx(40)
    assert c.right / c.left == pytest.approx((0.5 + 0.0825) / (0.5 - 0.0825))
