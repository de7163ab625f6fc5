"""What the benchmarks share: the machine line every report starts with, and the 14×7 labs.

Benchmarks run as scripts (``python benchmarks/bench_x.py``), so this folder is
on ``sys.path`` and they import it by its plain name.
"""

from __future__ import annotations

import os
import platform

from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze


def machine() -> str:
    """CPU model, logical CPUs, Python and OS: figures are only comparable on one machine."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            cpu = next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (
        f"{cpu}, {os.cpu_count()} cpus, Python {platform.python_version()}, "
        f"{platform.system()} {platform.release()}"
    )


def lab_14x7(seed: int, loop_fractions: tuple[float, ...]) -> Maze:
    """A lab of the CiberRato PathFinder size: start on the left, target on the right.

    The loop fraction cycles through ``loop_fractions`` with the seed, so a set
    mixes labs where proving matters more and less.
    """
    return generate_maze(
        14,
        7,
        seed=seed,
        loop_fraction=loop_fractions[(seed - 1) % len(loop_fractions)],
        start=(2, 3),
        target=(12, 3),
        name=f"lab-14x7-seed{seed}",
    )
