"""The REST API against the real Controller and a real-time simulator.

Every refused request must leave the robot untouched: the spy source counts
the connections it hands out, so "nothing reached the robot" is checked as
"no connection was ever opened and the controller did not move".
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.clock import Clock
from pathfinder.connection import RobotConnection
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app

MAZES = Path(__file__).resolve().parent.parent / "pathfinder" / "mazes"
FAST = 50.0  # x real time: a 3 x 2 maze takes well under a second of wall time


@dataclass
class SpySource(SimSource):
    connections: list[RobotConnection] = field(default_factory=list, compare=False)

    def connect(self, clock: Clock) -> RobotConnection:
        connection = super().connect(clock)
        self.connections.append(connection)
        return connection


def spy(name: str = "tiny-3x2", speed: float = FAST) -> SpySource:
    return SpySource(load_builtin(name), seed=3, mode="realtime", speed=speed)


@pytest.fixture
def setup(tmp_path: Path) -> Iterator[tuple[TestClient, Controller]]:
    controller = Controller(spy())
    app = create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")
    with TestClient(app) as client:
        yield client, controller


def wait_finished(client: TestClient, controller: Controller) -> None:
    client.portal.call(controller.wait_finished)  # type: ignore[union-attr]


def post(client: TestClient, path: str) -> Any:
    return client.post(path)


# -- state machine -------------------------------------------------------------


def test_state_and_a_full_run(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    idle = client.get("/api/state").json()
    assert idle["state"] == "idle" and idle["run_id"] == 1 and idle["source"]["maze"] == "tiny-3x2"
    assert post(client, "/api/run/start").json() == {"state": "running", "run_id": 1}
    running = client.get("/api/state").json()
    assert running["state"] == "running"
    assert running["phase"] in ("searching", "proving", "returning")
    assert running["recording"] == "T0-run1"
    wait_finished(client, controller)
    done = client.get("/api/state").json()
    assert done["state"] == "finished" and done["counters"]["cycles"] > 0
    assert post(client, "/api/run/reset").json() == {"state": "idle", "run_id": 2}


@pytest.mark.parametrize(
    ("steps", "action", "message"),
    [
        ([], "/api/run/stop", "cannot stop while idle"),
        (["/api/run/start"], "/api/run/start", "cannot start while running: stop the run first"),
        (["/api/run/start"], "/api/run/reset", "cannot reset while running: stop the run first"),
        (["/api/run/start", "/api/run/stop"], "/api/run/stop", "cannot stop while stopped"),
        (["/api/estop"], "/api/run/start", "cannot start while estopped: the emergency stop"),
        (["/api/run/start", "/api/estop"], "/api/run/stop", "cannot stop while estopped"),
    ],
)
def test_illegal_transitions_are_409_with_the_reason(
    setup: tuple[TestClient, Controller], steps: list[str], action: str, message: str
) -> None:
    client, controller = setup
    for step in steps:
        assert post(client, step).status_code == 200
    before = controller.state
    response = post(client, action)
    assert response.status_code == 409
    assert response.json()["detail"].startswith(message)
    assert controller.state is before


def test_finished_run_refuses_start_and_stop(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    post(client, "/api/run/start")
    wait_finished(client, controller)
    for action, verb in (("/api/run/start", "start"), ("/api/run/stop", "stop")):
        response = post(client, action)
        assert response.status_code == 409
        assert response.json()["detail"] == (
            f"cannot {verb} while finished: the run has finished; reset to start a new one"
        )


def test_estop_is_always_allowed_and_latches(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    post(client, "/api/run/start")
    assert post(client, "/api/estop").json()["state"] == "estopped"
    assert post(client, "/api/estop").json()["state"] == "estopped"  # idempotent
    assert controller.state is RunState.ESTOPPED
    assert post(client, "/api/run/reset").json() == {"state": "idle", "run_id": 2}


def test_control_requests_take_no_body(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    response = client.post("/api/run/start", json={"speed": 5})
    assert response.status_code == 422 and response.json()["detail"][0]["loc"] == ["body"]
    assert controller.state is RunState.IDLE and controller.source.connections == []


# -- the map -------------------------------------------------------------------


def test_map_in_three_formats(setup: tuple[TestClient, Controller]) -> None:
    client, _ = setup
    blank = client.get("/api/map?format=json").json()
    assert (blank["width"], blank["height"]) == (3, 2) and len(blank["cells"]) == 6
    post(client, "/api/run/start")
    ascii_map = client.get("/api/map", params={"format": "ascii"})
    assert ascii_map.headers["content-type"].startswith("text/plain") and "S" in ascii_map.text
    svg = client.get("/api/map", params={"format": "svg", "truth": "true"})
    assert svg.headers["content-type"] == "image/svg+xml" and 'class="truth"' in svg.text
    assert client.get("/api/map", params={"format": "png"}).json()["detail"][0]["loc"] == [
        "query",
        "format",
    ]


# -- the simulation setup ------------------------------------------------------


def test_sim_setup_round_trip(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    view = client.get("/api/sim").json()
    assert view["maze"] == "tiny-3x2" and view["editable"] is True
    assert {"8x8-loops-a", "tiny-3x2", "lab-8x8.xml"} <= {m["name"] for m in view["mazes"]}
    body = {"maze": "5x5-small", "seed": 9, "noise": "high", "speed": 2.5}
    changed = client.put("/api/sim", json=body).json()
    assert {k: changed[k] for k in body} == body
    source = controller.source
    assert isinstance(source, SpySource) and source.mode == "realtime"
    assert (source.maze.name, source.seed, source.noise.value, source.speed) == (
        "5x5-small",
        9,
        "high",
        2.5,
    )
    truth = client.get("/api/sim/truth").json()
    assert (truth["width"], truth["height"]) == (5, 5)


GOOD = {"maze": "5x5-small", "seed": 9, "noise": "high", "speed": 2.5}


@pytest.mark.parametrize(
    ("patch", "field_name"),
    [
        ({"seed": "9"}, "seed"),
        ({"seed": 9.0}, "seed"),
        ({"seed": True}, "seed"),
        ({"seed": -1}, "seed"),
        ({"seed": 2**32}, "seed"),
        ({"speed": "2"}, "speed"),
        ({"speed": 0}, "speed"),
        ({"speed": 1000}, "speed"),
        ({"noise": "loud"}, "noise"),
        ({"noise": 1}, "noise"),
        ({"maze": 5}, "maze"),
        ({"maze": "no-such-maze"}, "maze"),
        ({"extra": 1}, "extra"),
    ],
)
def test_bad_sim_bodies_are_422_naming_the_field_and_change_nothing(
    setup: tuple[TestClient, Controller], patch: dict[str, Any], field_name: str
) -> None:
    client, controller = setup
    before = controller.source
    response = client.put("/api/sim", json={**GOOD, **patch})
    assert response.status_code == 422
    assert ["body", field_name] in [e["loc"] for e in response.json()["detail"]]
    assert controller.source is before and before.connections == []
    assert controller.state is RunState.IDLE


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_non_finite_speed_is_422(setup: tuple[TestClient, Controller], token: str) -> None:
    client, controller = setup
    before = controller.source
    text = json.dumps(GOOD).replace('"speed": 2.5', f'"speed": {token}')
    response = client.put("/api/sim", content=text, headers={"content-type": "application/json"})
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["body", "speed"]
    assert controller.source is before and before.connections == []


@pytest.mark.parametrize("missing", ["maze", "seed", "noise", "speed"])
def test_missing_sim_field_is_422(setup: tuple[TestClient, Controller], missing: str) -> None:
    client, _ = setup
    body = {k: v for k, v in GOOD.items() if k != missing}
    response = client.put("/api/sim", json=body)
    assert response.status_code == 422 and response.json()["detail"][0]["loc"] == ["body", missing]


def test_not_json_at_all_is_422(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    headers = {"content-type": "application/json"}
    response = client.put("/api/sim", content="{maze:", headers=headers)
    assert response.status_code == 422 and controller.source.connections == []


@pytest.mark.parametrize("steps", [["/api/run/start"], ["/api/run/start", "/api/run/stop"]])
def test_sim_setup_refused_while_a_run_exists(
    setup: tuple[TestClient, Controller], steps: list[str]
) -> None:
    client, controller = setup
    for step in steps:
        post(client, step)
    before = controller.source
    response = client.put("/api/sim", json=GOOD)
    assert response.status_code == 409 and response.json()["detail"].startswith("cannot configure")
    assert controller.source is before
    assert client.get("/api/sim").json()["editable"] is False


# -- maze uploads --------------------------------------------------------------


def test_upload_a_text_maze_and_run_it(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    text = (MAZES / "tiny-3x2.txt").read_text()
    response = client.post("/api/mazes", json={"name": "mine", "text": text})
    assert response.status_code == 201
    assert response.json() == {"name": "mine", "width": 3, "height": 2, "builtin": False}
    client.put("/api/sim", json={**GOOD, "maze": "mine"})
    assert controller.source.maze.name == "mine"
    assert "mine" in {m["name"] for m in client.get("/api/sim").json()["mazes"]}


def test_upload_a_lab_xml_with_its_grid(setup: tuple[TestClient, Controller]) -> None:
    client, _ = setup
    body = {
        "name": "lab",
        "format": "xml",
        "text": (MAZES / "lab-8x8.xml").read_text(),
        "grid": (MAZES / "lab-8x8-grid.xml").read_text(),
    }
    response = client.post("/api/mazes", json=body)
    assert response.status_code == 201 and response.json()["width"] == 8


def test_bad_maze_file_is_422_naming_the_line(setup: tuple[TestClient, Controller]) -> None:
    client, _ = setup
    text = "o---o---o\n| S   G |\no---o-x-o\n"
    response = client.post("/api/mazes", json={"name": "broken", "text": text})
    assert response.status_code == 422
    error = response.json()["detail"][0]
    assert error["loc"] == ["body", "text"] and "line 3" in error["msg"]
    assert "broken" not in {m["name"] for m in client.get("/api/sim").json()["mazes"]}


@pytest.mark.parametrize(
    ("body", "field_name"),
    [
        ({"name": "8x8-open", "text": "x"}, "name"),
        ({"name": "../etc", "text": "x"}, "name"),
        ({"name": "ok", "text": ""}, "text"),
        ({"name": "ok", "text": "x", "format": "png"}, "format"),
        ({"name": "ok", "text": "x", "colour": "red"}, "colour"),
    ],
)
def test_bad_upload_bodies(
    setup: tuple[TestClient, Controller], body: dict[str, Any], field_name: str
) -> None:
    client, _ = setup
    response = client.post("/api/mazes", json=body)
    assert response.status_code == 422
    assert ["body", field_name] in [e["loc"] for e in response.json()["detail"]]


# -- recordings, static files, schema ------------------------------------------


def test_runs_are_listed_and_downloadable(setup: tuple[TestClient, Controller]) -> None:
    client, controller = setup
    assert client.get("/api/runs").json() == []
    post(client, "/api/run/start")
    wait_finished(client, controller)
    post(client, "/api/run/reset")
    client.portal.call(client.app.state.ctx.recorder.flushed)  # type: ignore[union-attr]
    [run] = client.get("/api/runs").json()
    assert run["id"] == "T0-run1" and run["run_id"] == 1 and run["active"] is False
    lines = client.get("/api/runs/T0-run1").text.splitlines()
    types = {json.loads(line)["msg"]["type"] for line in lines}
    assert {"recording", "state", "sensors", "arbiter", "motors", "map"} <= types
    by_number = client.get("/api/runs/1")
    assert by_number.status_code == 200 and by_number.text.splitlines() == lines
    mcap = client.get("/api/runs/T0-run1", params={"format": "mcap"})
    assert mcap.content.startswith(b"\x89MCAP")
    assert mcap.headers["content-disposition"] == 'attachment; filename="T0-run1.mcap"'


@pytest.mark.parametrize("ident", ["nope", "..%2Fsecret", "7"])
def test_unknown_run_is_404(setup: tuple[TestClient, Controller], ident: str) -> None:
    client, _ = setup
    assert client.get(f"/api/runs/{ident}").status_code == 404


def test_dashboard_and_vendored_files_are_served(setup: tuple[TestClient, Controller]) -> None:
    client, _ = setup
    page = client.get("/")
    assert page.status_code == 200 and 'id="btn-estop"' in page.text
    assert "cdn" not in page.text.lower()
    assert client.get("/static/vendor/uplot/uPlot.iife.min.js").status_code == 200
    assert client.get("/static/js/main.js").status_code == 200


def test_openapi_lists_every_endpoint(setup: tuple[TestClient, Controller]) -> None:
    client, _ = setup
    paths = client.get("/openapi.json").json()["paths"]
    expected = {
        "/api/state",
        "/api/run/start",
        "/api/run/stop",
        "/api/run/reset",
        "/api/estop",
        "/api/map",
        "/api/sim",
        "/api/sim/truth",
        "/api/mazes",
        "/api/runs",
        "/api/runs/{run}",
    }
    assert expected <= set(paths)
    assert "put" in paths["/api/sim"] and "get" in paths["/api/sim"]


def test_a_real_robot_has_no_simulation_setup(tmp_path: Path) -> None:
    from pathfinder.commands.sources import parse_arena
    from pathfinder.runtime.source import SerialSource

    source = SerialSource("/dev/does-not-exist", parse_arena("4x4", "0,0", "N"))
    controller = Controller(source)
    with TestClient(create_app(controller, runs_dir=tmp_path)) as client:  # never started
        state = client.get("/api/state").json()
        assert state["source"]["kind"] == "serial" and state["state"] == "idle"
        for path in ("/api/sim", "/api/sim/truth", "/api/map?format=svg&truth=true"):
            response = client.get(path)
            assert response.status_code == 409, path
            assert "not" in response.json()["detail"]
        response = client.put("/api/sim", json=GOOD)
        assert response.status_code == 409 and controller.source is source
        assert client.get("/api/map?format=json").json()["width"] == 4


def test_an_unreachable_robot_is_a_503_not_a_crash() -> None:
    from fastapi.testclient import TestClient

    from pathfinder.arena import Arena
    from pathfinder.clock import ManualClock
    from pathfinder.connection import RobotConnectionError
    from pathfinder.results import SourceKind
    from pathfinder.runtime.controller import Controller, RunState
    from pathfinder.runtime.source import RobotSource
    from pathfinder.types import Heading
    from pathfinder.web.app import create_app

    class Unplugged(RobotSource):
        kind = SourceKind.SERIAL
        arena = Arena(3, 2, (0, 0), Heading.N)

        def connect(self, clock):
            from pathfinder.testing.mock import MockConnection, blank_frame

            conn = MockConnection(lambda c: blank_frame())

            async def refuse() -> None:
                raise RobotConnectionError("no robot answers on /dev/ttyUSB0")

            conn.connect = refuse  # type: ignore[method-assign]
            return conn

    controller = Controller(Unplugged(), clock=ManualClock())
    with TestClient(create_app(controller), base_url="http://127.0.0.1") as client:
        response = client.post("/api/run/start")
        assert response.status_code == 503
        assert "no robot answers" in response.json()["detail"]
        assert controller.state is RunState.IDLE and controller.session is None


def test_state_shows_the_link_and_its_counters(setup: tuple[TestClient, Controller]) -> None:
    client, _ = setup
    assert client.get("/api/state").json()["link"] is None  # no robot connected yet
    post(client, "/api/run/start")
    link = client.get("/api/state").json()["link"]
    assert link["kind"] == "sim" and link["state"] == "live"
    assert link["counters"]["frames"] >= 1
