"""Issue 11, Major 4: a recording that cannot be written says so everywhere, drops (never
queues) the rest of its run, and the next run records again; two servers never share a file."""

from __future__ import annotations

import errno
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.cli import main
from pathfinder.maze.files import load_builtin
from pathfinder.recording.reader import read_recording
from pathfinder.recording.writer import Recorder
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.web.app import create_app


def state(run_id: int, name: str = "running") -> dict[str, Any]:
    return {"type": "state", "state": name, "run_id": run_id, "reason": ""}


def sensors(run_id: int, n: int) -> dict[str, Any]:
    return {"type": "sensors", "run_id": run_id, "t": n * 0.04, "raw": {}, "filtered": {}}


class FullDisk:
    """A file whose writes fail the way a full disk's do."""

    def __init__(self, real: Any) -> None:
        self.real = real

    def write(self, _data: bytes) -> int:
        raise OSError(errno.ENOSPC, "No space left on device")

    def flush(self) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    def fileno(self) -> int:
        return int(self.real.fileno())

    def close(self) -> None:
        self.real.close()


async def test_a_write_error_is_loud_releases_the_queue_and_the_next_run_records(
    tmp_path: Path,
) -> None:
    hub = TelemetryHub()
    watcher = hub.subscribe(10_000)
    rec = Recorder(hub, tmp_path, stamp="S")
    rec.start()
    hub.publish(state(1))
    await rec.flushed()
    assert rec.current_id == "S-run1"
    rec._file = FullDisk(rec._file)  # type: ignore[assignment]  # the disk fills up
    for n in range(5_000):
        hub.publish(sensors(1, n))
    await rec.flushed()
    assert rec.error is not None and "No space left on device" in rec.error
    assert rec.current_id is None and rec.active_id is None
    assert rec._sub.pending() == 0  # read and dropped, not held in memory
    logs = []
    while (m := watcher.get_nowait()) is not None:
        if m.get("type") == "log":
            logs.append(m)
    assert [m["level"] for m in logs] == ["error"] and "recording stopped" in logs[0]["message"]
    hub.publish(state(2))  # the next run: the disk has room again
    hub.publish(sensors(2, 1))
    await rec.flushed()
    assert rec.error is None and rec.current_id == "S-run2"
    await rec.aclose()
    assert [r.msg["type"] for r in read_recording(tmp_path / "S-run2.jsonl.gz").records] == [
        "recording",
        "state",
        "sensors",
    ]


async def test_two_servers_of_the_same_second_write_separate_files(tmp_path: Path) -> None:
    hubs = [TelemetryHub(), TelemetryHub()]
    recorders = [Recorder(hub, tmp_path, stamp="S") for hub in hubs]
    for rec in recorders:
        rec.start()
    for n, hub in enumerate(hubs):
        hub.publish(state(1))
        hub.publish(sensors(1, n))
    for rec in recorders:
        await rec.flushed()
    assert sorted(r.current_id or "" for r in recorders) == ["S-2-run1", "S-run1"]
    for rec in recorders:
        await rec.aclose()
    for name in ("S-run1", "S-2-run1"):
        records = read_recording(tmp_path / f"{name}.jsonl.gz").records
        assert [r.msg["type"] for r in records] == ["recording", "state", "sensors"]


def test_an_unwritable_runs_dir_shows_in_the_state_and_runs_go_on(tmp_path: Path) -> None:
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("")
    controller = Controller(SimSource(load_builtin("tiny-3x2"), seed=3, mode="realtime", speed=50))
    with TestClient(create_app(controller, runs_dir=blocker, stamp="T0")) as client:
        shown = client.get("/api/state").json()["recording_error"]
        assert shown.startswith("recording is off") and str(blocker) in shown
        assert client.post("/api/run/start").status_code == 200
        client.portal.call(controller.wait_finished)  # type: ignore[union-attr]
        assert client.get("/api/state").json()["state"] == "finished"
        assert client.get("/api/state").json()["recording_error"]


def test_serve_refuses_an_unwritable_runs_dir(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("")
    assert main(["serve", "--runs-dir", str(blocker / "runs")]) == 2
    err = capsys.readouterr().err
    assert "--runs-dir: cannot record runs in" in err and "choose a writable directory" in err
