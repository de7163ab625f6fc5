"""Whole CiberRato runs on our emulator (lockstep): what a competitor is scored by.

    python benchmarks/bench_ciberrato_runs.py [--seeds 5] [--labs 5] [--frame start|arena]
        [--baseline REF [--candidate PATH] [--reuse-baseline] [--fresh]] [--jobs N]
        [--json PATH]

For each lab and seed: outcome, cycles used of SimTime, collisions, the
simulator's score (lower is better; 0 is a perfect run), return cells against
the true shortest, robot time per phase and the dead-reckoning error at the end
(the agent's start→end displacement against the true one).  The labs are the
project's own: the built-in ``lab-8x8.xml`` and ``--labs`` 14×7 labs generated
like the PathFinder ones (start on the left, target on the right; seeds 1…N,
named ``lab-14x7-seedN``).  Robot time is deterministic for a given seed; the
emulator's noise has the PathFinder defaults.  The Measures→Actions latency is
wall time and the only figure that depends on the machine's load.

With ``--baseline REF`` the same labs and seeds also run on REF's code (a
detached worktree at ``/tmp/pf-baseline-<sha>``, made on first use) and every
figure is printed before → after: one table per lab and a totals block.  The
labs are built once here and handed to both checkouts as their wall grids, so
both drive the very same walls.  Each run is its own process
(``ciberrato_run_worker.py`` with ``PYTHONPATH=<checkout>``, plus ``<checkout>/tests``
for a baseline that still kept the run harness there)
with its own emulator on port 0; ``--jobs`` runs that many at once and changes
no figure but the latency.  ``--reuse-baseline`` loads the baseline's runs from
``~/.cache/pathfinder-bench/ciberrato-runs-<sha>.json`` when they are there
(the header says so); ``--fresh`` re-measures them.  ``--json`` writes every
run of every checkout.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

from bench_support import (
    Checkout,
    Metric,
    Run,
    baseline_checkout,
    cache_file,
    candidate_checkout,
    cells_moved,
    check_imports_from,
    checkout_env,
    is_shortest,
    lab_14x7,
    machine,
    maze_doc,
    median,
    metric_block,
    over,
    per_cell,
    phase_time,
    total,
)

from pathfinder.maze.files import resolve_maze
from pathfinder.maze.model import Maze

LOOPS = (0.05, 0.15, 0.25)
SCRIPT_REPO = Path(__file__).resolve().parent.parent
WORKER = Path(__file__).resolve().parent / "ciberrato_run_worker.py"
CACHE_PREFIX = "ciberrato-runs-"
# Figures that are wall time (or name the emulator's random port), not robot behaviour:
# left out when the two checkouts' runs are compared for being identical.
WALL_CLOCK_FIELDS = frozenset(
    {"wall_time_s", "speed_factor", "cpu_speed_factor", "latency", "latency_ms", "source"}
)


def labs(count: int) -> list[Maze]:
    lab8 = resolve_maze("lab-8x8.xml", None, require_target=True)
    mazes = [lab8, *(lab_14x7(seed, LOOPS) for seed in range(1, count + 1))]
    names = [m.name for m in mazes]
    if len(set(names)) != len(names):
        raise SystemExit(f"two labs share a name, the tables could not tell them apart: {names}")
    if len({(m.horizontal, m.vertical) for m in mazes}) != len(mazes):
        raise SystemExit("two generated labs have the same walls; the set would count one twice")
    return mazes


def maze_hash(maze: Maze) -> str:
    return hashlib.sha256(json.dumps(maze_doc(maze)).encode()).hexdigest()[:16]


# -- measuring -----------------------------------------------------------------


def percentile_ms(latencies_ns: list[int], q: float) -> float | None:
    ordered = sorted(latencies_ns)
    return ordered[min(int(len(ordered) * q), len(ordered) - 1)] / 1e6 if ordered else None


def one_run(checkout: Checkout, maze: Maze, seed: int, frame: str) -> Run:
    """One run of ``checkout``'s code in its own process; the row the tables read."""
    task = json.dumps({"maze": maze_doc(maze), "seed": seed, "frame": frame})
    with tempfile.TemporaryDirectory(prefix="pf-crbench-") as cwd:
        done = subprocess.run(
            [sys.executable, str(WORKER)],
            input=task,
            env=checkout_env(checkout, checkout.path / "tests"),
            cwd=cwd,
            capture_output=True,
            text=True,
        )
    where = f"{checkout.role} {checkout.sha[:10]}, {maze.name} seed {seed}"
    if done.returncode:
        raise SystemExit(f"{where}: the run failed (exit {done.returncode}):\n{done.stderr}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    for module, path in out["imported"].items():
        if not Path(path).resolve().is_relative_to(checkout.path):
            raise SystemExit(f"{where}: {module} came from {path}, not from {checkout.path}")
    s: Run = out["summary"]
    c = s.get("ciberrato") or {}
    lat = out["latencies_ns"]
    shortest = maze.shortest_return_length()
    return {
        **s,
        "lab": maze.name,
        "seed": seed,
        "frame": frame,
        "shortest_return_cells": s.get("shortest_return_cells", shortest),
        "true_shortest_return_cells": shortest,
        "score": c.get("score"),
        "ciberrato_cycles": c.get("cycles"),
        "ciberrato_collisions": c.get("collisions") or 0,
        "dead_reckoning_error_m": out["dead_reckoning_error_m"],
        "end_from_start_m": out.get("end_from_start_m"),
        "latency_ms": {
            "p50": percentile_ms(lat, 0.5),
            "p99": percentile_ms(lat, 0.99),
            "max": max(lat) / 1e6 if lat else None,
            "cycles": len(lat),
        },
        "latencies_ns": lat,  # for the all-cycles percentiles; not written to --json
    }


def cache_key(maze: Maze, seed: int, frame: str) -> str:
    return f"{maze.name}|{maze_hash(maze)}|seed{seed}|{frame}"


def measure(
    checkouts: list[Checkout], mazes: list[Maze], args: argparse.Namespace
) -> list[tuple[Checkout, Future[Run], bool]]:
    """Every lab × seed × checkout, interleaved so load falls on both checkouts alike."""
    cached: dict[str, dict[str, Run]] = {}
    for c in checkouts:
        path = cache_file(c.sha, CACHE_PREFIX)
        use = c.role == "baseline" and args.reuse_baseline and not args.fresh
        cached[c.role] = json.loads(path.read_text()) if use and path.exists() else {}
    pool = ThreadPoolExecutor(max_workers=args.jobs)
    todo: list[tuple[Checkout, Future[Run], bool]] = []  # bool: loaded from the cache
    for maze in mazes:
        for seed in range(1, args.seeds + 1):
            for c in checkouts:
                hit = cached[c.role].get(cache_key(maze, seed, args.frame))
                if hit is not None:
                    done: Future[Run] = Future()
                    done.set_result(hit)
                    todo.append((c, done, True))
                else:
                    todo.append((c, pool.submit(one_run, c, maze, seed, args.frame), False))
    pool.shutdown(wait=False)
    return todo


def store_baseline(baseline: Checkout, mazes: list[Maze], args: argparse.Namespace) -> None:
    """The baseline's runs, for a later ``--reuse-baseline`` (a dirty tree is not kept)."""
    if baseline.dirty:
        return
    path = cache_file(baseline.sha, CACHE_PREFIX)
    cache = json.loads(path.read_text()) if path.exists() else {}
    by_name = {m.name: m for m in mazes}
    for r in baseline.runs:
        cache[cache_key(by_name[r["lab"]], r["seed"], r["frame"])] = r
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(cache))


