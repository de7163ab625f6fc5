"""The fast wall grid against a brute-force model built straight from the maze walls."""

from __future__ import annotations

import itertools
import math
import random

import pytest

from pathfinder.config import ArenaConfig
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze
from pathfinder.sim.raycast import Rect, WallGrid, distance_to_rect
from pathfinder.types import Heading

ARENA = ArenaConfig()
C = ARENA.cell_m
H = ARENA.wall_thickness_m / 2


def reference_rects(maze: Maze) -> list[Rect]:
    """Each wall as one rectangle, lengthened by half a thickness at both ends (the posts)."""
    rects: list[Rect] = []
    for y, row in enumerate(maze.horizontal):
        for x, wall in enumerate(row):
            if wall:
                rects.append((x * C - H, y * C - H, (x + 1) * C + H, y * C + H))
    for y, row in enumerate(maze.vertical):
        for x, wall in enumerate(row):
            if wall:
                rects.append((x * C - H, y * C - H, x * C + H, (y + 1) * C + H))
    return rects


def slab_hit(x: float, y: float, dx: float, dy: float, rect: Rect) -> float:
    """Entry distance of a ray into a rectangle (inf when it misses, 0 from inside)."""
    t0, t1 = 0.0, math.inf
    for o, d, lo, hi in ((x, dx, rect[0], rect[2]), (y, dy, rect[1], rect[3])):
        if d == 0.0:
            if not lo <= o <= hi:
                return math.inf
            continue
        a, b = (lo - o) / d, (hi - o) / d
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return t0 if t0 <= t1 else math.inf


@pytest.fixture(scope="module")
def maze() -> Maze:
    return generate_maze(6, 5, seed=7, loop_fraction=0.3)


def test_the_grid_is_exactly_the_union_of_walls_and_posts(maze: Maze) -> None:
    grid = WallGrid(maze, ARENA)
    rects = reference_rects(maze)
    rng = random.Random(1)
    for _ in range(3000):
        x = rng.uniform(-0.005, maze.width * C + 0.005)
        y = rng.uniform(-0.005, maze.height * C + 0.005)
        inside_ref = any(r[0] < x < r[2] and r[1] < y < r[3] for r in rects)
        inside_grid = any(r[0] < x < r[2] and r[1] < y < r[3] for r in grid.rectangles())
        assert inside_ref == inside_grid, (x, y)


def test_rays_agree_with_brute_force(maze: Maze) -> None:
    grid = WallGrid(maze, ARENA)
    rects = reference_rects(maze)
    rng = random.Random(2)
    checked = 0
    while checked < 2000:
        x, y = rng.uniform(0, maze.width * C), rng.uniform(0, maze.height * C)
        if any(distance_to_rect(x, y, r) == 0.0 for r in rects):
            continue
        a = rng.uniform(-math.pi, math.pi)
        if checked < 40:
            a = rng.choice((0.0, math.pi / 2, math.pi, -math.pi / 2))  # axis-parallel rays too
        dx, dy = math.cos(a), math.sin(a)
        limit = rng.choice((0.8, 5.0))
        expected = min(min(slab_hit(x, y, dx, dy, r) for r in rects), limit)
        assert grid.cast(x, y, dx, dy, limit) == pytest.approx(expected, abs=1e-9), (x, y, a)
        checked += 1


def test_circle_overlap_agrees_with_distance_to_every_wall(maze: Maze) -> None:
    grid = WallGrid(maze, ARENA)
    rects = reference_rects(maze)
    rng = random.Random(3)
    for _ in range(3000):
        x, y = rng.uniform(0, maze.width * C), rng.uniform(0, maze.height * C)
        r = rng.uniform(0.02, 0.2)
        nearest = min(distance_to_rect(x, y, rect) for rect in rects)
        if abs(nearest - r) < 1e-9:
            continue  # touching: either answer is a rounding matter
        assert grid.overlaps_circle(x, y, r) == (nearest < r), (x, y, r)


def test_known_distances_in_one_cell() -> None:
    maze = Maze.from_walls(1, 1, [])
    grid = WallGrid(maze, ARENA)
    centre = C / 2
    free = C / 2 - H  # centre to the inner face of any side wall
    assert grid.cast(centre, centre, 0.0, 1.0, 5.0) == pytest.approx(free)
    assert grid.cast(centre, centre, -1.0, 0.0, 5.0) == pytest.approx(free)
    assert grid.cast(centre, centre, 0.0, -1.0, 0.1) == pytest.approx(0.1)  # capped at the limit
    assert grid.cast(0.0, centre, 1.0, 0.0, 5.0) == 0.0  # starting inside the west wall
    assert not grid.overlaps_circle(centre, centre, free)  # touching all four walls is allowed
    assert grid.overlaps_circle(centre, centre, free + 1e-6)


def test_posts_close_wall_ends_only_where_a_wall_meets_the_corner() -> None:
    # 2 x 2 with one interior wall: east side of (0, 0).  The centre corner gets a post.
    maze = Maze.from_walls(2, 2, [((0, 0), Heading.E)])
    grid = WallGrid(maze, ARENA)
    # A ray along the wall line from the north-east cell, heading south, hits the post top.
    assert grid.cast(C, 1.5 * C, 0.0, -1.0, 5.0) == pytest.approx(0.5 * C - H)
    # Without that wall there is no post, and the same ray crosses to the outer wall.
    open_grid = WallGrid(Maze.from_walls(2, 2, []), ARENA)
    assert open_grid.cast(C, 1.5 * C, 0.0, -1.0, 5.0) == pytest.approx(1.5 * C - H)


def test_too_thick_walls_are_refused() -> None:
    with pytest.raises(ValueError, match="wall_thickness_m"):
        WallGrid(Maze.from_walls(1, 1, []), ArenaConfig(cell_m=0.1, wall_thickness_m=0.15))


def test_a_fan_reads_exactly_what_its_rays_read_one_by_one_in_any_order(maze: Maze) -> None:
    # The IR cone: the same float as casting each ray capped at the best so far, from
    # anywhere (inside walls and outside the arena too) and for axis-parallel rays.
    grid = WallGrid(maze, ARENA)
    rng = random.Random(4)
    rays = tuple((math.cos(d), math.sin(d)) for d in (-0.2, 0.0, 0.2))
    for i in range(3000):
        x = rng.uniform(-0.01, maze.width * C + 0.01)
        y = rng.uniform(-0.01, maze.height * C + 0.01)
        a = rng.choice((0.0, math.pi / 2, math.pi)) if i < 100 else rng.uniform(-math.pi, math.pi)
        c, s = math.cos(a), math.sin(a)
        limit = rng.choice((0.3, 0.8, 5.0))
        best = limit
        for rx, ry in rays:
            d = grid.cast(x, y, c * rx - s * ry, s * rx + c * ry, best)
            best = min(best, d)
        assert grid.cast_fan(x, y, c, s, rays, limit) == best, (x, y, a, limit)
        # and in any order of its rays (the simulator casts the one on the axis first)
        for order in itertools.permutations(rays):
            assert grid.cast_fan(x, y, c, s, order, limit) == best, (x, y, a, limit, order)
