"""Whole-runtime figures: before/after per stage, speed factor, latency, replan, strategies.

    python benchmarks/bench_runtime.py [--baseline REF] [--rounds N] [--seeds N] [--jobs N]

The first table runs an older commit (``--baseline``, default the commit
before the headless speed-ups, checked out as a git worktree in the temp
folder) and this tree side by side, interleaved round by round, and prints
medians: µs per control cycle of each stage, the in-process speed factor
(robot time / wall time of the run) with asyncio and uvloop, the
whole-process one (robot time / wall time of the ``pathfinder run``
process, byte code cached as in an installed copy), the overhead that
process adds around the run (start-up and shut-down) and the start-up time
alone (``pathfinder run --help``).  Stage times come from a separate,
instrumented run (wrappers around each stage's function; the event-loop
share is wall time outside every callback; "actors and hand-overs" is the rest
of that run's cycle: the actors' own code, mailboxes, connection and the
simulated robot around the world, and the wrappers' cost), so they add up to
more than the plain run's total.  Every figure comes from this one run, on the machine
printed at the top (the development machine is shared and noisy: compare
within one run, not across runs).
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

from bench_support import machine

from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.planner import nearest_unexplored, path_home, prove_route
from pathfinder.commands.bench import aggregate, run_jobs
from pathfinder.maze.files import builtin_names, load_builtin
from pathfinder.maze.generate import generate_maze
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.types import EdgeState, Heading

REPO = Path(__file__).resolve().parent.parent
BASELINE = "12a2bae"  # main before the headless speed-ups (issue 12)
PROBE_MAZE = "8x8-loops-a"
# "agent step" is the whole Agent.step, so it includes the localiser and arbiter rows;
# "sensor frame" (the simulator's SENSORS record) includes the ray casts
STAGES = (
    "world advance",
    "ray casts",
    "sensor frame",
    "observation",
    "filter",
    "localiser",
    "arbiter",
    "agent step",
    "event loop",
    "actors and hand-overs",
)
_PROBE = Path(__file__).resolve().parent / "runtime_probe.py"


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


def baseline_tree(ref: str) -> Path:
    """A worktree of ``ref`` in the temp folder (made once, reused by later runs)."""
    sha = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short=12", ref],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    tree = Path(tempfile.gettempdir()) / f"pf-bench-baseline-{sha}"
    if not (tree / "pathfinder").is_dir():
        subprocess.run(
            ["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), sha],
            check=True,
            capture_output=True,
        )
    return tree


def _probe(tree: Path, what: str, loop: str = "asyncio") -> dict[str, float]:
    """One probe run in a fresh process that imports ``tree``'s pathfinder.

    Without numpy's OpenBLAS worker threads (as the ``pathfinder`` command has
    them), for either tree: after numpy's import each spins ≈ 0.1 s on another
    core, which on a shared machine can slow the run being measured.
    """
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run(
        [sys.executable, str(_PROBE), what, loop, PROBE_MAZE],
        check=True,
        capture_output=True,
        text=True,
        env=env,
        cwd=tempfile.gettempdir(),  # never the repo: ``-m``/cwd would shadow PYTHONPATH
    ).stdout
    return json.loads(out.splitlines()[-1])


# Whole-process figures are what an installed copy costs, which has its modules'
# byte code cached: the processes write it here (never into the trees), even where
# the environment says PYTHONDONTWRITEBYTECODE (it would add ≈ 50 ms of compiling).
_PYCACHE = Path(tempfile.gettempdir()) / "pf-bench-pycache"


def _process(tree: Path, args: list[str], loop: str) -> tuple[float, str]:
    """Wall time of one ``pathfinder`` process on ``tree`` and what it printed."""
    env = {
        **os.environ,
        "PYTHONPATH": str(tree),
        "PATHFINDER_EVENT_LOOP": loop,
        "PYTHONPYCACHEPREFIX": str(_PYCACHE),
    }
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    started = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "pathfinder", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=tempfile.gettempdir(),
    ).stdout
    return time.perf_counter() - started, out


def _whole_process(tree: Path, loop: str) -> dict[str, float]:
    wall, out = _process(tree, ["run", "--maze", PROBE_MAZE, "--json"], loop)
    try:
        summary = json.loads(out.strip().splitlines()[-1])  # full precision, unlike the text
        robot, run_wall = float(summary["sim_time_s"]), float(summary["wall_time_s"])
    except (IndexError, ValueError, KeyError) as exc:
        raise RuntimeError(f"pathfinder run --json printed no summary:\n{out}") from exc
    startup, _ = _process(tree, ["run", "--help"], loop)
    return {
        "process speed": robot / wall,
        "process overhead s": wall - run_wall,
        "start-up s": startup,
    }


def before_after(ref: str, rounds: int) -> None:
    """Baseline and this tree side by side, interleaved round by round; medians."""
    trees = {"before": baseline_tree(ref), "after": REPO}
    have_uvloop = importlib.util.find_spec("uvloop") is not None
    print(
        f"\n## Before ({ref}) / after (this tree), {PROBE_MAZE} seed 1, default noise: "
        f"medians of {rounds} interleaved rounds"
    )
    samples: dict[str, dict[str, list[float]]] = {k: {} for k in trees}
    for tree in trees.values():
        _process(tree, ["run", "--help"], "auto")  # byte code cached before the first timing
    for _ in range(rounds):
        for label, tree in trees.items():
            got: dict[str, float] = {}
            got.update(_probe(tree, "stages"))
            plain = _probe(tree, "speed", "asyncio")
            got["in-process speed, asyncio"] = plain["speed"]
            got["µs/cycle, asyncio"] = plain["us_per_cycle"]
            if have_uvloop:
                fast = _probe(tree, "speed", "uvloop")
                got["in-process speed, uvloop"] = fast["speed"]
                got["µs/cycle, uvloop"] = fast["us_per_cycle"]
            got.update(_whole_process(tree, "auto"))
            for key, value in got.items():
                samples[label].setdefault(key, []).append(value)
    rows = [
        *(f"{s} µs/cycle" for s in STAGES),
        "µs/cycle, asyncio",
        "µs/cycle, uvloop",
        "in-process speed, asyncio",
        "in-process speed, uvloop",
        "process speed",
        "process overhead s",
        "start-up s",
    ]
    print(f"{'figure':34} {'before':>10} {'after':>10} {'after/before':>13}")
    for row in rows:
        key = row.removesuffix(" µs/cycle") if row.endswith(" µs/cycle") else row
        values = [statistics.median(samples[k][key]) for k in trees if key in samples[k]]
        if len(values) != 2:
            continue
        before, after = values
        unit = "x" if "speed" in row else " "
        digits = 3 if row.endswith(" s") else 1  # seconds to the ms: the overhead aim is 0.2 s
        print(
            f"{row:34} {before:>9.{digits}f}{unit} {after:>9.{digits}f}{unit} "
            f"{after / before:>12.2f}x"
        )
    print(
        "stages: instrumented run with asyncio; uvloop rows only when uvloop is installed "
        "(a dependency except on Windows); whole process = `pathfinder run` with the loop "
        "it picks itself"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--baseline", default=BASELINE, help="git ref to compare with")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved before/after rounds")
    parser.add_argument("--compare-only", action="store_true", help="only the before/after table")
    args = parser.parse_args()
    print(f"# Pathfinder runtime benchmark\nmachine: {machine()}")
    before_after(args.baseline, args.rounds)
    if args.compare_only:
        return 0
    speed_and_latency(args.seeds)
    replan()
    strategies(args.seeds, args.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
