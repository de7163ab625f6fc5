"""A serving process killed mid-run leaves a recording that reads back."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

from pathfinder.recording.reader import list_runs, read_recording

SPEED = 20.0
STARTUP_S = 20.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(condition, timeout: float, what: str):  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_sigkill_mid_run_loses_at_most_the_last_second(tmp_path: Path) -> None:
    port = free_port()
    runs = tmp_path / "runs"
    command = [
        sys.executable,
        "-m",
        "pathfinder",
        "serve",
        "--port",
        str(port),
        "--speed",
        str(SPEED),
        "--maze",
        "16x16-loops",
        "--runs-dir",
        str(runs),
    ]
    proc = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    base = f"http://127.0.0.1:{port}"
    try:

        def ready() -> bool:
            try:
                return httpx.get(f"{base}/api/state", timeout=1).status_code == 200
            except httpx.TransportError:
                assert proc.poll() is None, proc.stderr.read().decode()  # type: ignore[union-attr]
                return False

        wait_for(ready, STARTUP_S, "the server to start")
        assert httpx.post(f"{base}/api/run/start").json()["state"] == "running"
        wait_for(lambda: httpx.get(f"{base}/api/state").json()["t"] > 10.0, 10, "10 s of run")
        t_kill = httpx.get(f"{base}/api/state").json()["t"]
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    [info] = list_runs(runs)
    recording = read_recording(info.path)  # a torn last line would be a warning, not an error
    assert recording.header is not None and recording.header["run_id"] == 1
    times = [r.msg["t"] for r in recording.records if r.msg["type"] == "sensors"]
    hz = recording.header["cycle_streams_hz"]  # the sensors series is sampled at this rate
    assert len(times) > 0.4 * hz * times[-1] and times == sorted(times)
    lost_wall_s = (t_kill - times[-1]) / SPEED
    assert lost_wall_s < 1.0, f"lost {lost_wall_s:.2f} s of the run"
    assert {"state", "map", "arbiter", "motors"} <= {r.msg["type"] for r in recording.records}
