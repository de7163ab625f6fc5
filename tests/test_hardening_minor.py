"""Issue 26, the minor items: downloads checked before sending, the CLI's one-line errors,
bounded token files, CiberRato addresses that are host names or IPv6 literals."""

from __future__ import annotations

import gzip
import json
import os
import resource
import subprocess
import sys
import zlib
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from pathfinder.cli import main
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    controller = Controller(SimSource(load_builtin("tiny-3x2"), seed=3, mode="realtime", speed=50))
    with TestClient(create_app(controller, runs_dir=tmp_path / "runs", stamp="T0")) as c:
        yield c


def record(n: int) -> bytes:
    return (
        json.dumps({"wall_ns": n, "msg": {"type": "sensors", "run_id": 1, "t": n}}) + "\n"
    ).encode()


def damaged_gzip(path: Path) -> None:
    """A gzip recording whose stream breaks half-way (about 1 MB of good lines first)."""
    good = b"".join(record(n) for n in range(20_000))
    packer = zlib.compressobj(6, zlib.DEFLATED, zlib.MAX_WBITS | 16)
    data = bytearray(packer.compress(good) + packer.flush(zlib.Z_SYNC_FLUSH))
    data += b"\xff" * 64 + packer.compress(good) + packer.flush()
    path.write_bytes(bytes(data))


# -- GET /api/runs/{id}?format=jsonl --------------------------------------------------------


def test_a_damaged_recording_is_422_before_any_byte_of_a_body(client: TestClient) -> None:
    runs = client.app.state.ctx.runs_dir  # type: ignore[attr-defined]
    runs.mkdir(exist_ok=True)
    damaged_gzip(runs / "X-run1.jsonl.gz")
    response = client.get("/api/runs/X-run1?format=jsonl")
    assert response.status_code == 422
    assert "compressed data damaged" in response.json()["detail"]


def test_an_over_long_line_is_422(client: TestClient) -> None:
    runs = client.app.state.ctx.runs_dir  # type: ignore[attr-defined]
    runs.mkdir(exist_ok=True)
    long_line = b'{"wall_ns": 1, "msg": {"type": "log", "message": "' + b"x" * (17 << 20) + b'"}}\n'
    (runs / "X-run2.jsonl.gz").write_bytes(gzip.compress(record(0) + long_line, 1))
    response = client.get("/api/runs/X-run2?format=jsonl")
    assert response.status_code == 422
    assert "line 2: longer than" in response.json()["detail"]
    (runs / "X-run3.jsonl").write_bytes(record(0) + long_line)
    assert client.get("/api/runs/X-run3?format=jsonl").status_code == 422


def test_a_good_recording_still_downloads(client: TestClient) -> None:
    runs = client.app.state.ctx.runs_dir  # type: ignore[attr-defined]
    runs.mkdir(exist_ok=True)
    (runs / "X-run4.jsonl.gz").write_bytes(gzip.compress(record(0) + record(1)))
    response = client.get("/api/runs/X-run4?format=jsonl")
    assert response.status_code == 200 and response.content == record(0) + record(1)


# -- the command line: one line, exit 2 ----------------------------------------------------

TOKEN = "t" * 32
# An address this machine does not have: were the option not refused, serve could not bind
# (and would exit) instead of serving for ever.
SERVE_ELSEWHERE = ["--runs-dir", "{tmp}", "--host", "203.0.113.9", "--token-file", "{tmp}/tok"]

ONE_LINE_ERRORS = [
    (["emulate", "--ciberrato", "--maze", "lab-8x8.xml", "--port", "70000"], "--port"),
    (["emulate", "--ciberrato", "--maze", "lab-8x8.xml", "--cycle-ms", "0"], "--cycle-ms"),
    (["emulate", "--ciberrato", "--maze", "lab-8x8.xml", "--cycle-ms", "nan"], "--cycle-ms"),
    (["emulate", "--ciberrato", "--maze", "lab-8x8.xml", "--sim-time", "-1"], "--sim-time"),
    (["run", "--serial", "/dev/null", "--baud", "-1"], "--baud"),
    (["run", "--ciberrato", "", "--maze", "tiny-3x2"], "--ciberrato"),
    (["run", "--config", "", "--maze", "tiny-3x2"], "--config"),
    (["serve", "--ciberrato", "", *SERVE_ELSEWHERE], "--ciberrato"),
    (["serve", "--config", "", *SERVE_ELSEWHERE], "--config"),
    (["run", "--ciberrato", "no-such-host.invalid:6000"], "no-such-host.invalid"),
]


@pytest.mark.parametrize(("argv", "names"), ONE_LINE_ERRORS)
def test_bad_options_print_one_line_and_exit_2(
    argv: list[str], names: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "tok").write_text(TOKEN)
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    out = capsys.readouterr()
    assert out.err.startswith("pathfinder: error: ") and out.err.count("\n") == 1, out.err
    assert names in out.err
    assert "validation error" not in out.err and "errors.pydantic.dev" not in out.err


def serve_in_a_box(*argv: str) -> subprocess.CompletedProcess[str]:
    """``pathfinder serve`` in a child whose address space is capped: before the fix it read
    /dev/zero until the machine ran out of memory, so it must not run in this process."""

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (BOX_BYTES, BOX_BYTES))

    return subprocess.run(
        [sys.executable, "-m", "pathfinder", "serve", *argv],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=cap,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
    )


BOX_BYTES = 1536 << 20


def test_a_token_file_is_read_to_a_bound(tmp_path: Path) -> None:
    done = serve_in_a_box("--token-file", "/dev/zero", "--runs-dir", str(tmp_path))
    assert done.returncode == 2, done.stderr[-500:]
    assert done.stderr.count("\n") == 1 and "/dev/zero" in done.stderr
    big = tmp_path / "token"
    with open(big, "wb") as fh:
        fh.truncate(64 << 20)  # sparse: costs nothing on disk
    done = serve_in_a_box("--token-file", str(big), "--runs-dir", str(tmp_path))
    assert done.returncode == 2 and "more than the maximum" in done.stderr
