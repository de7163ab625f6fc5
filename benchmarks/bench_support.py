"""What the benchmarks share: the machine line, the 14×7 labs, and before/after checkouts.

Benchmarks run as scripts (``python benchmarks/bench_x.py``), so this folder is
on ``sys.path`` and they import it by its plain name.

A before/after benchmark measures two checkouts in one run: a baseline commit
(a detached git worktree in the temp folder, made once and reused) and the
tree under test.  Each checkout's code runs in its own subprocess with
``PYTHONPATH=<checkout>``, so the baseline really runs the baseline's code; the
helpers below make the worktrees, the environments and the side-by-side
figures, so each benchmark keeps only what it measures.
"""

from __future__ import annotations

import os
import platform
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze

NO_VALUE = "—"
Run = dict[str, Any]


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


def maze_doc(maze: Maze) -> dict[str, Any]:
    """The maze's own fields: what the worker rebuilds it from, in either checkout."""
    return {
        "width": maze.width,
        "height": maze.height,
        "horizontal": [list(r) for r in maze.horizontal],
        "vertical": [list(r) for r in maze.vertical],
        "start": list(maze.start),
        "heading": maze.heading.name,
        "targets": [list(t) for t in maze.targets],
        "name": maze.name,
    }


# -- checkouts -----------------------------------------------------------------


def git(repo: Path, *args: str) -> str:
    done = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"git {' '.join(args)} in {repo}: {done.stderr.strip()}")
    return done.stdout.strip()


@dataclass
class Checkout:
    role: str  # "baseline" | "candidate"
    path: Path
    sha: str
    dirty: bool
    source: str = "measured"  # or "loaded from cache"
    runs: list[Run] = field(default_factory=list)
    wall_s: float = 0.0

    def describe(self) -> str:
        state = " + uncommitted changes" if self.dirty else ""
        return f"{self.role:9} {self.sha[:10]}{state}  {self.path}  ({self.source})"


def baseline_checkout(repo: Path, ref: str) -> Checkout:
    """A detached worktree of ``ref``, reused when one is already at that commit."""
    sha = git(repo, "rev-parse", "--verify", f"{ref}^{{commit}}")
    path = Path(tempfile.gettempdir()) / f"pf-baseline-{sha[:10]}"
    if path.exists():
        if git(path, "rev-parse", "HEAD") != sha:
            raise SystemExit(f"{path} exists but is not at {sha}; remove it or pick another ref")
    else:
        git(repo, "worktree", "add", "--detach", str(path), sha)
    return Checkout("baseline", path, sha, dirty=bool(git(path, "status", "--porcelain")))


def candidate_checkout(path: Path) -> Checkout:
    path = path.resolve()
    dirty = bool(git(path, "status", "--porcelain"))
    return Checkout("candidate", path, git(path, "rev-parse", "HEAD"), dirty)


def checkout_env(checkout: Checkout, *extra: Path) -> dict[str, str]:
    """Processes also start in the checkout: ``-m`` and ``-c`` put it ahead of PYTHONPATH."""
    paths = [str(checkout.path), *map(str, extra)]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}


def check_imports_from(checkout: Checkout) -> None:
    """An editable install elsewhere must not shadow the checkout under test."""
    out = subprocess.run(
        [sys.executable, "-c", "import pathfinder; print(pathfinder.__file__)"],
        env=checkout_env(checkout),
        cwd=checkout.path,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not Path(out).resolve().is_relative_to(checkout.path):
        raise SystemExit(f"{checkout.role}: PYTHONPATH={checkout.path} still imports {out}")


def cache_file(sha: str, prefix: str = "") -> Path:
    """Where a benchmark keeps a baseline commit's results (``prefix`` keeps benchmarks apart)."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "pathfinder-bench" / f"{prefix}{sha}.json"


# -- what a run summary says ------------------------------------------------------


def cells_moved(r: Run) -> int:
    return r["explore_cells"] + r["prove_cells"] + r["return_cells"]


def is_shortest(r: Run) -> bool:
    return r["outcome"] == "home" and r["return_cells"] == r.get("shortest_return_cells")


def phase_time(r: Run, phase: str) -> float | None:
    """Robot seconds spent in one phase, from whichever fields the checkout reports."""
    times = r.get("phase_times_s") or r.get("phase_times") or {}
    aliases = {"searching": "to_target_s", "proving": "proving_s", "returning": "return_s"}
    if phase in times:
        return times[phase]
    if aliases.get(phase) in times:
        return times[aliases[phase]]
    if f"{phase}_s" in r:
        return r[f"{phase}_s"]
    if phase == "searching":
        return r.get("found_target_s")
    return None


def per_cell(r: Run) -> float | None:
    return r["sim_time_s"] / cells_moved(r) if cells_moved(r) else None


# -- side-by-side figures -------------------------------------------------------------

Aggregate = Callable[[list[Run]], float | None]


def over(stat: Callable[[list[float]], float], value: Callable[[Run], float | None]) -> Aggregate:
    """``stat`` of ``value`` over the runs that report it; None (printed as —) if none does."""

    def aggregate(rows: list[Run]) -> float | None:
        values = [float(v) for v in map(value, rows) if v is not None]
        return stat(values) if values else None

    return aggregate


@dataclass(frozen=True)
class Metric:
    label: str
    aggregate: Aggregate
    pattern: str
    ratio: bool = False  # whether candidate / baseline means something


median, mean, total = statistics.median, statistics.fmean, sum


def fmt(value: float | None, pattern: str) -> str:
    return NO_VALUE if value is None else pattern.format(value)


def metric_block(
    title: str, columns: list[tuple[str, list[Run]]], metrics: list[Metric], label_width: int = 28
) -> list[str]:
    """One figure per line and one column per checkout, with candidate / baseline where it fits."""
    both = len(columns) == 2
    head = (
        f"{'':{label_width}}"
        + "".join(f"{name:>14}" for name, _ in columns)
        + (f"{'ratio':>8}" if both else "")
    )
    lines = [f"## {title}", head]
    for m in metrics:
        values = [m.aggregate(rows) if rows else None for _, rows in columns]
        line = f"{m.label:{label_width}}" + "".join(f"{fmt(v, m.pattern):>14}" for v in values)
        if both:
            b, c = values
            line += f"{c / b:>7.2f}x" if m.ratio and b and c is not None else f"{'':>8}"
        lines.append(line)
    return lines
