"""Pure Python against the compiled wheel: µs per control cycle, side by side.

    python benchmarks/bench_compiled.py [--rounds N]

Builds this tree's standard wheel (hatch_build.py compiles the modules that
pyproject.toml lists with mypyc, and the C module that draws the simulator's
normals without numpy), unpacks it in the temp folder, and runs the same
headless run (runtime_probe.py, the probe maze, seed 1) on the source tree
(pure) and on the unpacked wheel (compiled), interleaved round by round:
medians of wall and CPU time per control cycle with asyncio and uvloop, the
in-process speed factor, and the whole ``pathfinder run`` process.  Per-stage
rows are bench_runtime.py's: its probe wraps the stages' methods, which a
compiled class does not allow.  Every figure comes from this one run, on the
machine printed at the top; CPU time per cycle is the steadier figure on a
shared machine.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from bench_runtime import PROBE_MAZE, REPO, _probe, _whole_process
from bench_support import machine


def compiled_tree() -> tuple[Path, float]:
    """This tree's standard wheel, unpacked in a fresh temp folder, and its build time (s)."""
    out = Path(tempfile.mkdtemp(prefix="pf-bench-compiled-"))
    started = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), str(REPO)],
        check=True,
        capture_output=True,
    )
    built = time.perf_counter() - started
    (wheel,) = out.glob("pathfinder-*.whl")
    if wheel.name.endswith("-none-any.whl"):
        raise SystemExit(f"{wheel.name} is pure Python: no C compiler or Python headers here")
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(out / "tree")
    return out / "tree", built


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7, help="interleaved pure/compiled rounds")
    args = parser.parse_args()
    print(f"# Pathfinder: pure Python / mypyc-compiled\nmachine: {machine()}")
    tree, built = compiled_tree()
    print(f"standard wheel built (mypyc and C extensions included) in {built:.0f} s")
    trees = {"pure": REPO, "compiled": tree}
    loops = ["asyncio", "uvloop"] if importlib.util.find_spec("uvloop") else ["asyncio"]
    samples: dict[str, dict[str, list[float]]] = {k: {} for k in trees}
    for i in range(args.rounds):
        order = list(trees.items()) if i % 2 == 0 else list(trees.items())[::-1]
        for label, path in order:
            got: dict[str, float] = {}
            for loop in loops:
                run = _probe(path, "speed", loop)
                got[f"µs/cycle, {loop}"] = run["us_per_cycle"]
                got[f"CPU µs/cycle, {loop}"] = run["cpu_us_per_cycle"]
                got[f"in-process speed, {loop}"] = run["speed"]
            got.update(_whole_process(path, "auto"))
            for key, value in got.items():
                samples[label].setdefault(key, []).append(value)
    print(f"\n## {PROBE_MAZE} seed 1, default noise: medians of {args.rounds} interleaved rounds")
    print(f"{'figure':28} {'pure':>10} {'compiled':>10} {'difference':>11} {'ratio':>7}")
    for key in samples["pure"]:
        pure, fast = (statistics.median(samples[k][key]) for k in trees)
        unit = "x" if "speed" in key else " "
        digits = 3 if key.endswith(" s") else 1  # seconds to the ms: the overhead aim is 0.2 s
        print(
            f"{key:28} {pure:>9.{digits}f}{unit} {fast:>9.{digits}f}{unit} "
            f"{fast - pure:>+10.{digits}f}{unit} {fast / pure:>6.2f}x"
        )
    print("whole process = `pathfinder run` with the loop it picks itself")
    return 0


if __name__ == "__main__":
    sys.exit(main())