# -- single-tree output (no --baseline) -------------------------------------------


def one_decimal(v: float | None) -> str:
    return "—" if v is None else f"{v:.1f}"


def single_row(r: Run) -> str:
    t = r["phase_times"]
    return (
        f"{r['lab']:16} {r['seed']:4} {r['outcome']:9} {r['ciberrato_cycles']:>6} "
        f"{r['ciberrato_collisions']:>4} {r['score']:>6} "
        f"{r['return_cells']:>4}/{r['true_shortest_return_cells']:<4} "
        f"{one_decimal(t['to_target_s']):>8} {one_decimal(t['proving_s']):>7} "
        f"{one_decimal(t['return_s']):>8} {r['dead_reckoning_error_m'] * 100:6.1f}"
    )


def single_report(runs: list[Run]) -> str:
    home = sum(r["outcome"] == "home" for r in runs)
    shortest_ok = sum(is_shortest(r) for r in runs)
    scores = [r["score"] for r in runs if r["score"] is not None]
    dr = [r["dead_reckoning_error_m"] * 100 for r in runs]
    latencies = [ns for r in runs for ns in r["latencies_ns"]]
    collisions = [r["ciberrato_collisions"] for r in runs]
    return (
        f"\n{len(runs)} runs: home {home}, home by the shortest route {shortest_ok}, "
        f"collisions {sum(collisions)} (runs with >1: {sum(n > 1 for n in collisions)}), "
        f"median score {statistics.median(scores):.0f}, median cycles "
        f"{statistics.median(r['ciberrato_cycles'] for r in runs):.0f}, median robot time "
        f"{statistics.median(r['sim_time_s'] for r in runs):.1f} s, dead reckoning median "
        f"{statistics.median(dr):.1f} cm / worst {max(dr):.1f} cm\n"
        f"Measures arrival → its Actions leaving, all {len(latencies)} cycles: "
        f"p50 {percentile_ms(latencies, 0.5):.2f} ms, p99 {percentile_ms(latencies, 0.99):.2f} ms"
    )


