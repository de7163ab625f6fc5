"""One whole CiberRato run on the emulator, for bench_ciberrato_runs.py (prints one JSON line).

    PYTHONPATH=<tree> python benchmarks/ciberrato_run_worker.py < task.json

The task (stdin) is ``{"maze": {width, height, horizontal, vertical, start,
heading, targets, name}, "seed": N, "frame": "start" | "arena"}``: the maze's
own fields, so both checkouts run the very same walls whatever their maze
readers and generators do.  It runs in its own process against whichever tree
PYTHONPATH names (one process per run, so no run sees state a previous run
left behind and the figures cannot depend on how runs are spread over
workers), and uses only names the baseline commits have too:
``run_on_emulator`` and the ``Maze`` dataclass.  The harness is
``pathfinder/testing/ciberrato_runs.py``; commits before it moved there kept it
in ``tests/``, which the bench puts on their PYTHONPATH.
"""

from __future__ import annotations

import asyncio
import json
import math
import sys
from typing import Any

import pathfinder

try:
    from pathfinder.testing import ciberrato_runs
except ImportError:  # a baseline from before the harness moved into the package
    import ciberrato_runs  # type: ignore[no-redef]
from pathfinder.maze.model import Maze
from pathfinder.types import Heading


def maze_from(doc: dict[str, Any]) -> Maze:
    return Maze(
        doc["width"],
        doc["height"],
        tuple(tuple(row) for row in doc["horizontal"]),
        tuple(tuple(row) for row in doc["vertical"]),
        start=(doc["start"][0], doc["start"][1]),
        heading=Heading[doc["heading"]],
        targets=tuple((t[0], t[1]) for t in doc["targets"]),
        name=doc["name"],
    )


def main() -> None:
    task = json.loads(sys.stdin.read())
    maze = maze_from(task["maze"])
    run = asyncio.run(ciberrato_runs.run_on_emulator(maze, task["seed"], frame=task["frame"]))
    truth = run.connection.truth  # the viewer's true pose at the end (lab units)
    end = None
    if truth is not None:  # the start point is the start cell's centre: 2 units a cell
        sx, sy = (2 * maze.start[0] + 1, 2 * maze.start[1] + 1)
        end = math.hypot(truth.x - sx, truth.y - sy) * 0.225
    print(
        json.dumps(
            {
                "summary": run.summary,
                "dead_reckoning_error_m": run.dead_reckoning_error_m,
                "end_from_start_m": end,
                "latencies_ns": run.connection.latencies_ns,
                "imported": {
                    "pathfinder": pathfinder.__file__,
                    "ciberrato_runs": ciberrato_runs.__file__,
                },
            }
        )
    )


if __name__ == "__main__":
    main()
