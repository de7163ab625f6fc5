"""The agent step alone, before/after: recorded perceptions replayed through two trees.

    python benchmarks/bench_agent_step.py [--baseline REF] [--rounds N] [--mazes M ...]

The perceptions of headless runs on the named mazes (seed 1, default noise)
are recorded once with each tree, then each tree's own recording is replayed
through a fresh ``Agent`` of that tree, alternately, ``--rounds`` times each;
it prints the best µs per step of each.  Each tree replays its own recording
because a perception's type may change between trees (a pickle of the old
one need not load in the new agent).  When the baseline's recording does
load in this tree, it is replayed here too and the bench says whether the two
trees made the very same decisions on it (the digest of every step's
decision, pose and map version); otherwise it says why they cannot be
compared.  Without the simulator, filter and event loop around it, the
figure moves with the agent code only; compare within one run (the machine
is shared and noisy).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_runtime import REPO, baseline_tree
from bench_support import machine

_PROBE = Path(__file__).resolve().parent / "agent_step_probe.py"
MAZES = ["8x8-loops-a", "8x8-loops-b", "8x8-tree-a", "8x8-open", "lab-8x8"]


def _probe(tree: Path, *args: str) -> dict[str, object]:
    out = subprocess.run(
        [sys.executable, str(_PROBE), *args],
        check=True,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(tree)},
        cwd=tempfile.gettempdir(),  # never the repo: cwd would shadow PYTHONPATH
    ).stdout
    return json.loads(out.splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="086d01f", help="git ref to compare with")
    parser.add_argument("--rounds", type=int, default=3, help="alternating replays per tree")
    parser.add_argument("--mazes", nargs="+", default=MAZES)
    args = parser.parse_args()
    print(f"# Pathfinder agent-step benchmark\nmachine: {machine()}")
    base = baseline_tree(args.baseline)
    with tempfile.TemporaryDirectory() as tmp:
        recordings = {
            tree: str(Path(tmp) / f"{name}.pickle")
            for name, tree in (("base", base), ("this", REPO))
        }
        steps = {
            tree: _probe(tree, "record", rec, *args.mazes)["steps"]
            for tree, rec in recordings.items()
        }
        results: dict[str, list[dict[str, object]]] = {"before": [], "after": []}
        for _ in range(args.rounds):
            results["before"].append(_probe(base, "replay", recordings[base], "3"))
            results["after"].append(_probe(REPO, "replay", recordings[REPO], "3"))
        try:
            cross: dict[str, object] | str = _probe(REPO, "replay", recordings[base], "1")
        except subprocess.CalledProcessError as exc:
            last = (exc.stderr or "").strip().splitlines()
            cross = last[-1] if last else f"exit {exc.returncode}"
    before = min(float(r["us_per_step"]) for r in results["before"])  # type: ignore[arg-type]
    after = min(float(r["us_per_step"]) for r in results["after"])  # type: ignore[arg-type]
    mazes = ", ".join(args.mazes)
    print(f"\nperceptions of {mazes} (seed 1), each tree its own, replayed {args.rounds}x3")
    print(f"steps recorded: before {steps[base]}, after {steps[REPO]}")
    print(f"{'figure':28s} {'before':>10s} {'after':>10s} {'after/before':>13s}")
    print(f"{'agent step µs/step':28s} {before:10.2f} {after:10.2f} {after / before:12.2f}x")
    if isinstance(cross, str):
        print(
            f"identical decisions: not comparable, the baseline's perceptions do not load ({cross})"
        )
        return 0
    base_digests = {str(r["digest"]) for r in results["before"]}
    same = base_digests == {str(cross["digest"])}
    print(f"identical decisions on the baseline's perceptions: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