SINGLE_HEAD = (
    f"{'lab':16} {'seed':>4} {'outcome':9} {'cycles':>6} {'coll':>4} {'score':>6} "
    f"{'ret/short':>9} {'target s':>8} {'prove s':>7} {'return s':>8} {'DR cm':>6}"
)


# -- before → after output -------------------------------------------------------------

Cell = Callable[[Run], str]


def num(value: float | None, pattern: str = "{:.1f}") -> str:
    return "—" if value is None else pattern.format(value)


LAB_COLUMNS: list[tuple[str, Cell]] = [
    ("outcome", lambda r: r["outcome"]),
    ("cycles", lambda r: num(r["ciberrato_cycles"], "{:.0f}")),
    ("coll", lambda r: str(r["ciberrato_collisions"])),
    ("score", lambda r: num(r["score"], "{:g}")),
    ("ret/short", lambda r: f"{r['return_cells']}/{r['true_shortest_return_cells']}"),
    ("robot s", lambda r: num(r["sim_time_s"])),
    ("target s", lambda r: num(phase_time(r, "searching"))),
    ("prove s", lambda r: num(phase_time(r, "proving"))),
    ("return s", lambda r: num(phase_time(r, "returning"))),
    ("s/cell", lambda r: num(per_cell(r), "{:.2f}")),
    ("proof", lambda r: r.get("proof") or "—"),
    ("DR cm", lambda r: num(r["dead_reckoning_error_m"] * 100)),
    ("end cm", lambda r: num(_end_cm(r))),
    ("p99 ms", lambda r: num(r["latency_ms"]["p99"], "{:.2f}")),
]


def _end_cm(r: Run) -> float | None:
    """How far from its true start point the robot ended (what the score's return part
    measures); None for a run cached before the worker reported it."""
    end = r.get("end_from_start_m")
    return None if end is None else end * 100


def lab_table(lab: str, pairs: list[tuple[Run, Run]]) -> list[str]:
    """One row per seed, each figure ``before→after`` (one value where both are the same)."""
    rows = []
    for before, after in pairs:
        cells = []
        for _, cell in LAB_COLUMNS:
            b, a = cell(before), cell(after)
            cells.append(b if b == a else f"{b}→{a}")
        rows.append([str(before["seed"]), *cells])
    heads = ["seed", *(h for h, _ in LAB_COLUMNS)]
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(heads)]
    lines = [f"## {lab} (shortest return {pairs[0][0]['true_shortest_return_cells']} cells)"]
    lines.append("  ".join(h.rjust(w) for h, w in zip(heads, widths, strict=True)))
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True)) for row in rows]
    return lines


def all_cycles(q: float) -> Callable[[list[Run]], float | None]:
    return lambda rows: percentile_ms([ns for r in rows for ns in r["latencies_ns"]], q)


def proof_is(state: str) -> Callable[[Run], float]:
    return lambda r: float(r.get("proof") == state)


