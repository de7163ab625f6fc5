"""The simulator's random stream is numpy's ``Generator(PCG64(seed))``, with or without numpy.

A compiled wheel draws it with the C module ``pathfinder.sim._normals`` (checked
against numpy in tests/test_compiled.py, which builds that wheel); what both
installs share is checked here: the seeding that turns a run's seed into PCG64's
starting state, and the numpy fallback that the source tree runs on.
"""

from __future__ import annotations

import numpy as np
import pytest

from pathfinder.config import SimConfig
from pathfinder.limits import SEED_MAX
from pathfinder.maze.files import load_builtin
from pathfinder.sim.robot import SimRobot
from pathfinder.sim.world import NumpySource, pcg64_state, random_source

# One-word, multi-word and pool-overflowing (more than 4 words) seeds: each takes
# another branch of SeedSequence's entropy mixing.
SEEDS = [0, 1, 2, 12345, SEED_MAX, 2**32, 2**64 + 5, 2**127 + 99, 2**160 - 1, 7 * 2**200 + 3]


@pytest.mark.parametrize("seed", SEEDS)
def test_pcg64_state_is_the_one_numpy_seeds(seed: int) -> None:
    numpy_state = np.random.PCG64(seed).state["state"]
    assert pcg64_state(seed) == (numpy_state["state"], numpy_state["inc"])


def test_a_negative_seed_is_refused_like_numpy_refuses_it() -> None:
    with pytest.raises(ValueError, match="non-negative"):
        pcg64_state(-1)
    with pytest.raises(ValueError):
        np.random.PCG64(-1)


def test_the_source_tree_falls_back_to_numpy_and_draws_its_stream() -> None:
    source = random_source(7)
    assert isinstance(source, NumpySource)
    rng = np.random.Generator(np.random.PCG64(7))
    assert source.standard_normal_block(5000) == rng.standard_normal(5000).tolist()
    drawn = source.integers(1, 2**32)
    assert type(drawn) is int
    assert drawn == rng.integers(1, 2**32)
    assert source.standard_normal_block(10) == rng.standard_normal(10).tolist()


def test_a_world_draws_its_wheels_then_the_robot_its_boot_id_from_one_stream() -> None:
    """The order numpy sees: a block of normals for the world, then the boot id."""
    maze = load_builtin("8x8-loops-a")
    config = SimConfig()
    robot = SimRobot(maze, config, seed=3)
    rng = np.random.Generator(np.random.PCG64(3))
    d_left, d_right, base = rng.standard_normal(4096)[:3]
    rc, nz = config.robot, config.noise
    assert robot.world.true_wheel_diameters == (
        rc.wheel_diameter_m * (1 + nz.wheel_diameter_sigma * d_left),
        rc.wheel_diameter_m * (1 + nz.wheel_diameter_sigma * d_right),
    )
    assert robot.world.true_wheel_base_m == rc.wheel_base_m * (1 + nz.wheel_base_sigma * base)
    assert robot.boot_id == rng.integers(1, 2**32)
    assert type(robot.boot_id) is int
