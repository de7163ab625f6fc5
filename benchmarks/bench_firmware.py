"""The C firmware (firmware/): its cost per cycle, a long sanitizer fuzz, and whole runs
against the Python emulator, side by side.

Run: ``python benchmarks/bench_firmware.py [--fuzz-iterations N] [--seeds 1,2] [--mazes a,b]``.

* cycle: the firmware's own work per 40 ms cycle on this machine (one MOTORS decoded
  and applied, one SENSORS built, CRC'd, COBS-encoded and queued), in nanoseconds and,
  when valgrind is installed, in instructions — the figure docs/firmware.md turns into
  the MR32's time budget;
* fuzz: ``make -C firmware fuzz`` — N hostile streams through the decoder, link rules and
  cycle under AddressSanitizer and UndefinedBehaviorSanitizer (the test suite runs
  20 000);
* runs: ``emulate --firmware`` against ``emulate`` as the robot side of a whole
  ``run --serial`` (lockstep over a real pty, default noise): the outcome, cycles and
  robot time of each, whether the results are identical, and the wall time each took.
"""

from __future__ import annotations

import argparse
import asyncio
import re
import subprocess
import sys
import time
from pathlib import Path

from bench_support import machine

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "firmware"
sys.path.insert(0, str(ROOT / "tests"))

from test_link_run import run_over_pty  # noqa: E402  (the tests' serial run, both sides)

from pathfinder.maze.files import builtin_names  # noqa: E402

KEYS = ("outcome", "cycles", "explore_cells", "return_path", "sim_time_s", "map")


def make(*targets: str, **variables: str) -> str:
    args = [
        "make",
        "-s",
        "-C",
        str(FIRMWARE),
        *targets,
        *(f"{k}={v}" for k, v in variables.items()),
    ]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{done.stdout}{done.stderr}")
    return done.stdout


def instructions_per_cycle() -> float | None:
    """x86-64 instructions per cycle, from two callgrind runs of different lengths."""
    counts = []
    for n in (20000, 40000):
        try:
            done = subprocess.run(
                ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                 str(FIRMWARE / "build" / "bench-cycle"), str(n)],
                capture_output=True, text=True,
            )  # fmt: skip
        except FileNotFoundError:
            return None
        match = re.search(r"Collected : (\d+)", done.stderr)
        if match is None:
            return None
        counts.append(int(match[1]))
    return (counts[1] - counts[0]) / 20000  # one busy cycle + one idle poll each


async def compare_runs(mazes: list[str], seeds: list[int]) -> None:
    print(f"{'maze':<14} {'seed':>4} | {'python':>24} | {'C firmware':>24} | same | wall py / C")
    for name in mazes:
        for seed in seeds:
            results, walls = [], []
            for side in ("python", "c"):
                start = time.perf_counter()
                summary, _ = await run_over_pty(name, seed, side)
                walls.append(time.perf_counter() - start)
                results.append({k: summary.get(k) for k in KEYS})
            py, c = results
            cell = "{outcome} {cycles} cyc {sim_time_s:.1f} s"
            print(
                f"{name:<14} {seed:>4} | {cell.format(**py):>24} | {cell.format(**c):>24} | "
                f"{'yes' if py == c else 'NO ':>4} | {walls[0]:.1f} s / {walls[1]:.1f} s",
                flush=True,
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fuzz-iterations", type=int, default=1_000_000)
    parser.add_argument("--seeds", default="1", help="comma-separated run seeds")
    parser.add_argument("--mazes", help="comma-separated built-in mazes (default: all examples)")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    make("host", "build/bench-cycle")
    print(make("bench").strip())
    per_cycle = instructions_per_cycle()
    if per_cycle is not None:
        print(f"firmware work per cycle: {per_cycle:.0f} x86-64 instructions (callgrind)")
    start = time.perf_counter()
    out = make("fuzz", FUZZ_ITERATIONS=str(args.fuzz_iterations))
    print(f"{out.strip()} ({time.perf_counter() - start:.0f} s)")
    mazes = args.mazes.split(",") if args.mazes else [
        n for n in builtin_names() if not n.endswith(".xml")
    ]  # fmt: skip
    asyncio.run(compare_runs(mazes, [int(s) for s in args.seeds.split(",")]))


if __name__ == "__main__":
    main()
