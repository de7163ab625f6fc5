"""``pathfinder serve --frame``: the frame of the simulation the dashboard starts with.

The server itself is not started: ``uvicorn.Server.run`` is replaced by one that
hands the app it was given to a test client, so what a user would see on
``GET /api/sim`` is checked without binding a port.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.cli import build_parser, main


def serve_args(*extra: str) -> Any:
    argv = ["serve", *extra]
    return build_parser(argv).parse_args(argv)


def frame_help(command: str, capsys: pytest.CaptureFixture[str]) -> str:
    """What ``COMMAND --help`` says of ``--frame``, with argparse's line wrapping undone."""
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    return text.split("--frame {arena,start} ", 1)[1].split(" --", 1)[0]


def test_serve_frame_parses_and_means_what_run_frame_means(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert serve_args().frame == "arena"
    assert serve_args("--frame", "start").frame == "start"
    said = frame_help("serve", capsys)
    assert said == frame_help("run", capsys)
    assert said.startswith("arena (default): the agent is told its start cell; start:")


def test_serve_refuses_an_unknown_frame(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["serve", "--frame", "north"])
    assert info.value.code == 2
    assert "--frame" in capsys.readouterr().err


@pytest.mark.parametrize("frame", ["arena", "start"])
def test_serve_frame_sets_the_first_simulation(
    frame: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    import uvicorn

    from pathfinder.web import server_limits

    seen: dict[str, Any] = {}

    def run(self: uvicorn.Server) -> None:
        with TestClient(self.config.app, base_url="http://127.0.0.1:8000") as client:
            seen["sim"] = client.get("/api/sim").json()
            seen["map"] = client.get("/api/map", params={"format": "json"}).json()

    monkeypatch.setattr(uvicorn.Server, "run", run)
    monkeypatch.setattr(server_limits, "install_accept_log_filter", lambda limits: None)
    argv = ["serve", "--maze", "5x5-small", "--runs-dir", str(tmp_path / "runs")]
    assert main([*argv, "--frame", frame]) == 0
    assert seen["sim"]["frame"] == frame and seen["sim"]["maze"] == "5x5-small"
    assert seen["map"]["frame"] == frame
    assert seen["map"]["start"] == ([1, 0] if frame == "arena" else [0, 0])  # the maze: (1, 0)
    assert f"{frame} frame" in capsys.readouterr().err
