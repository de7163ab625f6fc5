"""Whole CiberRato runs on our emulator (lockstep): what a competitor is scored by.

For each lab and seed: outcome, cycles used of SimTime, collisions, the
simulator's score, return cells against the true shortest, robot time per
phase and the dead-reckoning error at the end (the agent's start→end
displacement against the true one).  The labs are the project's own: the
built-in ``lab-8x8.xml`` and 14×7 labs generated like the PathFinder ones
(start on the left, target on the right).  Robot time is deterministic for a
given seed; the emulator's noise has the PathFinder defaults.

    python benchmarks/bench_ciberrato_runs.py [--seeds 5] [--labs 5] [--frame start|arena]
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from bench_support import lab_14x7, machine
from ciberrato_runs import run_on_emulator

from pathfinder.maze.files import resolve_maze
from pathfinder.maze.model import Maze

LOOPS = (0.05, 0.15, 0.25)


def labs(count: int) -> list[Maze]:
    lab8 = resolve_maze("lab-8x8.xml", None, require_target=True)
    return [lab8, *(lab_14x7(seed, LOOPS) for seed in range(1, count + 1))]


async def main(args: argparse.Namespace) -> None:
    print(f"machine: {machine()}")
    print(
        f"{'lab':16} {'seed':>4} {'outcome':9} {'cycles':>6} {'coll':>4} {'score':>6} "
        f"{'ret/short':>9} {'target s':>8} {'prove s':>7} {'return s':>8} {'DR cm':>6}"
    )
    rows = []
    for maze in labs(args.labs):
        shortest = maze.shortest_return_length()
        for seed in range(1, args.seeds + 1):
            run = await run_on_emulator(maze, seed, frame=args.frame)
            s, c = run.summary, run.summary["ciberrato"] or {}
            t = s["phase_times"]

            def f(v: float | None) -> str:
                return "—" if v is None else f"{v:.1f}"

            rows.append(
                (
                    s["outcome"],
                    s["return_cells"] == shortest,
                    c.get("collisions") or 0,
                    c.get("score"),
                    c.get("cycles"),
                    s["sim_time_s"],
                    run,
                )
            )
            print(
                f"{maze.name:16} {seed:4} {s['outcome']:9} {c.get('cycles'):>6} "
                f"{c.get('collisions'):>4} {c.get('score'):>6} "
                f"{s['return_cells']:>4}/{shortest:<4} {f(t['to_target_s']):>8} "
                f"{f(t['proving_s']):>7} {f(t['return_s']):>8} "
                f"{run.dead_reckoning_error_m * 100:6.1f}",
                flush=True,
            )
    home = sum(r[0] == "home" for r in rows)
    shortest_ok = sum(r[0] == "home" and r[1] for r in rows)
    scores = [r[3] for r in rows if r[3] is not None]
    dr = [r[6].dead_reckoning_error_m * 100 for r in rows]
    latencies = sorted(ns for r in rows for ns in r[6].connection.latencies_ns)
    p50 = latencies[len(latencies) // 2] / 1e6
    p99 = latencies[int(len(latencies) * 0.99)] / 1e6
    print(
        f"\n{len(rows)} runs: home {home}, home by the shortest route {shortest_ok}, "
        f"collisions {sum(r[2] for r in rows)} (runs with >1: {sum(r[2] > 1 for r in rows)}), "
        f"median score {statistics.median(scores):.0f}, median cycles "
        f"{statistics.median(r[4] for r in rows):.0f}, median robot time "
        f"{statistics.median(r[5] for r in rows):.1f} s, dead reckoning median "
        f"{statistics.median(dr):.1f} cm / worst {max(dr):.1f} cm\n"
        f"Measures arrival → its Actions leaving, all {len(latencies)} cycles: "
        f"p50 {p50:.2f} ms, p99 {p99:.2f} ms"
    )


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--labs", type=int, default=5, help="generated 14x7 labs besides lab-8x8")
    p.add_argument("--frame", choices=("start", "arena"), default="start")
    asyncio.run(main(p.parse_args()))