TOTALS = [
    Metric("runs", over(len, lambda r: 1), "{:.0f}"),
    Metric("home", over(total, lambda r: r["outcome"] == "home"), "{:.0f}"),
    Metric("home by the true shortest route", over(total, is_shortest), "{:.0f}"),
    Metric("collisions (total)", over(total, lambda r: r["ciberrato_collisions"]), "{:.0f}"),
    Metric(
        "runs with >1 collision", over(total, lambda r: r["ciberrato_collisions"] > 1), "{:.0f}"
    ),
    Metric("score median (lower better)", over(median, lambda r: r["score"]), "{:.1f}"),
    Metric("cycles median", over(median, lambda r: r["ciberrato_cycles"]), "{:.0f}", True),
    Metric("robot time median s", over(median, lambda r: r["sim_time_s"]), "{:.1f}", True),
    Metric("robot time worst s", over(max, lambda r: r["sim_time_s"]), "{:.1f}", True),
    Metric(
        "to target median s", over(median, lambda r: phase_time(r, "searching")), "{:.1f}", True
    ),
    Metric("proving median s", over(median, lambda r: phase_time(r, "proving")), "{:.1f}", True),
    Metric("return median s", over(median, lambda r: phase_time(r, "returning")), "{:.1f}", True),
    Metric("s per cell moved (median)", over(median, per_cell), "{:.2f}", True),
    Metric("cells moved median", over(median, cells_moved), "{:.1f}", True),
    Metric("proof complete", over(total, proof_is("complete")), "{:.0f}"),
    Metric("proof cut short", over(total, proof_is("cut short")), "{:.0f}"),
    Metric("proof not needed", over(total, proof_is("not needed")), "{:.0f}"),
    Metric(
        "dead reckoning median cm",
        over(median, lambda r: r["dead_reckoning_error_m"] * 100),
        "{:.1f}",
        True,
    ),
    Metric(
        "dead reckoning worst cm",
        over(max, lambda r: r["dead_reckoning_error_m"] * 100),
        "{:.1f}",
        True,
    ),
    Metric("end from the start point median cm", over(median, _end_cm), "{:.1f}", True),
    Metric("end from the start point worst cm", over(max, _end_cm), "{:.1f}", True),
    Metric("Measures→Actions p50 ms", all_cycles(0.5), "{:.2f}", True),
    Metric("Measures→Actions p99 ms", all_cycles(0.99), "{:.2f}", True),
]


def behaviour(r: Run) -> Run:
    """A run without its wall-clock figures: what must match when the code is the same."""
    return {k: v for k, v in r.items() if k not in WALL_CLOCK_FIELDS and k != "latencies_ns"}


def compare_runs(a: Any, b: Any, where: str = "") -> tuple[bool, set[str]]:
    """Whether the figures both runs report differ, and the keys only one side has.

    A key one checkout adds to its summary (a new counter) is a new figure, not a
    different run: it is listed apart, so "summary differs" keeps meaning the run.
    """
    if not (isinstance(a, dict) and isinstance(b, dict)):
        return a != b, set()
    differs, one_sided = False, set(a.keys() ^ b.keys())
    one_sided = {f"{where}{k}" for k in one_sided}
    for k in a.keys() & b.keys():
        d, more = compare_runs(a[k], b[k], f"{where}{k}.")
        differs |= d
        one_sided |= more
    return differs, one_sided


def comparison_report(
    checkouts: list[Checkout], mazes: list[Maze], args: argparse.Namespace, wall_s: float
) -> str:
    baseline, candidate = checkouts
    key: Callable[[Run], tuple[str, int]] = lambda r: (r["lab"], r["seed"])  # noqa: E731
    after = {key(r): r for r in candidate.runs}
    lines = [
        "# CiberRato runs on the emulator, before → after (robot time; deterministic per seed)",
        f"machine: {machine()}",
        f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}",
        f"labs: lab-8x8 + {args.labs} generated 14x7, seeds 1-{args.seeds}, frame {args.frame}, "
        f"jobs {args.jobs}",
        *(c.describe() for c in checkouts),
        "",
    ]
    for maze in mazes:
        pairs = [(r, after[key(r)]) for r in baseline.runs if r["lab"] == maze.name]
        lines += [*lab_table(maze.name, pairs), ""]
    lines += metric_block("totals", [(c.role, c.runs) for c in checkouts], TOTALS, 32)
    differ: list[str] = []
    one_sided: set[str] = set()
    for r in baseline.runs:
        d, keys = compare_runs(behaviour(r), behaviour(after[key(r)]))
        one_sided |= keys
        if d:
            differ.append(f"{r['lab']} seed {r['seed']}")
    lines += [
        "",
        f"runs whose summary differs between the checkouts (wall-clock fields aside): "
        f"{len(differ)} of {len(baseline.runs)}" + (f": {', '.join(differ)}" if differ else ""),
        *(
            [f"summary keys one checkout lacks (not compared): {', '.join(sorted(one_sided))}"]
            if one_sided
            else []
        ),
        *(f"wall time {c.role}: {c.wall_s:.0f} s (run processes, summed)" for c in checkouts),
        f"wall time total: {wall_s:.0f} s",
        "notes: a cell shows before→after, or one value where both are the same; medians are "
        "over every run, failed ones included; s per cell moved = sim_time_s / (explore + prove "
        "+ return cells); Measures→Actions is over every cycle of every run and is wall time "
        "(it depends on the machine's load and --jobs); ratio = candidate / baseline.",
    ]
    return "\n".join(lines)


