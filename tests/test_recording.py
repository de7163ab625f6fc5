"""Run recordings: what lands in the file, reading damaged files, and MCAP export."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from mcap.reader import make_reader

from pathfinder.cli import main
from pathfinder.recording.config import RecordingConfig
from pathfinder.recording.mcap_export import write_mcap
from pathfinder.recording.reader import RecordingError, find_run, list_runs, read_recording
from pathfinder.recording.writer import Recorder
from pathfinder.telemetry.hub import TelemetryHub

RUN_1 = [
    {"type": "link", "status": {"state": "live"}},  # before the run's first message: kept
    {"type": "map", "run_id": 1, "t": 0.0, "version": 1, "map": {}, "path": [], "visited": []},
    {"type": "state", "state": "running", "run_id": 1, "reason": ""},
    {"type": "sensors", "run_id": 1, "t": 0.04, "raw": {"ir_left": 300}, "filtered": {}},
    {"type": "motors", "run_id": 1, "t": 0.04, "target": [10, 10], "command": [5, 5]},
    {"type": "log", "run_id": 1, "t": 0.04, "level": "warning", "message": "close to a wall"},
    {"type": "state", "state": "stopped", "run_id": 1, "reason": "stopped by the user"},
]


def recorder(hub: TelemetryHub, runs: Path) -> Recorder:
    clock = iter(range(1_000, 10**9, 1_000))
    return Recorder(
        hub,
        runs,
        stamp="S",
        header=lambda: {"source": {"kind": "sim"}},
        wall_ns=lambda: next(clock),
    )


async def record(messages: list[dict[str, object]], runs: Path) -> Recorder:
    hub = TelemetryHub()
    rec = recorder(hub, runs)
    rec.start()
    for message in messages:
        hub.publish(message)
    await rec.flushed()
    return rec


async def test_a_run_is_recorded_message_by_message(tmp_path: Path) -> None:
    rec = await record(RUN_1, tmp_path)
    assert rec.active_id == "S-run1"
    recording = read_recording(tmp_path / "S-run1.jsonl.gz")  # readable while still open
    header, *rest = [r.msg for r in recording.records]
    assert header["type"] == "recording" and header["run_id"] == 1
    assert header["source"] == {"kind": "sim"} and header["format"] == 2
    assert rest == RUN_1
    assert [r.wall_ns for r in recording.records] == sorted(r.wall_ns for r in recording.records)
    await rec.aclose()
    assert rec.active_id is None


async def test_records_are_fsynced_in_a_worker_thread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import asyncio
    import threading

    loop = asyncio.get_running_loop()
    synced = asyncio.Event()
    threads: list[bool] = []

    def fake_fsync(fd: int) -> None:
        threads.append(threading.current_thread() is threading.main_thread())
        loop.call_soon_threadsafe(synced.set)

    monkeypatch.setattr("pathfinder.recording.writer.os.fsync", fake_fsync)
    hub = TelemetryHub()
    rec = Recorder(hub, tmp_path, stamp="S", config=RecordingConfig(fsync_interval_s=0.01))
    rec.start()
    for message in RUN_1[:4]:
        hub.publish(message)
    await asyncio.wait_for(synced.wait(), 5)  # the periodic sync, not the one at close
    await rec.aclose()  # the final sync at close
    assert len(threads) >= 2 and not any(threads)  # never on the event loop's thread


async def test_reset_closes_the_file_and_an_unstarted_run_records_nothing(tmp_path: Path) -> None:
    reset = {"type": "state", "state": "idle", "run_id": 2, "reason": "reset"}
    straggler = {"type": "summary", "run_id": 1, "outcome": "stopped"}
    rec = await record([*RUN_1, reset, straggler, {"type": "link", "status": {}}], tmp_path)
    await rec.aclose()
    assert [p.name for p in tmp_path.iterdir()] == ["S-run1.jsonl.gz"]
    types = [r.msg["type"] for r in read_recording(tmp_path / "S-run1.jsonl.gz").records]
    assert "summary" not in types and types[-1] == "state"  # nothing after the file closed


async def test_runs_are_listed_and_found_by_id_or_number(tmp_path: Path) -> None:
    second = [{**m, "run_id": 2} if "run_id" in m else m for m in RUN_1]
    rec = await record([*RUN_1, *second], tmp_path)
    await rec.aclose()
    infos = list_runs(tmp_path)
    assert sorted(i.id for i in infos) == ["S-run1", "S-run2"]
    assert {i.run_id for i in infos} == {1, 2}
    assert find_run(tmp_path, "S-run2").name == "S-run2.jsonl.gz"
    assert find_run(tmp_path, "1").name == "S-run1.jsonl.gz"
    for bad in ("../etc/passwd", "nope"):
        with pytest.raises(RecordingError):
            find_run(tmp_path, bad)


def write_lines(path: Path, lines: list[str], tail: str = "") -> None:
    path.write_text("".join(line + "\n" for line in lines) + tail)


def good_lines() -> list[str]:
    return [json.dumps({"wall_ns": 1000 * i, "msg": m}) for i, m in enumerate(RUN_1, 1)]


def test_a_truncated_last_line_is_skipped_with_a_warning(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    write_lines(path, good_lines(), tail='{"wall_ns": 9000, "msg": {"type": "sens')
    recording = read_recording(path)
    assert [r.msg for r in recording.records] == RUN_1
    [warning] = recording.warnings
    assert "line 8" in warning and "truncated" in warning


def test_damage_in_the_middle_is_an_error_naming_the_line(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    lines = good_lines()
    lines[2] = lines[2][:10]
    write_lines(path, lines)
    with pytest.raises(RecordingError, match=r"r\.jsonl, line 3: not JSON"):
        read_recording(path)
    write_lines(path, [*good_lines(), '["not", "a", "record"]'])  # complete but wrong shape
    with pytest.raises(RecordingError, match="line 8: not a record"):
        read_recording(path)


def test_mcap_has_a_json_channel_per_type(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    write_lines(path, good_lines())
    out = io.BytesIO()
    count = write_mcap(read_recording(path), out)
    out.seek(0)
    reader = make_reader(out)
    summary = reader.get_summary()
    assert summary is not None
    topics = {c.topic: c for c in summary.channels.values()}
    assert set(topics) >= {
        "/pathfinder/link",
        "/pathfinder/map",
        "/pathfinder/state",
        "/pathfinder/sensors",
        "/pathfinder/motors",
        "/pathfinder/log",
        "/log",
    }
    assert all(c.message_encoding == "json" for c in topics.values())
    schemas = {s.id: s for s in summary.schemas.values()}
    assert all(s.encoding == "jsonschema" for s in schemas.values())
    assert schemas[topics["/log"].schema_id].name == "foxglove.Log"
    messages = list(reader.iter_messages())
    ours = [m for _, c, m in messages if c.topic.startswith("/pathfinder/")]
    assert len(messages) == count and len(ours) == len(RUN_1)
    motors = [json.loads(m.data) for _, c, m in messages if c.topic == "/pathfinder/motors"]
    assert [{k: v for k, v in m.items() if k != "wall_ns"} for m in motors] == [RUN_1[4]]
    assert all(isinstance(m["wall_ns"], int) for m in motors)  # the wall time, in the payload
    log_entry = next(json.loads(m.data) for _, c, m in messages if c.topic == "/log")
    assert log_entry["level"] == 3 and log_entry["message"] == "close to a wall"
    assert [m.log_time for _, _, m in messages] == sorted(m.log_time for _, _, m in messages)


def test_export_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = tmp_path / "runs"
    runs.mkdir()
    write_lines(runs / "S-run4.jsonl", good_lines(), tail='{"wall_')
    out = tmp_path / "out.mcap"
    assert main(["export", "S-run4", "--mcap", "--runs-dir", str(runs), "--out", str(out)]) == 0
    assert out.read_bytes().startswith(b"\x89MCAP")
    err = capsys.readouterr().err
    assert "warning" in err and "truncated last record" in err
    assert main(["export", str(runs / "S-run4.jsonl"), "--mcap"]) == 0  # by path, default --out
    assert (runs / "S-run4.mcap").is_file()
    assert main(["export", "S-run9", "--mcap", "--runs-dir", str(runs)]) == 2
    assert "no recording 'S-run9'" in capsys.readouterr().err
