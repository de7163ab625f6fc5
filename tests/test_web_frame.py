"""Choosing the frame of the next simulated run over REST (``PUT /api/sim``, issue 9 §3).

In the arena frame the agent is told its start cell and the map is in the arena's
own cells; in the start frame it is told only the maze's size and everything it
reports is relative to its start, (0, 0).  The maze used here starts in its
south-east corner, so the two frames give different coordinates for every cell.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app

FAST = 10.0  # x real time: a 3 x 2 maze in about 2 s of wall time, with room for a busy machine
# Start (2, 0) in the south-east, target (0, 1) in the north-west: home is five cells away.
EAST_START = "o---o---o---o\n| G |       |\no   o   o   o\n|       | S |\no---o---o---o\n"
SETUP = {"maze": "east-start", "seed": 3, "noise": "default", "speed": FAST}


@pytest.fixture
def served(tmp_path: Path) -> Iterator[tuple[TestClient, Controller]]:
    controller = Controller(
        SimSource(load_builtin("tiny-3x2"), seed=3, mode="realtime", speed=FAST)
    )
    app = create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")
    with TestClient(app) as client:
        response = client.post("/api/mazes", json={"name": "east-start", "text": EAST_START})
        assert response.status_code == 201
        yield client, controller


def put(client: TestClient, **changes: Any) -> Any:
    return client.put("/api/sim", json={**SETUP, **changes})


def blank_map(client: TestClient) -> dict[str, Any]:
    return client.get("/api/map", params={"format": "json"}).json()


def test_the_frame_is_shown_set_and_kept_when_a_body_leaves_it_out(
    served: tuple[TestClient, Controller],
) -> None:
    client, controller = served
    assert client.get("/api/sim").json()["frame"] == "arena"  # serve's default
    assert put(client, frame="start").json()["frame"] == "start"
    assert controller.source.arena.frame == "start"
    # A client that knows nothing of frames (the body of before) does not undo the choice.
    kept = put(client)
    assert kept.status_code == 200 and kept.json()["frame"] == "start"
    assert client.get("/api/sim").json()["frame"] == "start"
    assert put(client, frame=None).json()["frame"] == "start"
    assert put(client, frame="arena").json()["frame"] == "arena"
    assert controller.source.arena.frame == "arena"


def test_a_start_frame_run_reports_its_map_relative_to_the_start(
    served: tuple[TestClient, Controller],
) -> None:
    client, controller = served
    put(client, frame="arena")
    told = blank_map(client)
    assert told["frame"] == "arena" and told["start"] == [2, 0]

    assert put(client, frame="start").status_code == 200
    blank = blank_map(client)
    assert blank["frame"] == "start" and blank["start"] == [0, 0]
    idle = client.get("/api/state").json()
    assert idle["source"]["arena"]["frame"] == "start" and idle["cell"] == [0, 0]

    assert client.post("/api/run/start").status_code == 200
    client.portal.call(controller.wait_finished)  # type: ignore[union-attr]
    done = client.get("/api/state").json()
    assert done["state"] == "finished" and done["error"] is None
    assert done["cell"] == [0, 0] and done["target"] == [-2, 1]  # home, and where G was
    final = blank_map(client)
    assert final["frame"] == "start" and final["extent"] == [3, 2]
    assert final["start"] == [0, 0] and final["targets"] == [[-2, 1]]
    cells = {(c["x"], c["y"]) for c in final["cells"]}
    assert {(0, 0), (-2, 1)} <= cells and all(x <= 0 and y >= 0 for x, y in cells)
    assert "S" in client.get("/api/map", params={"format": "ascii"}).text
    # The recording says which frame its cells are in.
    client.portal.call(client.app.state.ctx.recorder.flushed)  # type: ignore[union-attr]
    header = json.loads(client.get("/api/runs/T0-run1").text.splitlines()[0])["msg"]
    assert header["type"] == "recording"
    assert header["source"]["arena"]["frame"] == "start"
    assert header["source"]["arena"]["start"] == [0, 0]


@pytest.mark.parametrize("frame", ["north", "START", "", 1, True, ["start"], {"frame": "start"}])
def test_a_bad_frame_is_422_naming_it_and_changes_nothing(
    served: tuple[TestClient, Controller], frame: object
) -> None:
    client, controller = served
    before = controller.source
    response = put(client, frame=frame)
    assert response.status_code == 422
    assert ["body", "frame"] in [e["loc"] for e in response.json()["detail"]]
    assert controller.source is before and controller.state is RunState.IDLE
    view = client.get("/api/sim").json()
    assert (view["maze"], view["frame"]) == ("tiny-3x2", "arena")


def test_the_frame_cannot_change_while_a_run_exists(
    served: tuple[TestClient, Controller],
) -> None:
    client, controller = served
    client.post("/api/run/start")
    response = put(client, frame="start")
    assert response.status_code == 409
    assert controller.source.arena.frame == "arena"
    client.post("/api/run/stop")


def test_the_api_schema_documents_the_frame(served: tuple[TestClient, Controller]) -> None:
    client, _ = served
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    setup = schemas["SimSetup"]
    assert "frame" in setup["properties"] and "frame" not in setup.get("required", [])
    assert "start" in json.dumps(setup["properties"]["frame"])
    assert "frame" in schemas["SimView"]["required"]
