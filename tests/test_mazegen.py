"""The seeded maze generator: perfect mazes, loops, determinism."""

from __future__ import annotations

import pytest

from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze, MazeError
from pathfinder.types import Heading


def open_connections(maze: Maze) -> int:
    """Interior connections without a wall, each counted once."""
    return sum(
        1
        for cell in maze.cells()
        for side in (Heading.E, Heading.N)
        if maze.contains(side.step(cell)) and not maze.has_wall(cell, side)
    )


def interior_walls(width: int, height: int) -> int:
    return (width - 1) * height + width * (height - 1)


@pytest.mark.parametrize(("width", "height"), [(1, 1), (1, 9), (7, 1), (8, 8), (32, 32), (64, 64)])
def test_perfect_maze_is_a_spanning_tree(width: int, height: int) -> None:
    maze = generate_maze(width, height, seed=11)
    assert open_connections(maze) == width * height - 1
    assert len(maze.distances_from([maze.start])) == width * height


def test_boundary_is_closed() -> None:
    maze = generate_maze(16, 12, seed=2, loop_fraction=1.0)
    for x in range(16):
        assert maze.has_wall((x, 0), Heading.S) and maze.has_wall((x, 11), Heading.N)
    for y in range(12):
        assert maze.has_wall((0, y), Heading.W) and maze.has_wall((15, y), Heading.E)


def test_same_seed_same_maze_other_seed_other_maze() -> None:
    a = generate_maze(32, 32, seed=5, loop_fraction=0.1)
    assert a == generate_maze(32, 32, seed=5, loop_fraction=0.1)
    assert a.to_text() != generate_maze(32, 32, seed=6, loop_fraction=0.1).to_text()


def test_loops_remove_the_requested_share_of_walls() -> None:
    width = height = 16
    spare = interior_walls(width, height) - (width * height - 1)
    counts = [
        open_connections(generate_maze(width, height, seed=1, loop_fraction=f))
        for f in (0.0, 0.25, 1.0)
    ]
    assert counts == [
        width * height - 1,
        width * height - 1 + round(0.25 * spare),
        interior_walls(width, height),
    ]


def test_loops_shorten_the_way_home() -> None:
    tree = generate_maze(32, 32, seed=9, target=(31, 31))
    loopy = generate_maze(32, 32, seed=9, target=(31, 31), loop_fraction=0.3)
    assert loopy.shortest_return_length() < tree.shortest_return_length()


def test_default_target_is_the_farthest_cell() -> None:
    maze = generate_maze(12, 9, seed=4, start=(5, 4))
    distance = maze.distances_from([maze.start])
    assert maze.start == (5, 4)
    assert distance[maze.targets[0]] == max(distance.values())


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(MazeError, match="at least 1 x 1"):
        generate_maze(0, 4, seed=1)
    with pytest.raises(MazeError, match="loop_fraction"):
        generate_maze(4, 4, seed=1, loop_fraction=1.5)
    with pytest.raises(MazeError, match="outside"):
        generate_maze(4, 4, seed=1, start=(4, 0))
    with pytest.raises(MazeError, match="outside"):
        generate_maze(4, 4, seed=1, target=(0, 9))