# -- command line -----------------------------------------------------------------


def raw_report(checkouts: list[Checkout], mazes: list[Maze], args: argparse.Namespace) -> Run:
    return {
        "machine": machine(),
        "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "labs": [
            {**maze_doc(m), "shortest_return_cells": m.shortest_return_length()} for m in mazes
        ],
        "checkouts": [
            {
                "role": c.role,
                "sha": c.sha,
                "dirty": c.dirty,
                "path": str(c.path),
                "source": c.source,
                "wall_s": round(c.wall_s, 1),
                "runs": [{k: v for k, v in r.items() if k != "latencies_ns"} for r in c.runs],
            }
            for c in checkouts
        ],
    }


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seeds", type=int, default=5, help="seeds 1…N per lab (default 5)")
    p.add_argument("--labs", type=int, default=5, help="generated 14x7 labs besides lab-8x8")
    p.add_argument("--frame", choices=("start", "arena"), default="start")
    p.add_argument("--baseline", metavar="REF", help="commit to compare against, side by side")
    p.add_argument(
        "--candidate", type=Path, default=SCRIPT_REPO, metavar="PATH", help="checkout under test"
    )
    p.add_argument("--jobs", type=int, default=1, help="runs at once (default 1)")
    p.add_argument("--reuse-baseline", action="store_true", help="load the baseline from the cache")
    p.add_argument(
        "--fresh", action="store_true", help="re-measure the baseline even with --reuse-baseline"
    )
    p.add_argument("--json", type=Path, metavar="PATH", help="write every run of both checkouts")
    args = p.parse_args(argv)
    if min(args.jobs, args.seeds) < 1 or args.labs < 0:
        p.error("--jobs and --seeds must be at least 1, --labs at least 0")
    if args.reuse_baseline and not args.baseline:
        p.error("--reuse-baseline needs --baseline")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    started = time.perf_counter()
    mazes = labs(args.labs)
    checkouts = [candidate_checkout(args.candidate)]
    if args.baseline:
        checkouts.insert(0, baseline_checkout(SCRIPT_REPO, args.baseline))
    for c in checkouts:
        check_imports_from(c)
    single = len(checkouts) == 1
    if single:
        print(f"machine: {machine()}")
        print(SINGLE_HEAD)
    loaded: dict[str, int] = {c.role: 0 for c in checkouts}
    runs = measure(checkouts, mazes, args)
    for checkout, future, from_cache in runs:
        run = future.result()
        checkout.runs.append(run)
        if from_cache:
            loaded[checkout.role] += 1
        else:
            checkout.wall_s += run.get("wall_time_s") or 0.0
        if single:
            print(single_row(run), flush=True)
        else:
            sys.stderr.write(f"\r{sum(len(c.runs) for c in checkouts)}/{len(runs)} runs")
            sys.stderr.flush()
    if single:
        print(single_report(checkouts[0].runs))
    else:
        sys.stderr.write("\n")
        baseline = checkouts[0]
        for c in checkouts:
            n = loaded[c.role]
            c.source = (
                f"{n} of {len(c.runs)} runs loaded from {cache_file(c.sha, CACHE_PREFIX)}, "
                "NOT measured in this run"
                if n
                else "measured in this run"
            )
        store_baseline(baseline, mazes, args)
        print(comparison_report(checkouts, mazes, args, time.perf_counter() - started))
    if args.json:
        args.json.write_text(json.dumps(raw_report(checkouts, mazes, args), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
