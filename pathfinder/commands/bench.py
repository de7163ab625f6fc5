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
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from pathfinder.agent.config import Strategy
from pathfinder.commands.run import add_agent_arguments, run_config
from pathfinder.config import NoisePreset
from pathfinder.errors import UsageError
from pathfinder.maze.files import builtin_names, resolve_maze
from pathfinder.progress import Progress
from pathfinder.report.runs import failures
from pathfinder.results import Outcome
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
    add_agent_arguments(p, strategy=False, configs=True)
    cpus = os.cpu_count() or 1
    p.add_argument(
        "--jobs",
        type=int,
        default=cpus,
        help=f"parallel processes (default: one per CPU, {cpus} here)",
    )
    p.add_argument(
        "--max-sim-time",
        type=float,
        default=None,
        metavar="SECONDS",
        help="give a run up after this much robot time (default 8 s per cell, at least 1800)",
    )
    p.add_argument("--out", metavar="FILE", help="write every run's summary to this JSON report")
    p.add_argument(
        "--report",
        metavar="FILE.html",
        help="write a self-contained HTML report with plots: robot time per maze, phase and "
        "cell, side by side per config or strategy, failures marked",
    )
    p.add_argument(
        "--wide", action="store_true", help="all the columns (the default table fits in 100)"
    )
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


def variants(
    args: argparse.Namespace, strategies: list[str]
) -> list[tuple[str, str, dict[str, Any]]]:
    """(label, strategy, base config) of each configuration compared, in the order given.

    One config and one strategy: the strategy names it (the table as it always was).
    Several ``--config``: each is named by its file (its stem, when the stems differ).
    """
    paths: list[str | None] = list(args.config or [None])
    if len(set(paths)) < len(paths):
        raise UsageError("--config: a file is named twice (each is compared with the others)")
    stems = [Path(p).stem if p else "default" for p in paths]
    names = stems if len(set(stems)) == len(stems) else [p or "default" for p in paths]
    out = []
    for path, name in zip(paths, names, strict=True):
        shared = argparse.Namespace(config=path, time_limit=args.time_limit)
        base = run_config(shared).model_dump(mode="json")
        for s in strategies:
            label = s if len(paths) == 1 else name if len(strategies) == 1 else f"{name}/{s}"
            out.append((label, s, base))
    return out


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
    if args.report and not args.report.endswith((".html", ".htm")):
        raise UsageError(f"--report writes HTML: name it FILE.html, not {args.report!r}")
    compared = variants(args, strategies)
    jobs: list[tuple] = []
    labels: list[str] = []
    for label, s, base in compared:
        for m in mazes:
            for seed in range(1, args.seeds + 1):
                jobs.append((m, seed, args.noise, s, args.max_sim_time, base))
                labels.append(label)
    results = run_jobs(jobs, args.jobs)
    for r, label in zip(results, labels, strict=True):
        r["variant"] = label
    print(format_table(results, wide=args.wide))
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1))
        print(f"report: {args.out}")
    if args.report:
        from pathfinder.report.html import bench_report

        meta = (
            f"{len(mazes)} mazes × {args.seeds} seeds, noise {args.noise}"
            + (f", time limit {args.time_limit:g} s" if args.time_limit else "")
            + "; compared: "
            + ", ".join(label for label, _, _ in compared)
        )
        Path(args.report).write_text(bench_report(results, meta), encoding="utf-8")
        print(f"HTML report: {args.report}")
    return 0 if all(r["outcome"] == Outcome.HOME for r in results) else 1


def run_jobs(jobs: list[tuple], workers: int, *, what: str = "runs") -> list[dict[str, Any]]:
    """Every job, on ``workers`` processes; the results in the jobs' order.

    The biggest mazes go first, so that the last jobs are short and no core
    idles while one long run finishes (longest-first scheduling); one worker
    runs in this process, without a pool to start and feed.  Progress (elapsed,
    ETA, failed runs so far) goes to stderr.
    """
    results: list[dict[str, Any] | None] = [None] * len(jobs)
    failed = 0

    def status(r: dict[str, Any]) -> str:
        nonlocal failed
        failed += bool(failures(r))
        return f"{failed} failed" if failed else ""

    with Progress(len(jobs), what) as progress:
        if workers == 1:
            for i, job in enumerate(jobs):
                results[i] = r = one_run(*job)
                progress.advance(status=status(r))
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(one_run, *jobs[i]): i for i in _longest_first(jobs)}
                for future in as_completed(futures):
                    results[futures[future]] = r = future.result()
                    progress.advance(status=status(r))
    return [r for r in results if r is not None]


def _longest_first(jobs: list[tuple]) -> list[int]:
    """Job indices by their maze's cell count, biggest first (a run's length grows with it)."""
    cells: dict[str, int] = {}
    for spec in {job[0] for job in jobs}:
        maze = resolve_maze(spec)
        cells[spec] = maze.width * maze.height
    return sorted(range(len(jobs)), key=lambda i: -cells[jobs[i][0]])


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def _phase(rows: list[dict[str, Any]], key: str) -> float:
    return _median([v for r in rows if (v := (r.get("phase_times") or {}).get(key)) is not None])


def aggregate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """One table row: what a competitor tuning the agent compares, robot time first."""
    home = [r for r in rows if r["outcome"] == Outcome.HOME]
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
        "failed": sum(1 for r in rows if failures(r)),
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


