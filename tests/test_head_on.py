"""Two robots head-on in a one-cell corridor of ours, on our CiberRato emulator."""

from __future__ import annotations

import asyncio
import math

import pytest
from ciberrato_support import corridor_with_a_way_round

from pathfinder.ciberrato.emulator import StartPose
from pathfinder.runtime.run_config import RunConfig
from pathfinder.testing.ciberrato_runs import RobotRun, run_robots_on_emulator

_corridor = corridor_with_a_way_round


def _run(width: int, seed: int, coming_cm: float) -> list[RobotRun]:
    settings = RunConfig()
    settings = settings.model_copy(
        update={"obstacles": settings.obstacles.model_copy(update={"coming_cm": coming_cm})}
    )
    # robot 1 at the west end facing east, robot 2 at the east end facing west
    poses = [StartPose(1.0, 3.0, 0.0), StartPose(2.0 * (width - 1) + 1.0, 3.0, math.pi)]
    return asyncio.run(run_robots_on_emulator(_corridor(width), seed, poses, settings=settings))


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
