"""Robots sharing the arena on our emulator (lockstep): issue 22's figures, before → after.

    python benchmarks/bench_company.py [--seeds 4] [--first-seed 1] [--cases own3,own5,corridor]
        [--lab LAB.xml --grid GRID.xml] [--config F.toml] [--baseline REF
        [--baseline-config F.toml] [--candidate PATH] [--reuse-baseline] [--fresh]]
        [--jobs N] [--json PATH]

Each case is several Pathfinder robots started at once on one emulated lab, every one a
whole ``pathfinder run --ciberrato --robot-id k`` (``run_robots_on_emulator``).  Per
robot: home or not, robot time, the emulator's collisions and score, and the walls its
map holds where the lab has none.  A robot *meets every figure* (issue 22's "done
means") when it is home with at most 2 collisions, a score of at most 2 × collisions + 5
and no such wall.

The cases are our own labs, built here and handed to both checkouts as walls:

- ``own3``: 14 × 7, loops 0.2, three robots at (1, 3), (1, 1), (1, 5), target (12, 3);
- ``own5``: 8 × 5, loops 0.6, five robots round (1, 2), target (6, 2);
- ``corridor``: a one-cell corridor 9 and 11 cells long with one way round it, two
  robots starting head-on at its ends;

and with ``--lab/--grid`` a CiberRato lab of yours (say the PathFinder default one)
with its grid's first 3 and first 5 positions.  Every case runs for seeds
``--first-seed`` … ``--first-seed + --seeds − 1``.

**Read the totals, not one case.** Robots that meet interact: a change anywhere moves
every later meeting, and the set moves by chance as much as by most rules.  On the
144-robot set of docs/agent.md (the default lab among them) a change that should do
nothing (``dead_reckoning.compass_sigma_deg`` 2.0 → 2.01) took robots meeting every
figure from 117 to 107 and collisions from 100 to 147.  So compare over several seed
ranges (``--first-seed 1``, ``11``, ``21``…) before calling a rule better.

``--baseline REF`` runs the same cases on REF's code (a detached worktree, as in
``bench_ciberrato_runs.py``) and prints both side by side; ``--config`` /
``--baseline-config`` give either side a configuration file (both the same tree, two
settings: ``--baseline HEAD --config on.toml``).  ``--reuse-baseline`` loads the
baseline's cases from ``~/.cache/pathfinder-bench/company-<sha>.json`` when they are
there; ``--fresh`` measures them again.  Every case is its own process
(``company_run_worker.py``), ``--jobs`` at once; nothing but the wall time depends on it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import re
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench_support import (
    Checkout,
    baseline_checkout,
    cache_file,
    candidate_checkout,
    check_imports_from,
    checkout_env,
    machine,
    maze_doc,
)

from pathfinder.maze.files import load_maze
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze
from pathfinder.testing.ciberrato_runs import corridor_with_a_way_round

SCRIPT_REPO = Path(__file__).resolve().parent.parent
WORKER = Path(__file__).resolve().parent / "company_run_worker.py"
CACHE_PREFIX = "company-"
CASES = ("own3", "own5", "corridor")
UNITS_PER_CELL = 2.0  # CiberRato: a cell is 2 lab units
OWN3_STARTS = ((1, 3), (1, 1), (1, 5))
OWN5_STARTS = ((1, 2), (0, 0), (0, 4), (3, 0), (3, 4))
CORRIDORS = (9, 11)
MAX_COLLISIONS = 2  # issue 22's done means, per robot
SCORE_SLACK = 5  # …and a score of at most 2 × collisions + this


@dataclass(frozen=True)
class Case:
    name: str
    maze: Maze
    seed: int
    poses: tuple[tuple[float, float, float], ...]  # lab units, radians

    @property
    def key(self) -> str:
        walls = repr((self.maze.horizontal, self.maze.vertical, self.maze.targets, self.poses))
        return f"{self.name}|{hashlib.sha256(walls.encode()).hexdigest()[:16]}"


def at_centres(cells: tuple[tuple[int, int], ...], theta: float = 0.0) -> tuple:
    u = UNITS_PER_CELL
    return tuple((u * (x + 0.5), u * (y + 0.5), theta) for x, y in cells)


def grid_poses(grid: Path) -> tuple[tuple[float, float, float], ...]:
    text = grid.read_text(encoding="utf-8")
    found = re.findall(r'<Position\s+X="([-\d.]+)"\s+Y="([-\d.]+)"(?:\s+Dir="([-\d.]+)")?', text)
    if not found:
        raise SystemExit(f"{grid}: no <Position X=… Y=…> in it")
    return tuple((float(x), float(y), math.radians(float(d or 0))) for x, y, d in found)


def cases(args: argparse.Namespace) -> list[Case]:
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    wanted = [c for c in args.cases.split(",") if c]
    for name in wanted:
        if name not in CASES:
            raise SystemExit(f"--cases: unknown case {name!r} (choose from {', '.join(CASES)})")
    out: list[Case] = []
    if args.lab is not None:
        lab = load_maze(args.lab, args.grid)
        poses = grid_poses(args.grid)
        for robots in (3, 5):
            if robots <= len(poses):
                for s in seeds:
                    out.append(Case(f"{lab.name} {robots} robots", lab, s, poses[:robots]))
    for s in seeds:
        if "own3" in wanted:
            maze = generate_maze(
                14, 7, seed=s, loop_fraction=0.2, start=OWN3_STARTS[0], target=(12, 3)
            )
            out.append(Case(f"own3 14x7 lab {s}", maze, s, at_centres(OWN3_STARTS)))
        if "own5" in wanted:
            maze = generate_maze(
                8, 5, seed=s, loop_fraction=0.6, start=OWN5_STARTS[0], target=(6, 2)
            )
            out.append(Case(f"own5 8x5 lab {s}", maze, s, at_centres(OWN5_STARTS)))
        if "corridor" in wanted:
            for length in CORRIDORS:
                u = UNITS_PER_CELL
                ends = ((u * 0.5, u * 1.5, 0.0), (u * (length - 0.5), u * 1.5, math.pi))
                out.append(Case(f"corridor {length}", corridor_with_a_way_round(length), s, ends))
    return out


def one_case(checkout: Checkout, case: Case, config: str | None) -> dict[str, Any]:
    task = json.dumps(
        {"maze": maze_doc(case.maze), "seed": case.seed, "poses": case.poses, "config": config}
    )
    bench = Path(__file__).resolve().parent
    with tempfile.TemporaryDirectory(prefix="pf-company-") as cwd:
        done = subprocess.run(
            [sys.executable, str(WORKER)],
            input=task,
            env=checkout_env(checkout, bench),
            cwd=cwd,
            capture_output=True,
            text=True,
        )
    where = f"{checkout.role} {checkout.sha[:10]}, {case.name} seed {case.seed}"
    if done.returncode:
        raise SystemExit(f"{where}: the case failed (exit {done.returncode}):\n{done.stderr}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    for module, path in out["imported"].items():
        if not Path(path).resolve().is_relative_to(checkout.path):
            raise SystemExit(f"{where}: {module} came from {path}, not from {checkout.path}")
    return {"case": case.name, "seed": case.seed, "robots": out["robots"]}


def meets(r: dict[str, Any]) -> bool:
    return (
        r["outcome"] == "home"
        and r["collisions"] <= MAX_COLLISIONS
        and r["score"] is not None
        and r["score"] <= 2 * r["collisions"] + SCORE_SLACK
        and not r["phantom_walls"]
    )


def robot_time(r: dict[str, Any]) -> float:
    """Robot time, a robot not home counted at the time limit."""
    if r["outcome"] == "home" and r["sim_time_s"] is not None:
        return float(r["sim_time_s"])
    return float(r.get("time_limit_s") or r["sim_time_s"] or 0.0)


def cell(r: dict[str, Any]) -> str:
    mark = "H" if r["outcome"] == "home" else "T"
    walls = f" ph{len(r['phantom_walls'])}" if r["phantom_walls"] else ""
    return f"{mark}{number(r['sim_time_s'])}/{r['collisions']}{walls}{'' if meets(r) else '*'}"


def totals(results: list[dict[str, Any]]) -> dict[str, float]:
    robots = [r for res in results for r in res["robots"]]
    times = [robot_time(r) for r in robots]
    return {
        "robots": len(robots),
        "home": sum(r["outcome"] == "home" for r in robots),
        "meeting every figure": sum(meets(r) for r in robots),
        "collisions": sum(r["collisions"] for r in robots),
        "robots with > 2 collisions": sum(r["collisions"] > MAX_COLLISIONS for r in robots),
        "phantom walls": sum(len(r["phantom_walls"]) for r in robots),
        "robot time mean s": statistics.fmean(times) if times else math.nan,
        "robot time median s": statistics.median(times) if times else math.nan,
        "lockstep timeouts": max((r["lockstep_timeouts"] for r in robots), default=0),
    }


def number(value: float | None) -> str:
    if value is None:
        return "—"
    return f"{value:.1f}" if isinstance(value, float) else str(value)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[2], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seeds", type=int, default=4, help="seeds per case (default 4)")
    p.add_argument("--first-seed", type=int, default=1, help="the first seed (default 1)")
    p.add_argument("--cases", default=",".join(CASES), help="own3,own5,corridor (default all)")
    p.add_argument("--lab", type=Path, help="a CiberRato lab file to add, with --grid")
    p.add_argument("--grid", type=Path, help="its grid file (the start positions)")
    p.add_argument("--config", type=Path, help="the candidate's configuration (TOML)")
    p.add_argument("--baseline", metavar="REF", help="also run REF's code, side by side")
    p.add_argument("--baseline-config", type=Path, help="the baseline's configuration (TOML)")
    p.add_argument("--candidate", type=Path, default=SCRIPT_REPO, help="the tree under test")
    p.add_argument("--reuse-baseline", action="store_true", help="load cached baseline cases")
    p.add_argument("--fresh", action="store_true", help="measure the baseline again")
    p.add_argument("--jobs", type=int, default=2, help="cases at once (default 2)")
    p.add_argument("--json", type=Path, help="write every robot of every case here")
    args = p.parse_args(argv)
    if (args.lab is None) != (args.grid is None):
        p.error("--lab and --grid go together")
    if args.seeds < 1 or args.jobs < 1:
        p.error("--seeds and --jobs are at least 1")
    for flag in ("config", "baseline_config", "lab", "grid"):
        path = getattr(args, flag)
        if path is not None and not path.is_file():
            p.error(f"--{flag.replace('_', '-')}: no such file {path}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    todo = cases(args)
    sides: list[tuple[Checkout, str | None]] = []
    if args.baseline:
        base_config = args.baseline_config.read_text() if args.baseline_config else None
        sides.append((baseline_checkout(args.candidate.resolve(), args.baseline), base_config))
    config = args.config.read_text() if args.config else None
    sides.append((candidate_checkout(args.candidate), config))
    for checkout, _ in sides:
        check_imports_from(checkout)
    print(f"# robots sharing the arena, on our emulator (lockstep)\nmachine: {machine()}")
    for checkout, conf in sides:
        print(f"{checkout.describe()}  config: {'given' if conf else 'defaults'}")
    cached: dict[str, dict[str, Any]] = {}
    reuse = bool(args.baseline) and args.reuse_baseline and not args.fresh
    cache_path = None
    if args.baseline:
        base = sides[0][0]
        digest = hashlib.sha256((sides[0][1] or "").encode()).hexdigest()[:12]
        cache_path = cache_file(f"{base.sha}-{digest}", CACHE_PREFIX)
        if reuse and cache_path.exists():
            cached = json.loads(cache_path.read_text())
            base.source = "loaded from cache"
    started = time.monotonic()
    pool = ThreadPoolExecutor(max_workers=args.jobs)
    futures: list[list[Future[dict[str, Any]]]] = []
    for case in todo:  # interleaved, so load falls on both sides alike
        row = []
        for checkout, conf in sides:
            key = f"{case.key}|seed{case.seed}"
            if checkout.role == "baseline" and key in cached:
                hit: Future[dict[str, Any]] = Future()
                hit.set_result(cached[key])
                row.append(hit)
            else:
                row.append(pool.submit(one_case, checkout, case, conf))
        futures.append(row)
    results: list[list[dict[str, Any]]] = [[] for _ in sides]
    print(f"\n{'case':28} {'seed':>4}  " + "  →  ".join(c.role for c, _ in sides))
    for case, row in zip(todo, futures, strict=True):
        done = [f.result() for f in row]
        for i, res in enumerate(done):
            results[i].append(res)
        shown = "  →  ".join(", ".join(cell(r) for r in res["robots"]) for res in done)
        print(f"{case.name:28} {case.seed:>4}  {shown}", flush=True)
    pool.shutdown()
    if cache_path is not None and not sides[0][0].dirty:
        keep = {f"{c.key}|seed{c.seed}": r for c, r in zip(todo, results[0], strict=True)}
        cache_path.parent.mkdir(parents=True, exist_ok=True)
        cache_path.write_text(json.dumps({**cached, **keep}))
    print("\n## totals (H home / T not, robot time s / collisions, phN walls where the lab")
    print("## has none, * misses a figure; robot time of a robot not home: the time limit)")
    sums = [totals(res) for res in results]
    width = max(len(k) for k in sums[0])
    print(f"{'':{width}}  " + "  ".join(f"{c.role:>10}" for c, _ in sides))
    for key in sums[0]:
        print(f"{key:{width}}  " + "  ".join(f"{number(s[key]):>10}" for s in sums))
    if len(sides) == 2:
        differ = sum(a != b for a, b in zip(results[0], results[1], strict=True))
        print(f"\ncases whose robots differ between the two sides: {differ} of {len(todo)}")
    print(f"wall time: {time.monotonic() - started:.0f} s, --jobs {args.jobs}")
    if args.json is not None:
        doc = {c.role: res for (c, _), res in zip(sides, results, strict=True)}
        args.json.write_text(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
