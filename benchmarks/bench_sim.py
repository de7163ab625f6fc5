"""Simulator throughput: cycles per second of ``World.step`` + ``World.read_sensors``.

A random walk through the maze's cells drives the robot once to record a
realistic command sequence (straights, turns on the spot); the timed runs
replay it on fresh worlds of the same seed, so only the simulator is on the
clock, and since the world is deterministic they follow the same path.

    python benchmarks/bench_sim.py [--cycles 20000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import time

from bench_support import machine

from pathfinder.config import SimConfig
from pathfinder.maze.files import load_builtin
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze
from pathfinder.sim.world import World
from pathfinder.types import wrap_angle

ARRIVED_M = 0.04  # the walk picks its next cell this close to the current goal's centre
TURN_RAD = 0.25  # heading errors beyond this are turned out on the spot
TURN_CMD = 30
CRUISE_CMD = 60
STEER_GAIN = 40.0  # command difference per radian of heading error
SEED = 1


def record_commands(maze: Maze, config: SimConfig, cycles: int) -> list[tuple[int, int]]:
    """A random walk from cell centre to cell centre, steered by the true pose (a workload
    generator only: it may peek at the truth), turning on the spot at corners."""
    world = World(maze, config, SEED)
    rng = random.Random(SEED)
    commands: list[tuple[int, int]] = []
    here, goal = maze.start, maze.start
    for _ in range(cycles):
        world.read_sensors()  # unused, but it draws noise: replays must call it too
        pose = world.true_pose
        gx, gy = config.arena.centre(goal)
        if math.hypot(gx - pose.x, gy - pose.y) < ARRIVED_M:
            options = [c for c in maze.open_neighbours(goal) if c != here] or [here]
            here, goal = goal, rng.choice(options)
            gx, gy = config.arena.centre(goal)
        error = wrap_angle(math.atan2(gy - pose.y, gx - pose.x) - pose.theta)
        if abs(error) > TURN_RAD:
            turn = TURN_CMD if error > 0 else -TURN_CMD
            cmd = (-turn, turn)
        else:
            steer = round(STEER_GAIN * error)
            cmd = (CRUISE_CMD - steer, CRUISE_CMD + steer)
        commands.append(cmd)
        world.step(*cmd)
    return commands


def time_replay(
    maze: Maze, config: SimConfig, commands: list[tuple[int, int]]
) -> tuple[float, World]:
    """Cycles per second; calls come in the recording's order, so the path is the same."""
    world = World(maze, config, SEED)
    step, read = world.step, world.read_sensors
    start = time.perf_counter()
    for left, right in commands:
        read()
        step(left, right)
    elapsed = time.perf_counter() - start
    return len(commands) / elapsed, world


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    print(f"machine: {machine()}")
    config = SimConfig()
    mazes = {
        "8x8 (8x8-loops-a)": load_builtin("8x8-loops-a"),
        "32x32 (generate_maze seed 1)": generate_maze(32, 32, seed=1, loop_fraction=0.1),
    }
    for label, maze in mazes.items():
        commands = record_commands(maze, config, args.cycles)
        timed = [time_replay(maze, config, commands) for _ in range(args.repeat)]
        runs = [rate for rate, _ in timed]
        world = timed[-1][1]
        print(
            f"{label}: {args.cycles} cycles x {args.repeat}: "
            f"median {statistics.median(runs):,.0f} cycles/s "
            f"(min {min(runs):,.0f}, max {max(runs):,.0f}); "
            f"{world.distance_travelled_m:.0f} m driven, {world.collisions} collisions"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
