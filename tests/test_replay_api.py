"""Looking back at runs over REST: the summary a run ends with, the run list, replay at t."""

from __future__ import annotations

import gzip
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app

FAST = 50.0


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    source = SimSource(load_builtin("tiny-3x2"), seed=3, mode="realtime", speed=FAST)
    app = create_app(Controller(source), runs_dir=tmp_path / "runs", stamp="T0")
    with TestClient(app) as c:
        yield c


def finish_run(client: TestClient) -> None:
    controller = client.app.state.ctx.controller  # type: ignore[attr-defined]
    client.post("/api/run/start")
    client.portal.call(controller.wait_finished)  # type: ignore[union-attr]
    client.portal.call(client.app.state.ctx.recorder.flushed)  # type: ignore[attr-defined]


def recorded(client: TestClient, ident: str = "T0-run1") -> list[dict[str, Any]]:
    lines = client.get(f"/api/runs/{ident}").text.splitlines()
    return [json.loads(line)["msg"] for line in lines]


def test_a_finished_run_ends_with_its_summary_recorded(client: TestClient) -> None:
    finish_run(client)
    messages = recorded(client)
    [summary] = [m for m in messages if m["type"] == "summary"]
    assert summary["outcome"] == "home" and summary["returned_home"] is True
    assert summary["shortest_return_cells"] == load_builtin("tiny-3x2").shortest_return_length()
    assert summary["return_cells"] >= summary["shortest_return_cells"]
    assert summary["route"][0] == list(load_builtin("tiny-3x2").start)
    assert summary["phase_times"]["return_s"] > 0 and summary["proof"] is not None
    # it comes before the finished state, so a page that sees "finished" has it
    kinds = [m["type"] for m in messages]
    assert kinds.index("summary") < max(
        i for i, m in enumerate(messages) if m.get("state") == "finished"
    )


@pytest.mark.parametrize(("action", "outcome"), [("run/stop", "stopped"), ("estop", "estopped")])
def test_a_run_ended_by_hand_is_summarised(tmp_path: Path, action: str, outcome: str) -> None:
    source = SimSource(load_builtin("8x8-loops-a"), seed=3, mode="realtime", speed=2.0)
    controller = Controller(source)
    app = create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")
    with TestClient(app) as c:
        c.post("/api/run/start")
        sub = controller.hub.subscribe(1000, types={"summary"})
        c.post(f"/api/{action}")
        message = sub.get_nowait()
        assert message is not None and message["outcome"] == outcome
        assert message["returned_home"] is False
        assert sub.get_nowait() is None  # one summary per end
        c.post(f"/api/{action}")  # a second press ends nothing more
        assert sub.get_nowait() is None


def test_the_run_list_reads_its_facts_from_the_recording(client: TestClient) -> None:
    finish_run(client)
    [run] = client.get("/api/runs").json()
    [summary] = [m for m in recorded(client) if m["type"] == "summary"]
    assert run["maze"] == "tiny-3x2" and run["seed"] == 3 and run["noise"] == "default"
    assert run["source"] == "simulator" and run["profile"] == "mr32"
    assert run["outcome"] == summary["outcome"] and run["robot_time_s"] == summary["sim_time_s"]
    assert run["shortest_return_cells"] == load_builtin("tiny-3x2").shortest_return_length()
    assert run["return_cells"] >= run["shortest_return_cells"]
    assert run["collisions"] == summary["collisions"] and isinstance(run["started_ns"], int)
    assert run["phase_times"] == summary["phase_times"] and run["proof"] == summary["proof"]


