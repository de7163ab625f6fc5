"""Two robots head-on in a one-cell corridor: stopped at once, not ramped into each other.

``obstacles.head_on_cm`` (docs/agent.md, seventeenth and twenty-first rounds).
"""

from __future__ import annotations

from functools import cache

from agent_helpers import GEOMETRY, at, open_all
from ciberrato_support import meet_in_the_corridor

from pathfinder.agent.config import ObstacleConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.obstacles import ObstacleWatch
from pathfinder.config import RobotConfig
from pathfinder.testing.ciberrato_runs import RobotRun
from pathfinder.types import EdgeState, Heading


def _closing(head_on_cm: float, step_m: float, ranges: tuple[float, ...]) -> list[bool]:
    """A robot in (0, 0) driving east ``step_m`` a cycle; the front sensor reads ``ranges``."""
    gmap = GridMap(4, 1, (0, 0))
    open_all(gmap)
    gmap.set_connection((2, 0), Heading.E, EdgeState.UNDEFINED, 3)
    watch = ObstacleWatch(ObstacleConfig(head_on_cm=head_on_cm), GEOMETRY, RobotConfig().ir_sensors)
    seen = []
    for k, cm in enumerate(ranges):
        watch.update(gmap, at((0, 0), Heading.E, dx=k * step_m), (70.0, cm, 70.0))
        seen.append(watch.closing)
    return seen


class TestClosing:
    def test_a_range_falling_faster_than_the_robot_drives_is_closing(self) -> None:
        # 3 cm a cycle driven, 7 cm a cycle fallen: the other robot drives 4 cm a cycle at it
        # (the watch starts on its second cycle, and closing needs coming_cycles more)
        ranges = (40.0, 33.0, 26.0, 19.0, 12.0)
        assert _closing(22.0, 0.03, ranges) == [False, False, False, True, True]

    def test_a_wall_driven_at_is_not_closing(self) -> None:
        # the range falls by what the robot drives, a little more now and then (noise)
        assert _closing(22.0, 0.03, (40.0, 37.0, 33.5, 31.0, 27.5)) == [False] * 5

    def test_off_nothing_is_closing(self) -> None:
        assert _closing(0.0, 0.03, (40.0, 33.0, 26.0, 19.0, 12.0)) == [False] * 5


@cache
def _run(width: int, seed: int, head_on_cm: float) -> list[RobotRun]:
    return meet_in_the_corridor(width, seed, head_on_cm=head_on_cm)


def test_two_robots_met_head_on_in_a_corridor_stop_apart() -> None:
    # Robot 2 finds the target first and drives home west along the corridor on its known
    # route while robot 1 comes east exploring: each sees the other only about 20 cm off,
    # and ramping down at the slew limit they touch.  Seen coming (its range falling faster
    # than the robot drives), each stops at once and neither touches the other.
    without = _run(11, 1, 0.0)
    assert [run.collisions for run in without] == [1, 1]  # they met at speed
    for run in _run(11, 1, 22.0):
        assert run.summary["outcome"] == "home", (run.robot_id, run.logs)
        assert run.collisions == 0, (run.robot_id, run.collisions)
