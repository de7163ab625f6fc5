"""Issue 11 against the REST API: body caps, short errors, bounded uploads, runs-dir oddities,
malformed headers and recordings, each answered with a 4xx that names the problem (never 500)."""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from pathfinder.cli import main
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app
from pathfinder.web.mazes import MAX_UPLOADS, MazeLibrary

MAZES = Path(__file__).resolve().parent.parent / "pathfinder" / "mazes"
GOOD = {"maze": "tiny-3x2", "seed": 1, "noise": "none", "speed": 1.0}


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    controller = Controller(SimSource(load_builtin("tiny-3x2"), seed=3, mode="realtime", speed=50))
    app = create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")
    with TestClient(app) as c:
        yield c


def runs(client: TestClient) -> Path:
    return client.app.state.ctx.runs_dir  # type: ignore[attr-defined,no-any-return]


# -- Major 2: body caps and short errors --------------------------------------------------


def test_a_large_control_body_is_413_and_changes_nothing(client: TestClient) -> None:
    body = json.dumps({**GOOD, "maze": "x" * 1_000_000})
    response = client.put("/api/sim", content=body, headers={"content-type": "application/json"})
    assert response.status_code == 413
    assert "at most 16384 bytes" in response.json()["detail"] and len(response.content) < 200
    assert client.get("/api/sim").json()["maze"] == "tiny-3x2"


def test_a_chunked_body_is_cut_off_at_the_cap(client: TestClient) -> None:
    def chunks() -> Iterator[bytes]:
        yield b'{"maze": "'
        for _ in range(100):
            yield b"x" * 1024

    response = client.put(
        "/api/sim", content=chunks(), headers={"content-type": "application/json"}
    )
    assert response.status_code == 413


def test_the_estop_is_never_refused_for_its_body(client: TestClient) -> None:
    response = client.post("/api/estop", content=b"x" * 100_000)
    assert response.status_code == 200 and response.json()["state"] == "estopped"


def test_a_422_names_the_field_without_repeating_a_long_input(client: TestClient) -> None:
    response = client.put("/api/sim", json={**GOOD, "seed": "y" * 10_000})
    assert response.status_code == 422
    [error] = response.json()["detail"]
    assert error["loc"] == ["body", "seed"] and error["input_length"] == 10_000
    assert len(response.content) < 500


# -- Major 1: uploads ----------------------------------------------------------------------


def test_an_oversized_lab_upload_is_422_naming_the_maximum(client: TestClient) -> None:
    text = '<Lab Width="2" Height="1e308"><Target X="1" Y="1" Radius="1"/></Lab>'
    grid = '<Grid><Position X="1" Y="1" Dir="0"/></Grid>'
    body = {"name": "big", "format": "xml", "text": text, "grid": grid}
    response = client.post("/api/mazes", json=body)
    assert response.status_code == 422
    assert "larger than the maximum of 64 x 64" in response.json()["detail"][0]["msg"]