def test_an_old_recording_lists_with_unknowns_null(client: TestClient, tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    runs.mkdir(exist_ok=True)
    old = [
        {"wall_ns": 5, "msg": {"type": "recording", "format": 1, "run_id": 1}},
        {"wall_ns": 6, "msg": {"type": "state", "state": "running", "run_id": 1, "reason": ""}},
        {
            "wall_ns": 7,
            "msg": {"type": "state", "state": "finished", "run_id": 1, "reason": "home"},
        },
    ]
    (runs / "OLD-run1.jsonl").write_text("".join(json.dumps(r) + "\n" for r in old))
    [run] = client.get("/api/runs").json()
    assert run["id"] == "OLD-run1" and run["outcome"] == "home"
    assert run["maze"] is None and run["robot_time_s"] is None and run["profile"] is None


def test_state_at_a_robot_time_is_the_run_as_it_was(client: TestClient) -> None:
    finish_run(client)
    timeline = client.get("/api/runs/T0-run1/timeline").json()
    start, end = timeline["span"]
    assert end > start + 1 and len(timeline["decisions"]) > 2
    assert timeline["summary"]["outcome"] == "home"
    early = client.get("/api/runs/T0-run1/state", params={"t": start + 0.5}).json()
    late = client.get("/api/runs/T0-run1/state", params={"t": end}).json()
    live = client.get("/api/state").json()
    assert set(live) - {"recording", "recording_error", "stream_clients"} <= set(early)
    assert early["t"] == pytest.approx(start + 0.5)
    assert early["phase"] == "searching" and late["replay"]["summary"]["outcome"] == "home"
    visited_early = len(early["replay"]["map"]["visited"])
    visited_late = len(late["replay"]["map"]["visited"])
    assert visited_early < visited_late  # the map as known then, not as known at the end
    assert len(early["replay"]["trail"]) < len(late["replay"]["trail"])
    assert early["replay"]["sensors"]["t"] <= start + 0.5
    traces = client.get("/api/runs/T0-run1/traces", params={"t0": start, "t1": start + 2}).json()
    assert traces["sensors"] and all(start <= m["t"] <= start + 2 for m in traces["sensors"])
    assert client.get("/api/runs/T0-run1/state", params={"t": "nan"}).status_code == 422
    assert client.get("/api/runs/nope/state").status_code == 404
    bad = client.get("/api/runs/T0-run1/traces", params={"t0": 5, "t1": 1})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "t1"]