# The table's columns: (header, width, format, aggregate key, kind, in the narrow table).
# kind says how the column sums up its runs; the legend under the table repeats it.
_COLUMNS: tuple[tuple[str, int, str, str, str, bool], ...] = (
    ("runs", 4, "{:>4}", "runs", "", True),
    ("home", 5, "{:>5.0%}", "success", "", True),
    ("fail", 4, "{:>4}", "failed", "total", True),
    ("robot s", 7, "{:>7.1f}", "median_s", "median", True),
    ("Δ s", 7, "{:>+7.1f}", "delta_s", "median", True),
    ("Δ %", 6, "{:>+6.1%}", "delta_rel", "median", False),
    ("target", 6, "{:>6.1f}", "to_target_s", "median", True),
    ("proving", 7, "{:>7.1f}", "proving_s", "median", True),
    ("return", 6, "{:>6.1f}", "return_s", "median", True),
    ("s/cell", 6, "{:>6.2f}", "s_per_cell", "median", True),
    ("ret/sh", 6, "{:>6.3f}", "return_ratio", "mean", True),
    ("worst", 5, "{:>5.2f}", "return_ratio_max", "max", False),
    ("explore", 7, "{:>7.1f}", "explore_cells", "mean", False),
    ("prove", 6, "{:>6.1f}", "prove_cells", "mean", False),
    ("coll", 4, "{:>4}", "collisions", "total", True),
    ("recov", 5, "{:>5}", "recoveries", "total", False),
    ("cut", 3, "{:>3}", "cut_short", "total", False),
    ("map err", 7, "{:>7}", "map_errors", "total", False),
    ("speed", 6, "{:>5.0f}x", "speed", "mean", False),
)
_MEANINGS = {
    "robot s": "robot time",
    "Δ s": "robot s minus the first {what}'s on the same mazes",
    "target": "to the target",
    "proving": "proving the route",
    "return": "going home",
    "s/cell": "robot s per cell moved, home runs",
    "ret/sh": "return cells / the true shortest",
    "worst": "largest ret/sh",
    "explore": "cells explored",
    "prove": "cells driven proving",
    "fail": "runs not home by the true shortest route, or with a collision or map error",
    "coll": "collisions",
    "recov": "watchdog recoveries",
    "cut": "proofs cut short by the time limit",
    "map err": "wrong walls",
    "speed": "robot time / wall time",
}
MAX_WIDTH = 100  # the narrow table, and the legend, fit a 100-column terminal


def format_table(results: list[dict[str, Any]], *, wide: bool = False) -> str:
    """One row per (config or strategy, maze) and per config over all mazes.

    Robot time (s) in total and per phase are medians over the runs; with more
    than one config or strategy, ``Δ`` compares each with the first on the same
    mazes.  The narrow table fits in 100 columns; ``wide`` adds the rest.
    """
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        v = str(r.get("variant", r["strategy"]))
        groups[(v, r["maze"])].append(r)
        groups[(v, "ALL")].append(r)
    variants = list(dict.fromkeys(str(r.get("variant", r["strategy"])) for r in results))
    mazes = sorted({r["maze"] for r in results})
    compare = len(variants) > 1
    columns = [c for c in _COLUMNS if (wide or c[5]) and (compare or not c[3].startswith("delta"))]
    what = "strategy" if all(v in Strategy.__members__ for v in variants) else "config"
    vw = max(len(what), *(len(v) for v in variants))
    mw = max(4, *(len(m) for m in mazes))
    if not wide:
        vw, mw = min(vw, 10), min(mw, 16)
    head = f"{what:{vw}} {'maze':{mw}} " + " ".join(f"{c[0]:>{c[1]}}" for c in columns)
    lines = [head, "-" * len(head)]
    order = (
        [(v, m) for m in [*mazes, "ALL"] for v in variants]
        if compare
        else [(v, m) for v in variants for m in [*mazes, "ALL"]]
    )
    for v, m in order:
        a = aggregate(groups[(v, m)])
        ref = aggregate(groups[(variants[0], m)])["median_s"] if compare else None
        a["delta_s"] = a["median_s"] - ref if ref is not None else float("nan")
        a["delta_rel"] = a["delta_s"] / ref if ref else float("nan")
        cells = []
        for _, width, fmt, key, _, _ in columns:
            value = a[key]
            if key.startswith("delta") and v == variants[0]:
                cells.append(" " * width)
            else:
                cells.append(fmt.format(value))
        lines.append(f"{v[:vw]:{vw}} {m[:mw]:{mw}} " + " ".join(cells))
    lines += _legend(columns, what, width=MAX_WIDTH if not wide else max(MAX_WIDTH, len(head)))
    return "\n".join(lines)


def _legend(columns: list[tuple], what: str, width: int) -> list[str]:
    import textwrap

    parts = []
    kinds = (("median", "medians"), ("mean", "means"), ("max", "maxima"), ("total", "totals"))
    for kind, title in kinds:
        names = [
            f"{c[0]} ({_MEANINGS[c[0]].replace('{what}', what)})"
            for c in columns
            if c[4] == kind and c[0] in _MEANINGS
        ]
        if names:
            parts.append(f"{title} over the runs: " + ", ".join(names) + ".")
    parts.append(
        "Robot time in simulated seconds."
        + ("" if width > MAX_WIDTH else " --wide shows more columns.")
    )
    return textwrap.wrap(" ".join(parts), width)
