"""A simulated run does not depend on how fast it is played: served at any speed = headless.

The dashboard plays the simulator on the wall clock at ``--speed``; the world
still steps only when the control cycle it feeds has been answered, so the
served run is the headless ``pathfinder run`` of the same maze, seed and config,
field by field, and a machine that cannot keep the speed only shows it slower.
"""

from __future__ import annotations

import asyncio
import time
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.clock import MonotonicClock
from pathfinder.maze.files import load_builtin
from pathfinder.results import Outcome
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.runtime.views import run_summary
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.web.app import create_app
from pathfinder.web.schemas import SPEED_MAX
from pathfinder.web.stream import SUBPROTOCOL

MAZE, SEED = "8x8-loops-a", 1
SAME = ("outcome", "cycles", "explore_cells", "prove_cells", "return_cells", "collisions",
        "return_path", "sim_time_s", "phase_times", "recoveries", "map")  # fmt: skip


def headless() -> dict[str, Any]:
    return asyncio.run(headless_run(SimSource(load_builtin(MAZE), seed=SEED), RunConfig()))


def same_fields(summary: dict[str, Any]) -> dict[str, Any]:
    return {key: summary[key] for key in SAME}


@pytest.fixture(scope="module")
def expected() -> dict[str, Any]:
    summary = headless()
    assert summary["outcome"] == "home" and summary["cycles"] > 1000
    return same_fields(summary)


@pytest.mark.slow
def test_a_served_run_at_the_top_speed_is_the_headless_run(
    tmp_path: Path, expected: dict[str, Any]
) -> None:
    source = SimSource(load_builtin(MAZE), seed=SEED, mode="realtime", speed=SPEED_MAX)
    controller = Controller(source, RunConfig())
    app = create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")
    with (
        TestClient(app) as client,
        client.websocket_connect("/api/stream", subprotocols=[SUBPROTOCOL]) as ws,
    ):
        ws.receive_text()  # a viewer is watching: the run publishes its telemetry
        assert client.post("/api/run/start").status_code == 200
        client.portal.call(controller.wait_finished)  # type: ignore[union-attr]
        state = client.get("/api/state").json()
        assert state["state"] == "finished", state
        session = controller.session
        assert session is not None
        served = run_summary(session, Outcome(state["phase"]))
        assert state["counters"]["stale_cycles"] == 0
    assert same_fields(served) == expected


class SlowMachineClock(MonotonicClock):
    """Wall time on a machine far too slow for the speed: each look at the clock costs 5 ms."""

    def __init__(self) -> None:
        self.lag = 0.0

    def now(self) -> float:
        self.lag += 0.005
        return time.monotonic() + self.lag


def test_a_machine_too_slow_for_the_speed_shows_it_slower_and_runs_the_same(
    expected: dict[str, Any],
) -> None:
    async def serve() -> tuple[dict[str, Any], dict[str, Any]]:
        source = SimSource(load_builtin(MAZE), seed=SEED, mode="realtime", speed=SPEED_MAX)
        hub = TelemetryHub()
        controller = Controller(source, RunConfig(), clock=SlowMachineClock(), hub=hub)
        with hub.subscribe(maxsize=100_000):  # a viewer
            await controller.start()
            await controller.wait_finished()
        assert controller.state is RunState.FINISHED
        session = controller.session
        assert session is not None and session.connection is not None
        summary = run_summary(session, session.outcome or Outcome.ERROR)
        return summary, session.connection.status().to_json()

    summary, link = asyncio.run(serve())
    assert same_fields(summary) == expected
    speed = link["speed"]
    assert speed["asked"] == SPEED_MAX
    assert speed["reached"] is not None and speed["reached"] < SPEED_MAX / 2
    assert speed["kept"] is False
    assert "cannot keep up" in link["detail"]
