"""Issue 26, Major 4: a runs directory deleted mid-run is reported like a full disk.

Writes into an unlinked file all succeed, so before this the recording was lost in
silence and ``/api/state`` showed no ``recording_error``.  The waits below poll the
recorder's periodic check with a deadline; they stand in for no result."""

from __future__ import annotations

import asyncio
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fastapi.testclient import TestClient

from pathfinder.maze.files import load_builtin
from pathfinder.recording.config import RecordingConfig
from pathfinder.recording.writer import Recorder
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.web.app import create_app
from pathfinder.web.settings import WebConfig

DEADLINE_S = 10.0
QUICK = RecordingConfig(fsync_interval_s=0.02)


def state(run_id: int) -> dict[str, Any]:
    return {"type": "state", "state": "running", "run_id": run_id, "reason": ""}


def sensors(run_id: int, n: int) -> dict[str, Any]:
    return {"type": "sensors", "run_id": run_id, "t": n * 0.04, "raw": {}, "filtered": {}}


async def until(predicate: Callable[[], bool]) -> None:
    deadline = time.monotonic() + DEADLINE_S
    while not predicate():
        assert time.monotonic() < deadline, "the recorder did not notice in time"
        await asyncio.sleep(0.01)


async def test_a_deleted_runs_dir_stops_the_recording_loudly_and_the_next_run_records(
    tmp_path: Path,
) -> None:
    runs = tmp_path / "runs"
    hub = TelemetryHub()
    watcher = hub.subscribe(10_000)
    rec = Recorder(hub, runs, stamp="S", config=QUICK)
    rec.start()
    hub.publish(state(1))
    await rec.flushed()
    assert rec.current_id == "S-run1"
    shutil.rmtree(runs)
    n = 0

    def noticed() -> bool:
        nonlocal n
        n += 1
        hub.publish(sensors(1, n))  # the run goes on
        return rec.error is not None

    try:
        await until(noticed)
    except AssertionError:
        await rec.aclose()
        raise
    assert rec.error is not None
    assert "S-run1" in rec.error and "deleted" in rec.error and "not recorded" in rec.error
    assert rec.active_id is None
    logs = [m for m in iter(watcher.get_nowait, None) if m.get("type") == "log"]
    assert [m["level"] for m in logs] == ["error"]
    hub.publish(state(2))
    hub.publish(sensors(2, 1))
    await rec.flushed()
    assert rec.error is None and rec.current_id == "S-run2"
    assert (runs / "S-run2.jsonl.gz").is_file()  # the directory is made again
    await rec.aclose()


async def test_a_recording_file_replaced_under_the_writer_is_noticed(tmp_path: Path) -> None:
    hub = TelemetryHub()
    rec = Recorder(hub, tmp_path, stamp="S", config=QUICK)
    rec.start()
    hub.publish(state(1))
    await rec.flushed()
    path = tmp_path / "S-run1.jsonl.gz"
    path.unlink()
    path.write_bytes(b"")  # same name, another file
    n = 0

    def noticed() -> bool:
        nonlocal n
        n += 1
        hub.publish(sensors(1, n))
        return rec.error is not None

    try:
        await until(noticed)
    finally:
        await rec.aclose()


def test_api_state_reports_a_vanished_runs_dir(tmp_path: Path) -> None:
    controller = Controller(SimSource(load_builtin("8x8-open"), seed=3, mode="realtime", speed=5))
    config = WebConfig(recording=QUICK)
    runs = tmp_path / "runs"
    with TestClient(create_app(controller, runs_dir=runs, config=config, stamp="T")) as client:
        assert client.post("/api/run/start").status_code == 200
        deadline = time.monotonic() + DEADLINE_S
        while client.get("/api/state").json()["recording"] is None:
            assert time.monotonic() < deadline
        shutil.rmtree(runs)
        while (error := client.get("/api/state").json()["recording_error"]) is None:
            assert time.monotonic() < deadline, "no recording_error after the runs dir went"
        assert "deleted" in error
        client.post("/api/estop")
