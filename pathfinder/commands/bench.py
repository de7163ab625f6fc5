"""``pathfinder bench``: many mazes × seeds × strategies in parallel processes, one table.

The table answers what a user tuning the agent asks: how often does it come
home, how close is the return to the true shortest, how long does exploring
take, does the map stay correct, and how fast does the simulation run.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import sys
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from pathfinder.agent.config import Strategy
from pathfinder.commands.run import add_agent_arguments, run_config
from pathfinder.config import NoisePreset
from pathfinder.errors import UsageError
from pathfinder.maze.files import builtin_names, resolve_maze
from pathfinder.runtime.run_config import RunConfig


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench", help="run many mazes and seeds; print a results table", description=__doc__
    )
    p.add_argument(
        "mazes",
        nargs="*",
        metavar="DIR|FILE",
        help="maze files, folders of them, or built-in names (default: all built-in)",
    )
    p.add_argument("--seeds", type=int, default=3, help="seeds 1…N per maze (default 3)")
    p.add_argument("--noise", choices=[n.value for n in NoisePreset], default="default")
    p.add_argument(
        "--strategy",
        default="proven",
        help="comma-separated strategies to compare: proven, paper (default proven)",
    )
    add_agent_arguments(p, strategy=False)
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel processes")
    p.add_argument("--max-sim-time", type=float, default=None, metavar="SECONDS")
    p.add_argument("--out", metavar="FILE", help="write every run's summary to this JSON report")
    p.set_defaults(handler=handle)


def expand(specs: list[str]) -> list[str]:
    """Maze specs: folders become their .txt / lab .xml files, names stay names."""
    if not specs:
        return [n for n in builtin_names() if not n.endswith(".xml")]
    out: list[str] = []
    for spec in specs:
        path = Path(spec)
        if path.is_dir():
            files = sorted(
                p
                for p in path.iterdir()
                if p.suffix == ".txt" or (p.suffix == ".xml" and not p.stem.endswith("-grid"))
            )
            if not files:
                raise UsageError(f"{spec}: no maze files (.txt or lab .xml) in this folder")
            out.extend(str(f) for f in files)
        else:
            out.append(spec)
    return out


def label(spec: str) -> str:
    """How a maze is named in the table: a built-in name, or the file's name with extension.

    ``lab-8x8.txt`` and ``lab-8x8.xml`` share a stem but are two rows.
    """
    return Path(spec).name


def one_run(
    maze_spec: str,
    seed: int,
    noise: str,
    strategy: str,
    max_sim_time: float | None,
    base: dict[str, Any] | None = None,
) -> dict[str, Any]:
    from pathfinder.runtime.headless import headless_run
    from pathfinder.runtime.source import SimSource

    maze = resolve_maze(maze_spec)
    config = RunConfig.model_validate(base or {}).model_copy(
        update={"strategy": Strategy(strategy)}
    )
    if max_sim_time is not None:
        config = config.model_copy(
            update={"runtime": config.runtime.model_copy(update={"max_sim_time_s": max_sim_time})}
        )
    summary = asyncio.run(
        headless_run(SimSource(maze, seed=seed, noise=NoisePreset(noise)), config)
    )
    summary.pop("ascii_map", None)
    summary.pop("map", None)
    summary["maze"] = label(maze_spec)
    summary["seed"] = seed
    return summary


def handle(args: argparse.Namespace) -> int:
    mazes = expand(args.mazes)
    for spec in mazes:
        resolve_maze(spec)  # bad files fail now, with their line, not inside a worker
    strategies = [s.strip() for s in args.strategy.split(",") if s.strip()]
    for s in strategies:
        if s not in Strategy.__members__:
            raise UsageError(
                f"unknown strategy {s!r}; choose from {', '.join(Strategy.__members__)}"
            )
    if args.seeds < 1 or args.jobs < 1:
        raise UsageError("--seeds and --jobs must be at least 1")
    if args.max_sim_time is not None and not args.max_sim_time > 0:
        raise UsageError("--max-sim-time must be positive")
    # the bench's --strategy is a list to compare; the rest configures every run alike
    shared = argparse.Namespace(config=args.config, time_limit=args.time_limit)
    base = run_config(shared).model_dump(mode="json")
    jobs = [
        (m, seed, args.noise, s, args.max_sim_time, base)
        for s in strategies
        for m in mazes
        for seed in range(1, args.seeds + 1)
    ]
    results = run_jobs(jobs, args.jobs)
    print(format_table(results))
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1))
        print(f"report: {args.out}")
    return 0 if all(r["outcome"] == "home" for r in results) else 1


def run_jobs(jobs: list[tuple], workers: int) -> list[dict[str, Any]]:
    """Every job, on ``workers`` processes; the results in a fixed order.

    The biggest mazes go first, so that the last jobs are short and no core
    idles while one long run finishes (longest-first scheduling); one worker
    runs in this process, without a pool to start and feed.
    """
    results: list[dict[str, Any]] = []
    if workers == 1:
        for done, job in enumerate(jobs, 1):
            results.append(one_run(*job))
            _progress(done, len(jobs))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(one_run, *job) for job in _longest_first(jobs)]
            for done, future in enumerate(as_completed(futures), 1):
                results.append(future.result())
                _progress(done, len(jobs))
    sys.stderr.write("\n")
    results.sort(key=lambda r: (r["strategy"], r["maze"], r["seed"]))
    return results


def _longest_first(jobs: list[tuple]) -> list[tuple]:
    """Jobs by their maze's cell count, biggest first (a run's length grows with it)."""
    cells: dict[str, int] = {}
    for spec in {job[0] for job in jobs}:
        maze = resolve_maze(spec)
        cells[spec] = maze.width * maze.height
    return sorted(jobs, key=lambda job: -cells[job[0]])


def _progress(done: int, total: int) -> None:
    width = 30
    filled = round(width * done / total)
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs")
    sys.stderr.flush()


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def _phase(rows: list[dict[str, Any]], key: str) -> float:
    return _median([v for r in rows if (v := (r.get("phase_times") or {}).get(key)) is not None])


def aggregate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """One table row: what a competitor tuning the agent compares, robot time first."""
    home = [r for r in rows if r["outcome"] == "home"]
    ratios = [
        r["return_cells"] / r["shortest_return_cells"]
        for r in home
        if r.get("shortest_return_cells")
    ]
    per_cell = [
        r["sim_time_s"] / moved
        for r in home
        if (moved := r["explore_cells"] + r["prove_cells"] + r["return_cells"])
    ]
    return {
        "runs": len(rows),
        "success": len(home) / len(rows),
        "return_ratio": statistics.fmean(ratios) if ratios else float("nan"),
        "return_ratio_max": max(ratios) if ratios else float("nan"),
        "explore_cells": statistics.fmean(r["explore_cells"] for r in rows),
        "prove_cells": statistics.fmean(r["prove_cells"] for r in rows),
        "sim_time_s": statistics.fmean(r["sim_time_s"] for r in rows),
        "median_s": _median([r["sim_time_s"] for r in rows]),
        "to_target_s": _phase(rows, "to_target_s"),
        "proving_s": _phase(rows, "proving_s"),
        "return_s": _phase(rows, "return_s"),
        "s_per_cell": _median(per_cell),
        "collisions": sum(r.get("collisions", 0) for r in rows),
        "recoveries": sum(r.get("recoveries", 0) for r in rows),
        "cut_short": sum(1 for r in rows if r.get("proof") == "cut short"),
        "map_errors": sum(len(r.get("map_errors", [])) for r in rows),
        "speed": statistics.fmean(r["speed_factor"] or 0 for r in rows),
    }


def format_table(results: list[dict[str, Any]]) -> str:
    """Medians of robot time (seconds), in total and per phase, beside home rate and accuracy."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        groups[(r["strategy"], r["maze"])].append(r)
        groups[(r["strategy"], "ALL")].append(r)
    head = (
        f"{'strategy':8} {'maze':16} {'runs':>4} {'home':>5} {'ret/short':>9} {'worst':>5} "
        f"{'explore':>7} {'prove':>6} {'robot s':>7} {'target':>6} {'proving':>7} "
        f"{'return':>6} {'s/cell':>6} {'coll':>4} {'recov':>5} {'cut':>3} {'map err':>7} "
        f"{'speed':>6}"
    )
    lines = [head, "-" * len(head)]
    for (strategy, maze), rows in sorted(
        groups.items(), key=lambda kv: (kv[0][0], kv[0][1] == "ALL", kv[0][1])
    ):
        a = aggregate(rows)
        lines.append(
            f"{strategy:8} {maze:16} {a['runs']:>4} {a['success']:>5.0%} "
            f"{a['return_ratio']:>9.3f} {a['return_ratio_max']:>5.2f} "
            f"{a['explore_cells']:>7.1f} {a['prove_cells']:>6.1f} {a['median_s']:>7.1f} "
            f"{a['to_target_s']:>6.1f} {a['proving_s']:>7.1f} {a['return_s']:>6.1f} "
            f"{a['s_per_cell']:>6.2f} {a['collisions']:>4} {a['recoveries']:>5} "
            f"{a['cut_short']:>3} {a['map_errors']:>7} {a['speed']:>5.0f}x"
        )
    lines.append(
        "robot s, target, proving, return, s/cell: medians of robot time (s/cell over the "
        "cells moved, home runs); coll, recov, cut: totals (collisions, watchdog recoveries, "
        "proofs cut short by the time limit)"
    )
    return "\n".join(lines)
