"""Who may drive the robot: token, Host and Origin checks, and the serve command's refusals."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from pathfinder.cli import main
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app
from pathfinder.web.auth import LOOPBACK_NAMES, SUBPROTOCOL, TokenError, is_loopback, load_token

TOKEN = "s3cret-token-0123456789abcdef"
BEARER = {"Authorization": f"Bearer {TOKEN}"}


def make(tmp_path: Path, **kwargs: object) -> tuple[TestClient, Controller]:
    source = SimSource(load_builtin("tiny-3x2"), seed=1, mode="realtime", speed=20.0)
    controller = Controller(source)
    app = create_app(controller, runs_dir=tmp_path, **kwargs)  # type: ignore[arg-type]
    return TestClient(app), controller


@pytest.fixture
def guarded(tmp_path: Path) -> Iterator[tuple[TestClient, Controller]]:
    client, controller = make(tmp_path, token=TOKEN)
    with client:
        yield client, controller


@pytest.mark.parametrize(
    "headers", [{}, {"Authorization": "Bearer wrong"}, {"Authorization": TOKEN}]
)
def test_control_needs_the_token(
    guarded: tuple[TestClient, Controller], headers: dict[str, str]
) -> None:
    client, controller = guarded
    for path in ("/api/run/start", "/api/estop"):
        response = client.post(path, headers=headers)
        assert response.status_code == 401 and response.headers["www-authenticate"] == "Bearer"
    sim = {"maze": "tiny-3x2", "seed": 2, "noise": "none", "speed": 1.0}
    assert client.put("/api/sim", json=sim, headers=headers).status_code == 401
    assert controller.state is RunState.IDLE and controller.source.seed == 1


def test_with_the_token_control_works_and_reads_stay_open(
    guarded: tuple[TestClient, Controller],
) -> None:
    client, controller = guarded
    assert client.get("/api/state").status_code == 200  # loopback: reads stay open
    assert client.get("/api/auth").status_code == 401  # the probe always checks
    assert client.get("/api/auth", headers=BEARER).json() == {"token_required": True}
    assert client.post("/api/run/start", headers=BEARER).json()["state"] == "running"
    assert client.post("/api/estop", headers=BEARER).json()["state"] == "estopped"
    assert controller.state is RunState.ESTOPPED


def test_stream_takes_the_token_as_a_subprotocol(guarded: tuple[TestClient, Controller]) -> None:
    client, _ = guarded
    with client.websocket_connect(
        "/api/stream", subprotocols=[SUBPROTOCOL, f"bearer.{TOKEN}"]
    ) as ws:
        assert ws.accepted_subprotocol == SUBPROTOCOL  # the token is never echoed
        assert ws.receive_json()[0]["type"] == "hello"
    with client.websocket_connect("/api/stream", headers=BEARER) as ws:  # scripts: the header
        assert ws.receive_json()[0]["type"] == "hello"


@pytest.mark.parametrize(
    "protocols", [[SUBPROTOCOL], [SUBPROTOCOL, "bearer.wrong"], [SUBPROTOCOL, TOKEN]]
)
def test_stream_without_the_token_is_refused(
    guarded: tuple[TestClient, Controller], protocols: list[str]
) -> None:
    client, _ = guarded
    with (
        pytest.raises(WebSocketDisconnect) as info,
        client.websocket_connect("/api/stream", subprotocols=protocols) as ws,
    ):
        ws.receive_text()
    assert info.value.code == 1008


def test_query_parameter_tokens_are_not_accepted(guarded: tuple[TestClient, Controller]) -> None:
    client, _ = guarded
    with (
        pytest.raises(WebSocketDisconnect),
        client.websocket_connect(f"/api/stream?token={TOKEN}") as ws,
    ):
        ws.receive_text()


def test_protected_reads(tmp_path: Path) -> None:
    client, _ = make(tmp_path, token=TOKEN, protect_reads=True)
    with client:
        assert client.get("/api/state").status_code == 401
        assert client.get("/api/runs").status_code == 401
        assert client.get("/api/state", headers=BEARER).status_code == 200
        assert client.get("/").status_code == 200  # the page loads, then asks for the token


def test_cross_origin_control_and_stream_are_refused(tmp_path: Path) -> None:
    client, controller = make(tmp_path)  # no token: loopback development
    with client:
        evil = {"Origin": "http://evil.example"}
        response = client.post("/api/run/start", headers=evil)
        assert response.status_code == 403 and "Origin" in response.json()["detail"]
        assert controller.state is RunState.IDLE
        with (
            pytest.raises(WebSocketDisconnect),
            client.websocket_connect("/api/stream", headers=evil) as ws,
        ):
            ws.receive_text()
        same = {"Origin": "http://testserver"}
        assert client.post("/api/run/start", headers=same).status_code == 200
        assert client.post("/api/estop").status_code == 200  # no Origin: a script, allowed


def test_loopback_server_refuses_foreign_host_headers(tmp_path: Path) -> None:
    client, controller = make(tmp_path, allowed_hosts=LOOPBACK_NAMES)
    with client:
        rebound = {"Host": "evil.example:8000"}
        assert client.get("/api/state", headers=rebound).status_code == 403
        assert client.post("/api/run/start", headers=rebound).status_code == 403
        assert client.get("/api/state", headers={"Host": "127.0.0.1:8000"}).status_code == 200
        assert client.get("/api/state", headers={"Host": "[::1]:8000"}).status_code == 200
        assert controller.state is RunState.IDLE


def test_token_file_rules(tmp_path: Path) -> None:
    good = tmp_path / "token.txt"
    good.write_text(f"{TOKEN}\n")
    assert load_token(good) == TOKEN
    for text in ("", "short", "has spaces in it but long enough", "slash/is/not/allowed/x"):
        bad = tmp_path / "bad.txt"
        bad.write_text(text)
        with pytest.raises(TokenError, match="token_urlsafe"):
            load_token(bad)
    with pytest.raises(TokenError, match="cannot read"):
        load_token(tmp_path / "missing.txt")


def test_loopback_detection() -> None:
    assert all(is_loopback(h) for h in ("127.0.0.1", "localhost", "::1", "[::1]", "127.0.0.2"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "192.168.1.5", "::", "example.org"))


def test_serve_refuses_a_public_bind_without_a_token(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["serve", "--host", "0.0.0.0"]) == 2
    err = capsys.readouterr().err
    assert "without a token" in err and "secrets.token_urlsafe(32)" in err


def test_serve_refuses_a_bad_token_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "token.txt"
    bad.write_text("short")
    assert main(["serve", "--host", "0.0.0.0", "--token-file", str(bad)]) == 2
    assert "at least 16 characters" in capsys.readouterr().err


def test_serve_with_serial_refuses_a_maze(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["serve", "--serial", "/dev/ttyUSB0", "--maze", "8x8-open"]) == 2
    assert "--maze is for the simulator" in capsys.readouterr().err
