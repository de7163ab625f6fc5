"""Record perceptions of headless runs, or replay them through a fresh Agent (one JSON line).

    PYTHONPATH=<tree> python benchmarks/agent_step_probe.py record FILE MAZE...
    PYTHONPATH=<tree> python benchmarks/agent_step_probe.py replay FILE ROUNDS

The agent is a pure function of its perceptions, so replaying the same ones
through two trees times nothing but ``Agent.step`` and shows whether the two
decide the same: ``digest`` hashes every decision (wheel targets, pose
offsets, map change, log lines, arbiter snapshot) with the pose and map
version after it.  It uses only names that older trees have too.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import pickle
import sys
import time
from typing import Any

from pathfinder.agent import step as agent_step
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource


def record(path: str, mazes: list[str]) -> dict[str, Any]:
    """Run each maze (seed 1) and keep each agent's (config, arena) and every perception."""
    items: list[Any] = []
    init, step = agent_step.Agent.__init__, agent_step.Agent.step

    def recording_init(self: Any, config: Any, arena: Any) -> None:
        items.append((config, arena))
        init(self, config, arena)

    def recording_step(self: Any, p: Any) -> Any:
        items.append(p)
        return step(self, p)

    agent_step.Agent.__init__ = recording_init  # type: ignore[method-assign]
    agent_step.Agent.step = recording_step  # type: ignore[method-assign]
    for maze in mazes:
        asyncio.run(headless_run(SimSource(load_builtin(maze), seed=1), RunConfig()))
    with open(path, "wb") as f:
        pickle.dump(items, f)
    return {"steps": sum(not isinstance(i, tuple) for i in items)}


def replay(path: str, rounds: int) -> dict[str, Any]:
    """Best-of-``rounds`` µs per step over the recording, and the digest of its decisions."""
    with open(path, "rb") as f:
        items = pickle.load(f)
    clock = time.perf_counter
    best, digest, steps = float("inf"), "", 0
    for _ in range(rounds):
        h = hashlib.sha256()
        agent: Any = None
        spent, steps = 0.0, 0
        for item in items:
            if isinstance(item, tuple):
                agent = agent_step.Agent(*item)
                continue
            started = clock()
            d = agent.step(item)
            spent += clock() - started
            steps += 1
            seen = (d.targets, d.offsets, d.map_changed, d.logs, d.snapshot.to_json())
            h.update(repr((*seen, agent.ctx.pose, agent.map.version)).encode())
        best, digest = min(best, spent), h.hexdigest()
    return {"steps": steps, "us_per_step": best / steps * 1e6, "digest": digest}


def main() -> None:
    what, path = sys.argv[1:3]
    if what == "record":
        print(json.dumps(record(path, sys.argv[3:])))
    else:
        print(json.dumps(replay(path, int(sys.argv[3]))))


if __name__ == "__main__":
    main()
