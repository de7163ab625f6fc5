"""A wandering obstacle in our simulator: seen by the IR, a collision to drive into, seeded."""

from __future__ import annotations

import math

from pathfinder.config import SimConfig
from pathfinder.maze.files import load_builtin
from pathfinder.sim.world import World
from pathfinder.types import Pose


def _world(wanderers: int = 1, seed: int = 3) -> World:
    return World(load_builtin("8x8-open"), SimConfig(wanderers=wanderers), seed)


def test_it_walks_cell_to_cell_through_open_sides_only() -> None:
    world = _world()
    (w,) = world.wanderers
    seen = {w.cell}
    for _ in range(2000):
        world.step(0.0, 0.0)
        assert world.maze.contains(w.cell)
        seen.add(w.cell)
    assert len(seen) > 5  # it gets around


def test_the_ir_sees_it_and_driving_into_it_is_a_collision() -> None:
    world = _world(wanderers=1)
    (w,) = world.wanderers
    w.speed_mps = 0.0  # stand still
    cell = world.config.arena.cell_m
    w.x, w.y = world.config.arena.centre((3, 3))
    world.teleport(Pose(w.x - cell, w.y, 0.0))  # one cell west of it, facing it
    _left, front, _right = world.ir.distances(w.x - cell, w.y, 1.0, 0.0, world.wanderers)
    front_radius = next(s for s in world.config.robot.ir_sensors if s.name == "front").radius_m
    assert front is not None
    assert math.isclose(front, cell - w.radius_m - front_radius, abs_tol=0.01)
    assert world.collisions == 0
    for _ in range(200):
        world.step(60.0, 60.0)
    assert world.collisions >= 1
    assert world.true_pose.x < w.x - w.radius_m  # it stopped at the obstacle


def test_none_by_default_and_the_world_draws_the_same_numbers() -> None:
    plain = World(load_builtin("8x8-open"), SimConfig(), 3)
    assert plain.wanderers == []
    with_one = _world(wanderers=1)
    for world in (plain, with_one):
        world.step(40.0, 40.0)
    assert plain.normals.take(4) == with_one.normals.take(4)  # its own generator


def test_it_waits_for_the_robot_rather_than_push_it_then_turns_back() -> None:
    world = _world()
    (w,) = world.wanderers
    radius = world.config.robot.body_radius_m
    gx, gy = world.config.arena.centre(w.goal)
    # the robot stands just ahead of it, on its way to the next cell
    ux, uy = gx - w.x, gy - w.y
    norm = math.hypot(ux, uy)
    rx, ry = w.x + ux / norm * (w.radius_m + radius + 0.05), w.y + uy / norm * 0.0
    if abs(uy) > abs(ux):
        rx, ry = w.x, w.y + uy / norm * (w.radius_m + radius + 0.05)
    start, goal = (w.x, w.y), w.goal
    w.advance(0.5, rx, ry, radius)
    assert (w.x, w.y) == start  # waited
    w.advance(0.6, rx, ry, radius)
    assert w.goal != goal  # and after a second turned back
