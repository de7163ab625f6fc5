"""Home before the clock: runs on 14x7 labs (the CiberRato PathFinder size) under a time limit.

The PathFinder challenge gives a run 5000 cycles of 50 ms: 250 s. This benchmark
generates 14x7 mazes of our own (start on the left, target on the right, as in
the challenge's labs; loops so that proving matters), runs ``pathfinder bench``
on them with ``--time-limit``, and prints per noise level how many runs were
home before the limit, how the route home was settled (proof complete, not
needed, cut short), how often the return was the true shortest, and the
estimated against the actual return time.  Robot time is deterministic, so the
figures do not depend on the machine's load.

    python benchmarks/bench_time_limit.py [--limit 250] [--mazes 10] [--seeds 3] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_support import lab_14x7, machine

REPO = Path(__file__).resolve().parent.parent
LOOPS = (0.1, 0.2, 0.3)


def write_labs(folder: Path, count: int) -> None:
    for seed in range(1, count + 1):
        maze = lab_14x7(seed, LOOPS)
        (folder / f"{maze.name}.txt").write_text(maze.to_text())


def bench(folder: Path, noise: str, args: argparse.Namespace) -> list[dict]:
    out = folder / f"report-{noise}.json"
    cmd = [
        sys.executable,
        "-m",
        "pathfinder",
        "bench",
        str(folder),
        "--seeds",
        str(args.seeds),
        "--noise",
        noise,
        "--jobs",
        str(args.jobs),
        "--time-limit",
        str(args.limit),
        "--out",
        str(out),
    ]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    subprocess.run(cmd, env=env, cwd=REPO, stdout=subprocess.DEVNULL, check=False)
    return json.loads(out.read_text())


def table(noise: str, runs: list[dict], limit: float) -> list[str]:
    home = [r for r in runs if r["outcome"] == "home"]
    in_time = [r for r in home if r["sim_time_s"] < limit]
    shortest = [r for r in home if r["return_cells"] == r.get("shortest_return_cells")]
    proofs = {
        k: sum(1 for r in runs if r.get("proof") == k)
        for k in ("complete", "not needed", "cut short")
    }
    ratios = [
        r["return_estimate_s"] / r["phase_times"]["return_s"]
        for r in home
        if r.get("return_estimate_s") and (r.get("phase_times") or {}).get("return_s")
    ]
    lines = [
        f"## noise {noise}: {len(runs)} runs, limit {limit:g} s",
        f"home before the limit        {len(in_time):4} / {len(runs)}",
        f"return = true shortest        {len(shortest):4} / {len(runs)}",
        f"proof complete / not needed / cut short   "
        f"{proofs['complete']} / {proofs['not needed']} / {proofs['cut short']}",
        f"robot time median / max      {statistics.median(r['sim_time_s'] for r in runs):6.1f} / "
        f"{max(r['sim_time_s'] for r in runs):6.1f} s",
        f"collisions, map errors       {sum(r['collisions'] for r in runs)}, "
        f"{sum(len(r.get('map_errors', [])) for r in runs)}",
    ]
    if ratios:
        lines.append(
            f"return estimate ÷ actual     median {statistics.median(ratios):.2f}, "
            f"lowest {min(ratios):.2f} (below 1: the estimate was optimistic)"
        )
    for r in runs:
        if r["outcome"] != "home" or r["sim_time_s"] >= limit:
            lines.append(
                f"  not home in time: {r['maze']} seed {r['seed']}: {r['outcome']} "
                f"at {r['sim_time_s']:.0f} s, proof {r.get('proof')}"
            )
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--limit", type=float, default=250.0)
    p.add_argument("--mazes", type=int, default=10)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--noise", default="default,high")
    args = p.parse_args(argv)
    started = time.monotonic()
    print(f"machine: {machine()}")
    ok = True
    with tempfile.TemporaryDirectory(prefix="pf-labs-") as tmp:
        folder = Path(tmp)
        write_labs(folder, args.mazes)
        for noise in args.noise.split(","):
            runs = bench(folder, noise, args)
            print("\n".join(table(noise, runs, args.limit)))
            ok &= all(r["outcome"] == "home" and r["sim_time_s"] < args.limit for r in runs)
    print(f"wall time {time.monotonic() - started:.0f} s")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