def test_a_growing_recording_is_read_as_it_grows(tmp_path: Path) -> None:
    from pathfinder.recording.index import RunIndex

    path = tmp_path / "G-run1.jsonl.gz"
    lines = [
        {"wall_ns": 1, "msg": {"type": "recording", "format": 2, "run_id": 1}},
        *(
            {
                "wall_ns": 2 + i,
                "msg": {
                    "type": "arbiter",
                    "run_id": 1,
                    "t": i * 0.1,
                    "phase": "s",
                    "active": "a" if i < 5 else "b",
                    "pose": {"x": i, "y": 0},
                },
            }
            for i in range(10)
        ),
    ]
    data = "".join(json.dumps(r) + "\n" for r in lines).encode()
    blob = gzip.compress(data)
    path.write_bytes(blob[: len(blob) // 2])  # written half-way
    index = RunIndex(path)
    seen = len(index.streams["arbiter"].times)
    path.write_bytes(blob)
    index.refresh()
    assert len(index.streams["arbiter"].times) == 10 > seen
    assert index.decisions == [0.0, 0.5]
    assert index.step(0.2, +1) == 0.5 and index.step(0.5, -1) == 0.0


def test_a_late_joiner_gets_the_summary_of_the_finished_run(client: TestClient) -> None:
    finish_run(client)
    with client.websocket_connect("/api/stream") as ws:
        first = json.loads(ws.receive_text())
    kinds = [m["type"] for m in first]
    assert kinds[0] == "hello" and "summary" in kinds
    summary = first[kinds.index("summary")]
    assert first[0]["snapshot"]["state"] == "finished"
    assert summary["run_id"] == first[0]["snapshot"]["run_id"]
    assert summary["outcome"] == "home"


def test_the_map_is_not_sent_again_while_unchanged(client: TestClient) -> None:
    finish_run(client)
    end = client.get("/api/runs/T0-run1/state").json()
    version = end["replay"]["map"]["version"]
    again = client.get("/api/runs/T0-run1/state", params={"map_version": version}).json()
    assert again["replay"]["map"] is None and again["replay"]["map_unchanged"] is True
    other = client.get("/api/runs/T0-run1/state", params={"map_version": version - 1}).json()
    assert other["replay"]["map"]["version"] == version


def test_a_damaged_recording_is_a_422_naming_the_line(client: TestClient, tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    runs.mkdir(exist_ok=True)
    good = {"wall_ns": 5, "msg": {"type": "recording", "format": 2, "run_id": 1}}
    (runs / "BAD-run1.jsonl").write_text(
        json.dumps(good) + "\n{not json\n" + json.dumps(good) + "\n"
    )
    answer = client.get("/api/runs/BAD-run1/state")
    assert answer.status_code == 422 and "line 2" in answer.json()["detail"]
    [listed] = client.get("/api/runs").json()  # the list still shows it, with what it could read
    assert listed["id"] == "BAD-run1"


def test_the_active_run_replays_up_to_now(tmp_path: Path) -> None:
    source = SimSource(load_builtin("8x8-loops-a"), seed=3, mode="realtime", speed=5.0)
    controller = Controller(source)
    app = create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")
    with TestClient(app) as c:
        recorder = c.app.state.ctx.recorder  # type: ignore[attr-defined]

        async def cycles(n: int) -> None:  # let the run go on for n recorded decisions
            sub = controller.hub.subscribe(10_000, types={"arbiter"})
            for _ in range(n):
                await sub.get()
            sub.close()
            await recorder.flushed()

        c.post("/api/run/start")
        c.portal.call(cycles, 30)
        first = c.get("/api/runs/T0-run1/state").json()
        [listed_first] = c.get("/api/runs").json()
        c.portal.call(cycles, 30)
        later = c.get("/api/runs/T0-run1/state").json()
        [listed_later] = c.get("/api/runs").json()
        c.post("/api/run/stop")
        c.portal.call(recorder.flushed)
        [stopped] = c.get("/api/runs").json()
    # the run list follows the growing file too: no outcome yet, the robot time so far
    assert listed_first["active"] and listed_first["outcome"] is None
    assert listed_later["robot_time_s"] > listed_first["robot_time_s"] > 0
    assert stopped["outcome"] == "stopped" and stopped["maze"] == "8x8-loops-a"
    assert first["state"] == "running" and first["replay"]["summary"] is None
    assert later["replay"]["span"][1] > first["replay"]["span"][1]
    assert later["t"] > first["t"] and len(later["replay"]["trail"]) > len(first["replay"]["trail"])


def test_a_lost_map_delta_replays_from_the_last_whole_map(tmp_path: Path) -> None:
    from pathfinder.recording.index import RunIndex

    def cell(x: int, state: str) -> dict[str, Any]:
        return {
            "x": x,
            "y": 0,
            "state": state,
            "N": "occupied",
            "E": "free",
            "S": "occupied",
            "W": "free",
        }

    grid = {
        "frame": "arena",
        "origin": [0, 0],
        "width": 2,
        "height": 1,
        "start": [0, 0],
        "targets": [],
    }

    def map_msg(t: float, version: int, cells: list[dict[str, Any]], base: int | None = None):  # type: ignore[no-untyped-def]
        msg = {
            "type": "map",
            "run_id": 1,
            "t": t,
            "version": version,
            "full": base is None,
            "map": {**grid, "cells": cells},
            "path": [],
            "visited": [],
            "phase": "searching",
        }
        if base is not None:
            msg["base"] = base
        return msg

    messages = [
        {"type": "recording", "format": 2, "run_id": 1},
        map_msg(0.0, 1, [cell(0, "undefined"), cell(1, "undefined")]),
        map_msg(1.0, 2, [cell(0, "free")], base=1),
        map_msg(2.0, 4, [cell(1, "free")], base=3),  # version 3 never made it to the file
        map_msg(3.0, 5, [cell(0, "free"), cell(1, "occupied")]),
    ]
    path = tmp_path / "L-run1.jsonl"
    path.write_text(
        "".join(json.dumps({"wall_ns": i, "msg": m}) + "\n" for i, m in enumerate(messages))
    )
    index = RunIndex(path)
    assert [c["state"] for c in index.map_at(1.5)["map"]["cells"]] == ["free", "undefined"]
    assert index.map_at(2.5)["version"] == 2  # the delta that does not apply is not guessed at
    assert [c["state"] for c in index.map_at(3.0)["map"]["cells"]] == ["free", "occupied"]


def test_an_estop_pressed_while_idle_records_no_run_of_its_own(client: TestClient) -> None:
    assert client.post("/api/estop").status_code == 200
    assert client.post("/api/run/reset").status_code == 200
    finish_run(client)
    runs = client.get("/api/runs").json()
    assert [run["outcome"] for run in runs] == ["home"]


def test_the_recorded_map_at_t_is_drawn_as_the_ascii_map(client: TestClient) -> None:
    finish_run(client)
    live = client.get("/api/map?format=ascii").text  # the run has ended: its last map
    end = client.get("/api/runs/T0-run1/map")
    assert end.status_code == 200 and end.headers["content-type"].startswith("text/plain")
    assert end.text.replace("R", "O") == live.replace("R", "O") and "F" in end.text
    assert client.get("/api/runs/T0-run1/map?t=0").text.count("O") < end.text.count("O")
    assert client.get("/api/runs/nope/map").status_code == 404
    assert client.get("/api/runs/T0-run1/map?t=nan").status_code == 422
