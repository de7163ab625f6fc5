"""Whole-runtime figures: speed factor, sensor-to-motor latency, replan time, strategies.

    python benchmarks/bench_runtime.py [--seeds N] [--jobs N]

Every figure comes from this one run, side by side, on the machine printed at
the top (the development machine is shared and noisy: compare ratios within
one run, not across runs).
"""

from __future__ import annotations

import argparse
import asyncio
import os
import platform
import statistics
import sys
import timeit

from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.planner import nearest_unexplored, path_home, prove_route
from pathfinder.commands.bench import aggregate, run_jobs
from pathfinder.maze.files import builtin_names, load_builtin
from pathfinder.maze.generate import generate_maze
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.types import EdgeState, Heading


def machine() -> str:
    return (
        f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cpus, "
        f"Python {platform.python_version()}, {platform.system()} {platform.release()}"
    )


def speed_and_latency(seeds: int) -> None:
    print("\n## Full headless runs (lockstep, every actor, 40 ms robot cycle)")
    print(
        f"{'maze':14} {'seed':>4} {'robot s':>8} {'wall s':>7} {'speed':>7} {'cpu speed':>9} "
        f"{'lat p50':>8} {'lat p99':>8}"
    )
    speeds, cpu_speeds, p50s, p99s = [], [], [], []
    for name in ("8x8-loops-a", "8x8-open", "lab-8x8", "16x16-loops"):
        for seed in range(1, seeds + 1):
            s = asyncio.run(headless_run(SimSource(load_builtin(name), seed=seed), RunConfig()))
            lat = s["latency"]
            speeds.append(s["speed_factor"])
            cpu_speeds.append(s["cpu_speed_factor"])
            p50s.append(lat["p50_ms"])
            p99s.append(lat["p99_ms"])
            print(
                f"{name:14} {seed:>4} {s['sim_time_s']:>8.1f} {s['wall_time_s']:>7.2f} "
                f"{s['speed_factor']:>6.0f}x {s['cpu_speed_factor']:>8.0f}x "
                f"{lat['p50_ms']:>6.3f}ms {lat['p99_ms']:>6.3f}ms"
            )
    print(
        f"speed factor (robot time / wall time): mean {statistics.fmean(speeds):.0f}x, "
        f"min {min(speeds):.0f}x (aim >= 200x)"
    )
    print(
        f"  per CPU second of this process (insensitive to other load): mean "
        f"{statistics.fmean(cpu_speeds):.0f}x, min {min(cpu_speeds):.0f}x"
    )
    print(
        f"sensor-to-motor latency inside the runtime: p50 {statistics.median(p50s):.3f} ms, "
        f"p99 {statistics.median(p99s):.3f} ms (median over runs)"
    )


def known_map(width: int, height: int, seed: int, fraction: float) -> GridMap:
    maze = generate_maze(width, height, seed=seed, loop_fraction=0.1)
    m = GridMap(width, height, maze.start)
    cells = list(maze.cells())
    for i, cell in enumerate(cells):
        if i / len(cells) > fraction:
            break
        m.visit(cell)
        for side in Heading:
            m.set_connection(
                cell, side, EdgeState.OCCUPIED if maze.has_wall(cell, side) else EdgeState.FREE, 3
            )
    m.mark_target(cells[int(len(cells) * fraction) - 1])
    return m


def replan() -> None:
    print("\n## Replan time (Dijkstra over (cell, heading) states)")
    print(
        f"{'map':8} {'known':>6} {'path home':>10} {'nearest unexplored':>19} "
        f"{'proof (2 searches)':>19}"
    )
    for size in (8, 32):
        for fraction in (0.5, 1.0):
            m = known_map(size, size, 1, fraction)
            far = next(iter(m.targets))
            n = 200 if size == 8 else 20
            home = (
                timeit.timeit(lambda m=m, far=far: path_home(m, far, heading=Heading.N), number=n)
                / n
            )
            near = (
                timeit.timeit(
                    lambda m=m: nearest_unexplored(m, m.start, heading=Heading.N), number=n
                )
                / n
            )
            proof = timeit.timeit(lambda m=m: prove_route(m, m.targets), number=n) / n
            print(
                f"{size}x{size:<5} {fraction:>6.0%} {home * 1e3:>8.2f}ms "
                f"{near * 1e3:>17.2f}ms {proof * 1e3:>17.2f}ms"
            )


def strategies(seeds: int, jobs: int) -> None:
    print("\n## Strategies side by side (default noise, example mazes)")
    mazes = [n for n in builtin_names() if not n.endswith(".xml")]
    work = [
        (m, seed, "default", s, None)
        for s in ("proven", "paper")
        for m in mazes
        for seed in range(1, seeds + 1)
    ]
    results = run_jobs(work, jobs)
    print(
        f"{'strategy':8} {'runs':>4} {'home':>6} {'return/shortest':>16} {'worst':>6} "
        f"{'explore':>8} "
        f"{'prove':>6} {'robot s':>8} {'map err':>7}"
    )
    for s in ("proven", "paper"):
        a = aggregate([r for r in results if r["strategy"] == s])
        print(
            f"{s:8} {a['runs']:>4} {a['success']:>6.0%} {a['return_ratio']:>16.3f} "
            f"{a['return_ratio_max']:>6.2f} {a['explore_cells']:>8.1f} {a['prove_cells']:>6.1f} "
            f"{a['sim_time_s']:>8.0f} {a['map_errors']:>7}"
        )
    loopy = [
        r for r in results if "loops" in r["maze"] or "open" in r["maze"] or "lab" in r["maze"]
    ]
    for s in ("proven", "paper"):
        a = aggregate([r for r in loopy if r["strategy"] == s])
        print(
            f"  on mazes with loops only, {s}: return/shortest {a['return_ratio']:.3f} "
            f"(worst {a['return_ratio_max']:.2f})"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    print(f"# Pathfinder runtime benchmark\nmachine: {machine()}")
    speed_and_latency(args.seeds)
    replan()
    strategies(args.seeds, args.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
