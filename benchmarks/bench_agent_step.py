"""The agent step alone, before/after: the same recorded perceptions replayed through two trees.

    python benchmarks/bench_agent_step.py [--baseline REF] [--rounds N] [--mazes M ...]

The perceptions of headless runs on the named mazes (seed 1, default noise)
are recorded once with the baseline tree, then replayed through a fresh
``Agent`` of the baseline and of this tree, alternately, ``--rounds`` times
each; it prints the best µs per step of each and whether the two made the
very same decisions (the digest of every step's decision, pose and map
version).  Without the simulator, filter and event loop around it, the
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
        recording = str(Path(tmp) / "perceptions.pickle")
        steps = _probe(base, "record", recording, *args.mazes)["steps"]
        results: dict[str, list[dict[str, object]]] = {"before": [], "after": []}
        for _ in range(args.rounds):
            results["before"].append(_probe(base, "replay", recording, "3"))
            results["after"].append(_probe(REPO, "replay", recording, "3"))
    before = min(float(r["us_per_step"]) for r in results["before"])  # type: ignore[arg-type]
    after = min(float(r["us_per_step"]) for r in results["after"])  # type: ignore[arg-type]
    digests = {str(r["digest"]) for rs in results.values() for r in rs}
    print(f"\n{steps} perceptions of {', '.join(args.mazes)} (seed 1), replayed {args.rounds}x3")
    print(f"{'figure':28s} {'before':>10s} {'after':>10s} {'after/before':>13s}")
    print(f"{'agent step µs/step':28s} {before:10.2f} {after:10.2f} {after / before:12.2f}x")
    same = "yes" if len(digests) == 1 else "NO"
    print(f"identical decisions: {same} ({', '.join(sorted(d[:16] for d in digests))})")
    return 0 if len(digests) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
