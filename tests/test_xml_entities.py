"""Issue 26, Major 2: no XML we read may declare a DTD or entities (uploads, --maze, CiberRato).

A 240 kB lab whose entities expanded to about 20 M characters used to be accepted
(201), and its parse held the interpreter lock for seconds."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from pathfinder.ciberrato.protocol import ProtocolError, parse_client_message, parse_message
from pathfinder.cli import main
from pathfinder.maze.files import load_builtin, load_maze
from pathfinder.maze.model import MazeError
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app

GRID = '<Grid><Position X="1" Y="1" Dir="0"/></Grid>'


def entity_bomb(target_kb: int = 240) -> str:
    """A lab whose one entity is referenced until the file is ``target_kb`` long (~20 M chars)."""
    base = "A" * 80
    refs = "&e;" * ((target_kb * 1024 - 400) // 3)
    return (
        f'<?xml version="1.0"?>\n<!DOCTYPE Lab [<!ENTITY e "{base}">]>\n'
        f'<Lab Name="{refs}" Width="2" Height="2">'
        '<Target X="1" Y="1" Radius="1"/><Row Pos="0" Pattern="   "/></Lab>\n'
    )


def plain_dtd_lab() -> str:
    return (
        '<!DOCTYPE Lab SYSTEM "lab.dtd">\n<Lab Width="4" Height="2">'
        '<Target X="3" Y="1" Radius="1"/><Row Pos="0" Pattern="      "/></Lab>\n'
    )


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    controller = Controller(SimSource(load_builtin("tiny-3x2"), seed=3, mode="realtime", speed=50))
    with TestClient(create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")) as c:
        yield c


def test_an_uploaded_entity_bomb_is_refused_at_once_naming_the_dtd(client: TestClient) -> None:
    body = {"name": "bomb", "format": "xml", "text": entity_bomb(), "grid": GRID}
    started = time.perf_counter()
    response = client.post("/api/mazes", json=body)
    elapsed = time.perf_counter() - started
    assert response.status_code == 422
    detail = response.json()["detail"][0]
    assert "line 2" in detail["msg"] and "document type declaration" in detail["msg"]
    assert detail["loc"] == ["body", "text"]
    assert "bomb" not in {m["name"] for m in client.get("/api/sim").json()["mazes"]}
    assert elapsed < 2.0  # the expansion never ran (it took seconds before)


def test_a_grid_with_a_dtd_is_refused_too(client: TestClient) -> None:
    lab = plain_dtd_lab().split("\n", 1)[1]
    grid = '<!DOCTYPE Grid [<!ENTITY x "1">]><Grid><Position X="&x;" Y="1" Dir="0"/></Grid>'
    body = {"name": "g", "format": "xml", "text": lab, "grid": grid}
    response = client.post("/api/mazes", json=body)
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["body", "grid"]


def test_maze_files_with_a_dtd_are_refused_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    lab = tmp_path / "bomb.xml"
    lab.write_text(entity_bomb(64))
    (tmp_path / "bomb-grid.xml").write_text(GRID)
    with pytest.raises(MazeError, match=r"line 2.*document type declaration"):
        load_maze(lab)
    dtd = tmp_path / "dtd.xml"
    dtd.write_text(plain_dtd_lab())
    (tmp_path / "dtd-grid.xml").write_text(GRID)
    assert main(["run", "--maze", str(dtd)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "document type declaration" in err


def test_the_ciberrato_protocol_refuses_dtds_and_entities() -> None:
    for data in (
        b'<!DOCTYPE Robot [<!ENTITY n "x">]><Robot Id="1" Name="&n;"/>',
        b'<!DOCTYPE Reply SYSTEM "http://example.invalid/x.dtd"><Reply Status="Ok"/>',
    ):
        with pytest.raises(ProtocolError, match="refused XML construct"):
            parse_client_message(data)
        with pytest.raises(ProtocolError, match="refused XML construct"):
            parse_message(data)
