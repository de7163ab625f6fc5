"""Several robots at once on one emulated lab, for bench_company.py (prints one JSON line).

    PYTHONPATH=<tree> python benchmarks/company_run_worker.py < task.json

The task (stdin) is ``{"maze": {…the Maze's own fields…}, "seed": N, "poses": [[x, y,
dir], …], "config": TOML text or null}``: the walls themselves, so both checkouts drive
the very same lab whatever their maze readers and generators do, and every robot's
start pose in lab units.  One process per case, so no case sees state another left,
against whichever tree PYTHONPATH names; it uses only names the baseline commits have
too (``run_robots_on_emulator``, ``StartPose``, ``load_run_config``).
"""

from __future__ import annotations

import asyncio
import json
import sys
import tempfile
from pathlib import Path

from ciberrato_run_worker import maze_from

import pathfinder
from pathfinder.ciberrato.emulator import StartPose
from pathfinder.runtime.config_file import load_run_config
from pathfinder.runtime.run_config import RunConfig
from pathfinder.testing import ciberrato_runs
from pathfinder.testing.ciberrato_runs import run_robots_on_emulator


def main() -> None:
    task = json.loads(sys.stdin.read())
    maze = maze_from(task["maze"])
    poses = [StartPose(x, y, d) for x, y, d in task["poses"]]
    settings = RunConfig()
    if task.get("config"):
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "config.toml"
            path.write_text(task["config"], encoding="utf-8")
            settings = load_run_config(path)
    runs = asyncio.run(run_robots_on_emulator(maze, task["seed"], poses, settings=settings))
    print(
        json.dumps(
            {
                "robots": [
                    {
                        "robot_id": r.robot_id,
                        "outcome": r.summary["outcome"],
                        "sim_time_s": r.summary.get("sim_time_s"),
                        "time_limit_s": r.summary.get("time_limit_s"),
                        "found_target": r.summary.get("found_target"),
                        "score": r.score,
                        "collisions": r.collisions,
                        "phantom_walls": r.phantom_walls,
                        "lockstep_timeouts": r.lockstep_timeouts,
                    }
                    for r in runs
                ],
                "imported": {
                    "pathfinder": pathfinder.__file__,
                    "ciberrato_runs": ciberrato_runs.__file__,
                },
            }
        )
    )


if __name__ == "__main__":
    main()
