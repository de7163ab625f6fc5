"""Robot time, side by side: a baseline commit against the current tree, one run, one table.

    python benchmarks/bench_robot_time.py [--baseline REF] [--candidate PATH] [--jobs N]
        [--noise default,high] [--seeds 3] [--groups examples,gen8,gen16,regressions]
        [--gen8 32] [--gen16 6] [--strategy proven] [--quick] [--baseline-only]
        [--reuse-baseline] [--fresh] [--json-out FILE]

The figure the fast-robot work is judged by is robot time (simulated seconds,
``sim_time_s``), which is deterministic for a maze, seed and config, so a loaded
machine changes the wall time of this script but not its numbers.  Each
checkout is measured by its own ``python -m pathfinder bench`` in a subprocess
with ``PYTHONPATH=<checkout>``, so the baseline really runs the baseline's code.
The baseline (default ``8db30d8``, main before the fast-robot change) is a
detached worktree at ``/tmp/pf-baseline-<sha>``, made on first use.

Maze set, written once into a temporary folder so both checkouts read the same
bytes:

- ``examples``: every built-in text maze (``pathfinder maze --list``; the lab
  XML copy of ``lab-8x8`` is the same maze and is left out).
- ``gen8``: ``--gen8`` generated 8 x 8 mazes, seeds 1…N, loop fraction cycling
  0.0 / 0.1 / 0.2 / 0.3 (perfect mazes and mazes where the shortest way home is
  not the way out), start (0, 0), target the cell farthest from the start (the
  Path Finder target can be anywhere, and farthest is the demanding case).
- ``gen16``: ``--gen16`` generated 16 x 16 mazes, likewise.
- ``regressions``: ``benchmarks/mazes/*.txt`` (e.g. ``stall-8x8.txt`` of issue 10).

Same-run comparison is the default: both checkouts are measured now.  The
baseline's results are also stored under ``~/.cache/pathfinder-bench/<sha>.json``
per (group, noise, seeds, strategy, maze set); ``--reuse-baseline`` loads them
instead of re-measuring (the table says so), ``--fresh`` forces a re-measure.

Per-phase columns read these summary fields when a checkout's ``pathfinder
run --json`` has them, and print ``—`` otherwise: ``found_target_s`` (to
target), ``phase_times_s`` = ``{"searching", "proving", "returning"}`` seconds
(or top-level ``proving_s`` / ``returning_s``), ``recoveries`` (count) and
``proof`` (``"complete" | "cut short" | "not needed"``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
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
    machine,
    mean,
    median,
    metric_block,
    over,
    per_cell,
    phase_time,
    total,
)

from pathfinder.maze.generate import generate_maze

DEFAULT_BASELINE = "8db30d8"
GROUPS = {
    "examples": "examples",
    "gen8": "8x8 generated",
    "gen16": "16x16 generated",
    "regressions": "regressions",
}
NOISE_LEVELS = ("default", "high")
LOOP_FRACTIONS = (0.0, 0.1, 0.2, 0.3)
SCRIPT_REPO = Path(__file__).resolve().parent.parent
REGRESSION_DIR = Path(__file__).resolve().parent / "mazes"


# -- checkouts -----------------------------------------------------------------


def pathfinder_cli(checkout: Checkout, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pathfinder", *args],
        env=checkout_env(checkout),
        cwd=checkout.path,
        capture_output=True,
        text=True,
    )


# -- the maze set ----------------------------------------------------------------


def json_maze_to_text(doc: dict[str, Any]) -> str:
    """The micromouse text form of a ``pathfinder maze --json`` document.

    Written from the documented JSON rather than by importing a loader, so the
    script does not depend on where the maze modules live in either checkout.
    """
    width, height = doc["width"], doc["height"]
    walls = {(c["x"], c["y"]): c for c in doc["cells"]}
    start = tuple(doc["start"])
    targets = {tuple(t) for t in doc["targets"]}
    if doc["heading"] != "N" or (start in targets and start != (0, 0)):
        raise SystemExit(f"maze {doc}: the text format cannot hold this start")

    def mark(cell: tuple[int, int]) -> str:
        if cell == start and cell not in targets:
            return "S"
        return "G" if cell in targets else " "

    def wall(x: int, y: int, side: str) -> bool:
        return walls[(x, y)][side] == "occupied"

    lines = [
        "o" + "".join(("---" if wall(x, height - 1, "N") else "   ") + "o" for x in range(width))
    ]
    for y in range(height - 1, -1, -1):
        row = "".join(("|" if wall(x, y, "W") else " ") + f" {mark((x, y))} " for x in range(width))
        lines.append((row + ("|" if wall(width - 1, y, "E") else " ")).rstrip())
        lines.append(
            "o" + "".join(("---" if wall(x, y, "S") else "   ") + "o" for x in range(width))
        )
    return "\n".join(lines) + "\n"


def write_examples(checkout: Checkout, folder: Path) -> None:
    listing = pathfinder_cli(checkout, "maze", "--list", "--json")
    if listing.returncode:
        raise SystemExit(f"pathfinder maze --list failed:\n{listing.stderr}")
    for name in json.loads(listing.stdout):
        if name.endswith(".xml"):
            continue
        shown = pathfinder_cli(checkout, "maze", name, "--json")
        if shown.returncode:
            raise SystemExit(f"pathfinder maze {name} --json failed:\n{shown.stderr}")
        doc = json.loads(shown.stdout)
        path = folder / f"{name}.txt"
        path.write_text(json_maze_to_text(doc))
        back = pathfinder_cli(checkout, "maze", str(path), "--json")
        if back.returncode or json.loads(back.stdout) != doc:
            raise SystemExit(f"{name}: the text copy does not read back as the same maze")


def write_generated(folder: Path, size: int, count: int) -> None:
    for seed in range(1, count + 1):
        loops = LOOP_FRACTIONS[(seed - 1) % len(LOOP_FRACTIONS)]
        maze = generate_maze(size, size, seed=seed, loop_fraction=loops)
        (folder / f"{maze.name}.txt").write_text(maze.to_text())


def build_maze_set(
    root: Path, groups: list[str], args: argparse.Namespace, reader: Checkout
) -> dict[str, Path]:
    folders: dict[str, Path] = {}
    for group in groups:
        folder = root / group
        folder.mkdir()
        if group == "examples":
            write_examples(reader, folder)
        elif group == "gen8":
            write_generated(folder, 8, args.gen8)
        elif group == "gen16":
            write_generated(folder, 16, args.gen16)
        else:
            for path in sorted(REGRESSION_DIR.glob("*.txt")):
                shutil.copy(path, folder / path.name)
        if not any(folder.iterdir()):
            raise SystemExit(f"group {group}: no mazes")
        folders[group] = folder
    names = [p.name for f in folders.values() for p in f.iterdir()]
    if len(names) != len(set(names)):
        raise SystemExit(
            "two groups hold mazes of the same file name; the table could not tell them apart"
        )
    return folders


def maze_set_hash(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.iterdir()):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


# -- measuring -----------------------------------------------------------------


def cache_key(group: str, noise: str, seeds: int, strategy: str, maze_hash: str) -> str:
    return f"{group}|{noise}|seeds{seeds}|{strategy}|{maze_hash}"


def run_bench(
    checkout: Checkout, folders: list[Path], noise: str, args: argparse.Namespace, out: Path
) -> list[Run]:
    cmd = [
        sys.executable, "-m", "pathfinder", "bench", *map(str, folders),
        "--seeds", str(args.seeds), "--noise", noise, "--jobs", str(args.jobs),
        "--strategy", args.strategy, "--out", str(out),
    ]  # fmt: skip
    sys.stderr.write(f"{checkout.role} {checkout.sha[:10]}, noise {noise}: ")
    sys.stderr.flush()
    done = subprocess.run(
        cmd, env=checkout_env(checkout), cwd=checkout.path, stdout=subprocess.PIPE, text=True
    )
    # bench exits 1 when a run did not come home: that is a result, not a failure to measure
    if done.returncode not in (0, 1) or not out.exists():
        raise SystemExit(f"{checkout.role}: pathfinder bench exited {done.returncode}")
    return json.loads(out.read_text())


def measure(
    checkout: Checkout,
    folders: dict[str, Path],
    args: argparse.Namespace,
    work: Path,
    use_cache: bool,
) -> None:
    hashes = {g: maze_set_hash(f) for g, f in folders.items()}
    cache: dict[str, Any] = {}
    path = cache_file(checkout.sha)
    if checkout.role == "baseline" and path.exists():
        cache = json.loads(path.read_text())
    loaded = measured = 0
    start = time.perf_counter()
    for noise in args.noise:
        todo: list[str] = []
        for group in folders:
            key = cache_key(group, noise, args.seeds, args.strategy, hashes[group])
            if use_cache and key in cache:
                checkout.runs += [{**r, "group": group} for r in cache[key]["runs"]]
                loaded += 1
            else:
                todo.append(group)
        if not todo:
            continue
        out = work / f"{checkout.role}-{noise}.json"
        runs = run_bench(checkout, [folders[g] for g in todo], noise, args, out)
        group_of = {p.name: g for g in todo for p in folders[g].iterdir()}
        for r in runs:
            r["group"] = group_of[r["maze"]]
            r.setdefault("noise", noise)
        checkout.runs += runs
        measured += len(todo)
        if checkout.role == "baseline" and not checkout.dirty:
            for group in todo:
                key = cache_key(group, noise, args.seeds, args.strategy, hashes[group])
                cache[key] = {
                    "measured_at": time.strftime("%Y-%m-%d %H:%M:%S"),
                    "machine": machine(),
                    "runs": [
                        {k: v for k, v in r.items() if k != "group"}
                        for r in runs
                        if r["group"] == group
                    ],
                }
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(cache))
    checkout.wall_s = time.perf_counter() - start
    if loaded and measured:
        checkout.source = f"{measured} group×noise measured now, {loaded} loaded from {path}"
    elif loaded:
        checkout.source = f"loaded from {path}, NOT measured in this run"
    else:
        checkout.source = "measured in this run"


# -- the table ------------------------------------------------------------------


def after_target(r: Run) -> float | None:
    found = r.get("found_target_s")
    return None if found is None else r["sim_time_s"] - found


def field_or_none(name: str, transform: Callable[[Any], float] = float) -> Callable[[Run], Any]:
    return lambda r: transform(r[name]) if name in r else None


METRICS = [
    Metric("runs", over(len, lambda r: 1), "{:.0f}"),
    Metric("home", over(mean, lambda r: r["outcome"] == "home"), "{:.1%}"),
    Metric("return = true shortest", over(mean, is_shortest), "{:.1%}"),
    Metric("map errors (total)", over(total, lambda r: len(r.get("map_errors") or [])), "{:.0f}"),
    Metric("collisions (total)", over(total, lambda r: r["collisions"]), "{:.0f}"),
    Metric("collisions per run", over(mean, lambda r: r["collisions"]), "{:.2f}"),
    Metric("robot time median s", over(median, lambda r: r["sim_time_s"]), "{:.1f}", True),
    Metric("robot time mean s", over(mean, lambda r: r["sim_time_s"]), "{:.1f}", True),
    Metric("robot time max s", over(max, lambda r: r["sim_time_s"]), "{:.1f}", True),
    Metric("s per cell moved (median)", over(median, per_cell), "{:.2f}", True),
    Metric("cells moved median", over(median, cells_moved), "{:.1f}", True),
    Metric(
        "to target median s", over(median, lambda r: phase_time(r, "searching")), "{:.1f}", True
    ),
    Metric("proving median s", over(median, lambda r: phase_time(r, "proving")), "{:.1f}", True),
    Metric("return median s", over(median, lambda r: phase_time(r, "returning")), "{:.1f}", True),
    Metric("after target median s", over(median, after_target), "{:.1f}", True),
    Metric("recoveries (total)", over(total, field_or_none("recoveries")), "{:.0f}"),
    Metric("recoveries per run", over(mean, field_or_none("recoveries")), "{:.2f}"),
    Metric(
        "proof complete",
        over(mean, field_or_none("proof", lambda p: p == "complete")),
        "{:.1%}",
    ),
]


def block(title: str, columns: list[tuple[str, list[Run]]]) -> list[str]:
    return metric_block(title, columns, METRICS)


def failures(checkout: Checkout) -> list[str]:
    lines = []
    for r in sorted(checkout.runs, key=lambda r: (r["group"], r["noise"], r["maze"], r["seed"])):
        problems = []
        if r["outcome"] != "home":
            found = r.get("found_target_s")
            where = f"target found at {found:.0f} s" if found is not None else "target not found"
            problems.append(f"{r['outcome']} at {r['sim_time_s']:.0f} s ({where})")
        elif not is_shortest(r):
            problems.append(
                f"return {r['return_cells']} cells, shortest {r.get('shortest_return_cells')}"
            )
        if r.get("map_errors"):
            problems.append(f"{len(r['map_errors'])} map errors")
        if r["collisions"]:
            problems.append(f"{r['collisions']} collisions")
        if problems:
            lines.append(
                f"  {checkout.role:9} {GROUPS[r['group']]:16} {r['noise']:7} {r['maze']:34} "
                f"seed {r['seed']}: " + "; ".join(problems)
            )
    return lines


def report(
    checkouts: list[Checkout], groups: list[str], args: argparse.Namespace, wall_s: float
) -> str:
    lines = [
        "# Robot time (simulated seconds; deterministic, independent of machine load)",
        f"machine: {machine()}",
        f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}",
        f"strategy {args.strategy}, seeds 1-{args.seeds}, jobs {args.jobs}",
        *(c.describe() for c in checkouts),
        "",
    ]
    for group in groups:
        for noise in args.noise:
            columns = [
                (c.role, [r for r in c.runs if r["group"] == group and r["noise"] == noise])
                for c in checkouts
            ]
            mazes = len({r["maze"] for _, rows in columns for r in rows})
            lines += block(
                f"{GROUPS[group]} · noise {noise} · {mazes} maze{'s' if mazes != 1 else ''}",
                columns,
            )
            lines.append("")
    lines.append(
        "Runs that were not home by the true shortest route, or with map errors or collisions:"
    )
    found = [line for c in checkouts for line in failures(c)]
    lines += found or ["  none"]
    lines.append("")
    lines += [f"wall time {c.role}: {c.wall_s:.0f} s" for c in checkouts]
    lines.append(f"wall time total: {wall_s:.0f} s")
    lines.append(
        "notes: medians and means are over every run, failed ones included (a timeout counts "
        "at its limit); s per cell moved = sim_time_s / (explore + prove + return cells), "
        "median over runs; 'after target' = sim_time_s - found_target_s (proving + return); "
        "ratio = candidate / baseline."
    )
    return "\n".join(lines)


# -- command line -----------------------------------------------------------------


def csv(choices: Iterable[str]) -> Callable[[str], list[str]]:
    allowed = list(choices)

    def parse(text: str) -> list[str]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        bad = [t for t in items if t not in allowed]
        if bad or not items:
            raise argparse.ArgumentTypeError(f"choose from {', '.join(allowed)}")
        return items

    return parse


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--baseline", default=DEFAULT_BASELINE, metavar="REF", help="commit to compare against"
    )
    p.add_argument(
        "--candidate", type=Path, default=SCRIPT_REPO, metavar="PATH", help="checkout under test"
    )
    p.add_argument("--baseline-only", action="store_true", help="measure the baseline alone")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--seeds", type=int, default=3, help="seeds 1…N per maze (default 3)")
    p.add_argument(
        "--noise", type=csv(NOISE_LEVELS), default=list(NOISE_LEVELS), help="default,high"
    )
    p.add_argument("--groups", type=csv(GROUPS), default=list(GROUPS), help=",".join(GROUPS))
    p.add_argument("--gen8", type=int, default=32, help="generated 8x8 mazes (default 32)")
    p.add_argument("--gen16", type=int, default=6, help="generated 16x16 mazes (default 6)")
    p.add_argument("--strategy", default="proven", help="proven or paper (default proven)")
    p.add_argument(
        "--quick", action="store_true", help="noise default, 1 seed, 8 + 2 generated mazes"
    )
    p.add_argument("--reuse-baseline", action="store_true", help="load the baseline from the cache")
    p.add_argument(
        "--fresh", action="store_true", help="re-measure the baseline even with --reuse-baseline"
    )
    p.add_argument(
        "--json-out", type=Path, metavar="FILE", help="write every run of both checkouts here"
    )
    args = p.parse_args(argv)
    if args.quick:
        args.noise, args.seeds, args.gen8, args.gen16 = ["default"], 1, 8, 2
    if min(args.jobs, args.seeds, args.gen8, args.gen16) < 1:
        p.error("--jobs, --seeds, --gen8 and --gen16 must be at least 1")
    return args


def raw_report(checkouts: list[Checkout], args: argparse.Namespace) -> dict[str, Any]:
    """Every run of every checkout, with what was compared, for a later look or a re-table."""
    return {
        "machine": machine(),
        "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "checkouts": [
            {
                "role": c.role,
                "sha": c.sha,
                "dirty": c.dirty,
                "path": str(c.path),
                "source": c.source,
                "wall_s": round(c.wall_s, 1),
                "runs": c.runs,
            }
            for c in checkouts
        ],
    }


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    started = time.perf_counter()
    baseline = baseline_checkout(SCRIPT_REPO, args.baseline)
    checkouts = [baseline]
    if not args.baseline_only:
        checkouts.append(candidate_checkout(args.candidate))
    for c in checkouts:
        check_imports_from(c)
    with tempfile.TemporaryDirectory(prefix="pf-bench-") as tmp:
        root = Path(tmp)
        folders = build_maze_set(root, args.groups, args, checkouts[-1])
        for c in checkouts:
            use_cache = c.role == "baseline" and args.reuse_baseline and not args.fresh
            measure(c, folders, args, root, use_cache)
    text = report(checkouts, args.groups, args, time.perf_counter() - started)
    print(text)
    if args.json_out:
        args.json_out.write_text(json.dumps(raw_report(checkouts, args), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