def test_uploads_are_parsed_off_the_event_loop(
    client: TestClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    threads: list[int] = []
    parse = MazeLibrary.parse

    def spy(self: MazeLibrary, upload: object) -> object:
        threads.append(threading.get_ident())
        return parse(self, upload)  # type: ignore[arg-type]

    monkeypatch.setattr(MazeLibrary, "parse", spy)
    loop_thread = client.portal.call(threading.get_ident)  # type: ignore[union-attr]
    text = (MAZES / "tiny-3x2.txt").read_text()
    assert client.post("/api/mazes", json={"name": "mine", "text": text}).status_code == 201
    assert threads and threads[0] != loop_thread


def test_uploads_are_limited_in_count(client: TestClient) -> None:
    text = (MAZES / "tiny-3x2.txt").read_text()
    for n in range(MAX_UPLOADS - 1):  # the library already holds none; serve adds its own
        assert client.post("/api/mazes", json={"name": f"m{n}", "text": text}).status_code == 201
    assert client.post("/api/mazes", json={"name": "last", "text": text}).status_code == 201
    refused = client.post("/api/mazes", json={"name": "one-more", "text": text})
    assert refused.status_code == 409 and "restart" in refused.json()["detail"]
    assert client.post("/api/mazes", json={"name": "m0", "text": text}).status_code == 201


def test_an_upload_whose_only_target_is_the_start_is_refused(client: TestClient) -> None:
    text = "o---o---o\n| G     |\no---o---o\n"  # the goal is (0, 0), the default start
    response = client.post("/api/mazes", json={"name": "nowhere", "text": text})
    assert response.status_code == 422
    assert "only the start cell" in response.json()["detail"][0]["msg"]


# -- Also fix: headers, the runs directory, recordings -------------------------------------


@pytest.mark.parametrize(
    "headers", [{"host": "["}, {"origin": "http://["}, {"host": "[", "origin": "http://["}]
)
def test_malformed_host_or_origin_is_403_not_500(tmp_path: Path, headers: dict[str, str]) -> None:
    controller = Controller(SimSource(load_builtin("tiny-3x2"), seed=3))
    app = create_app(controller, runs_dir=tmp_path, allowed_hosts={"localhost", "testserver"})
    with TestClient(app) as c:
        response = c.post("/api/estop", headers=headers)
    assert response.status_code == 403


def test_odd_entries_in_the_runs_dir_are_skipped_and_links_never_followed(
    client: TestClient, tmp_path: Path
) -> None:
    directory = runs(client)
    directory.mkdir(parents=True, exist_ok=True)
    secret = tmp_path / "secret.txt"
    secret.write_text('{"wall_ns": 1, "msg": {"type": "recording"}}\n')
    (directory / "dangling.jsonl").symlink_to(tmp_path / "nothing")
    (directory / "linked.jsonl").symlink_to(secret)
    (directory / "folder.jsonl").mkdir()
    (directory / "real.jsonl").write_text('{"wall_ns": 1, "msg": {"type": "recording"}}\n')
    listed = client.get("/api/runs")
    assert listed.status_code == 200
    assert [r["id"] for r in listed.json()] == ["real"]
    for ident in ("linked", "dangling", "folder"):
        assert client.get(f"/api/runs/{ident}").status_code == 404
        assert client.get(f"/api/runs/{ident}", params={"format": "mcap"}).status_code == 404


@pytest.mark.parametrize(
    ("line", "problem"),
    [
        ('{"wall_ns": 1, "msg": ' + "[" * 5000 + "]" * 5000 + "}", "nested too deeply"),
        ('{"wall_ns": -5, "msg": {"type": "x"}}', "outside 0…2^64-1"),
        ('{"wall_ns": 99999999999999999999999, "msg": {"type": "x"}}', "outside 0…2^64-1"),
    ],
)
def test_deep_or_out_of_range_records_are_refused_naming_the_line(
    client: TestClient, tmp_path: Path, line: str, problem: str, capsys: pytest.CaptureFixture[str]
) -> None:
    directory = runs(client)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "bad.jsonl"
    good = '{"wall_ns": 1, "msg": {"type": "recording"}}'
    path.write_text(f"{good}\n{line}\n{good}\n")
    response = client.get("/api/runs/bad", params={"format": "mcap"})
    assert response.status_code == 422
    assert "line 2" in response.json()["detail"] and problem in response.json()["detail"]
    assert main(["export", str(path), "--mcap", "--out", str(tmp_path / "o.mcap")]) == 2
    assert problem in capsys.readouterr().err


def test_export_refuses_to_overwrite_the_recording(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "run.jsonl"
    content = '{"wall_ns": 1, "msg": {"type": "recording"}}\n'
    path.write_text(content)
    assert main(["export", str(path), "--mcap", "--out", str(path)]) == 2
    assert "is the recording being exported" in capsys.readouterr().err
    assert path.read_text() == content


def test_the_mcap_download_streams_instead_of_reading_the_file_whole(
    client: TestClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    directory = runs(client)
    directory.mkdir(parents=True, exist_ok=True)
    lines = [{"wall_ns": 10 + n, "msg": {"type": "sensors", "t": n * 0.04}} for n in range(500)]
    (directory / "long.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))

    def whole(*_args: object) -> None:
        raise AssertionError("the whole recording was read into memory")

    monkeypatch.setattr("pathfinder.recording.reader.read_recording", whole)
    monkeypatch.setattr("pathfinder.web.routes_runs.read_recording", whole, raising=False)
    spooled = set(os.listdir("/tmp"))
    response = client.get("/api/runs/long", params={"format": "mcap"})
    assert response.status_code == 200 and response.content.startswith(b"\x89MCAP")
    leftovers = {n for n in set(os.listdir("/tmp")) - spooled if n.startswith("pathfinder-")}
    assert not leftovers  # the spooled file is removed once sent
    jsonl = client.get("/api/runs/long")
    assert jsonl.status_code == 200 and len(jsonl.text.splitlines()) == 500
