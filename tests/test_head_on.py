"""Two robots head-on in a one-cell corridor of ours, on our CiberRato emulator."""

from __future__ import annotations

import pytest
from ciberrato_support import meet_in_the_corridor

from pathfinder.testing.ciberrato_runs import RobotRun


def _run(width: int, seed: int, coming_cm: float) -> list[RobotRun]:
    return meet_in_the_corridor(width, seed, coming_cm=coming_cm)


@pytest.mark.parametrize(("width", "seed"), [(7, 1)])
def test_robots_met_head_on_brake_for_each_other(width: int, seed: int) -> None:
    # Each drives into the corridor towards a side not yet seen, the other robot beyond
    # it: that reads like the wall that may stand there until 10-15 cm off, too late to
    # brake from exploring speed.  A range falling faster than the robot drives is
    # something coming (obstacles.coming_cm): both brake, and neither touches the other.
    without = _run(width, seed, 0.0)
    assert all(run.collisions >= 1 for run in without)  # they met at speed, and touched
    runs = _run(width, seed, 3.0)
    for run in runs:
        assert run.summary["outcome"] == "home", (run.robot_id, run.logs)
        assert run.collisions == 0, (run.robot_id, run.collisions)
