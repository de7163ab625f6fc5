"""Issue 11, Major 1: a recording keeps what a replay needs in a fraction of the bytes.

The per-cycle streams are sampled and rounded, every arbiter decision is kept,
the file is gzip'd record by record; a file cut anywhere reads up to the cut,
and recordings written before (plain JSON Lines, format 1) still read.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.cli import main
from pathfinder.clock import ManualClock
from pathfinder.maze.files import load_builtin
from pathfinder.recording.config import RecordingConfig
from pathfinder.recording.decimation import CycleDecimator, decision
from pathfinder.recording.reader import (
    RecordingError,
    find_run,
    iter_complete_lines,
    list_runs,
    read_recording,
)
from pathfinder.recording.writer import Recorder
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.map_delta import merge_map
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.web.app import create_app

FULL = RecordingConfig(compress=False, cycle_streams_hz=None, float_digits=None)
"""Every message exactly as published: the recording as it was before."""


def wall_clock() -> Any:
    ticks = iter(range(1_000, 10**12, 1_000))
    return lambda: next(ticks)


Messages = list[dict[str, Any]]


async def record_a_run(tmp_path: Path) -> tuple[Messages, Recorder, Messages, Messages]:
    """One finished simulated run, with a full-rate recorder and a default one on the same hub."""
    controller = Controller(SimSource(load_builtin("8x8-loops-a"), seed=2), clock=ManualClock())
    live = controller.hub.subscribe(10**6)  # what the stream sees
    full = Recorder(controller.hub, tmp_path / "full", stamp="S", config=FULL, wall_ns=wall_clock())
    small = Recorder(controller.hub, tmp_path / "small", stamp="S", wall_ns=wall_clock())
    full.start()
    small.start()
    await controller.start()
    await controller.wait_finished()
    await controller.reset()
    for rec in (full, small):
        await rec.flushed()
        await rec.aclose()
    published = []
    while (m := live.get_nowait()) is not None:
        published.append(m)
    [full_info] = list_runs(tmp_path / "full")
    [small_info] = list_runs(tmp_path / "small")
    assert full_info.path.name == "S-run1.jsonl" and small_info.path.name == "S-run1.jsonl.gz"
    full_msgs = [r.msg for r in read_recording(full_info.path).records]
    small_recording = read_recording(small_info.path)
    assert small_recording.warnings == []
    return full_msgs, small, [r.msg for r in small_recording.records], published


def of(messages: list[dict[str, Any]], kind: str) -> list[dict[str, Any]]:
    return [m for m in messages if m.get("type") == kind]


def final_map(messages: list[dict[str, Any]]) -> dict[str, Any]:
    held = None
    for m in of(messages, "map"):
        held = merge_map(held, m)
        assert held is not None, "a map delta is missing from the recording"
    assert held is not None
    return held


async def test_a_recorded_run_keeps_the_map_logs_phases_decisions_and_a_sampled_sensor_series(
    tmp_path: Path,
) -> None:
    full, recorder, small, published = await record_a_run(tmp_path)
    header = small[0]
    assert header["type"] == "recording" and header["format"] == 2
    assert header["compression"] == "gzip" and header["cycle_streams_hz"] == 10.0
    kept = {"map", "log", "state", "link", "summary"}
    for kind in kept:  # everything but the per-cycle streams, message for message
        assert of(small, kind) == of(full, kind), kind
    assert of(full, "state") and of(full, "log") and len(of(full, "map")) > 1
    assert final_map(small) == final_map(full)
    phases = [m["phase"] for m in of(full, "arbiter")]
    assert [m["phase"] for m in of(small, "arbiter")][-1] == phases[-1]
    assert {m["phase"] for m in of(small, "arbiter")} == set(phases)

    # Every change of decision is there, at its cycle, with the sensors it saw and its motors.
    decisions, last = [], None
    for m in of(full, "arbiter"):
        if decision(m) != last:
            decisions.append((m["t"], decision(m)))
        last = decision(m)
    recorded = {m["t"]: decision(m) for m in of(small, "arbiter")}
    assert len(decisions) > 20
    for t, key in decisions:
        assert recorded.get(t) == key, f"the decision at t={t} is missing"
    sensor_times = {m["t"] for m in of(small, "sensors")}
    motor_times = {m["t"] for m in of(small, "motors")}
    assert all(t in sensor_times and t in motor_times for t, _ in decisions)
    last_small, last_full = of(small, "arbiter")[-1], of(full, "arbiter")[-1]
    assert decision(last_small)["budget"] == decision(last_full)["budget"]  # the budget's events
    assert last_small["budget"]["elapsed_s"] > 0.9 * last_full["budget"]["elapsed_s"]

    # The sensor series is thinned, not gone: one in every 0.1 s of robot time at least.
    full_sensors, small_sensors = of(full, "sensors"), of(small, "sensors")
    duration = full_sensors[-1]["t"]
    assert duration > 30
    assert len(small_sensors) < 0.6 * len(full_sensors)
    slots = {math.floor(m["t"] * 10 + 1e-6) for m in small_sensors}
    assert slots == {math.floor(m["t"] * 10 + 1e-6) for m in full_sensors}
    by_t = {m["t"]: m for m in full_sensors}
    for m in small_sensors:  # the same readings, floats to a micrometre
        original = by_t[m["t"]]
        assert m["raw"] == original["raw"]
        assert m["filtered"]["ir_cm"]["front"] == pytest.approx(
            original["filtered"]["ir_cm"]["front"], abs=1e-6
        )
    assert recorder.left_out == len(full) - len(small)

    # The live stream is untouched: every cycle, exact floats.
    assert of(published, "sensors") == full_sensors
    assert of(published, "arbiter") == of(full, "arbiter")
    full_bytes = (tmp_path / "full" / "S-run1.jsonl").stat().st_size
    small_bytes = (tmp_path / "small" / "S-run1.jsonl.gz").stat().st_size
    assert small_bytes * 8 < full_bytes


def test_a_decision_keeps_the_cycle_it_was_made_on() -> None:
    decimator = CycleDecimator(hz=1.0, float_digits=None)

    def cycle(t: float, active: str) -> list[str]:
        out = []
        for m in (
            {"type": "sensors", "t": t, "raw": {}},
            {"type": "arbiter", "t": t, "active": active, "pose": {"x": t}, "budget": {}},
            {"type": "motors", "t": t, "target": [t, t]},
        ):
            out += [f"{k['type']}@{k['t']}" for k in decimator.admit(m)]
        return out

    assert cycle(0.0, "Explore") == ["sensors@0.0", "arbiter@0.0", "motors@0.0"]
    assert cycle(0.4, "Explore") == []  # same slot, same decision: thinned
    assert cycle(0.8, "Avoid") == ["sensors@0.8", "arbiter@0.8", "motors@0.8"]
    assert cycle(1.2, "Avoid") == ["sensors@1.2", "arbiter@1.2", "motors@1.2"]  # next slot
    assert decimator.admit({"type": "log", "t": 1.3, "message": "x"}) != []
    assert decimator.left_out == 3


def test_rounding_copies_and_keeps_non_finite_values() -> None:
    decimator = CycleDecimator(hz=None, float_digits=3)
    message = {"type": "motors", "t": 0.123456, "target": [math.inf, 1.23456], "command": [1, 2]}
    [out] = decimator.admit(message)
    assert out == {"type": "motors", "t": 0.123, "target": [math.inf, 1.235], "command": [1, 2]}
    assert message["target"] == [math.inf, 1.23456]  # the hub's message is shared: untouched


async def gz_recording(tmp_path: Path, cycles: int = 400) -> tuple[Path, list[dict[str, Any]]]:
    hub = TelemetryHub()
    rec = Recorder(hub, tmp_path, stamp="S", wall_ns=wall_clock(), config=RecordingConfig())
    rec.start()
    hub.publish({"type": "state", "state": "running", "run_id": 1, "reason": ""})
    for n in range(cycles):
        hub.publish({"type": "sensors", "run_id": 1, "t": n * 0.04, "raw": {"ir_front": n}})
        if n % 25 == 0:
            hub.publish({"type": "log", "run_id": 1, "t": n * 0.04, "level": "info",
                         "message": f"cell {n}"})  # fmt: skip
    await rec.flushed()
    path = find_run(tmp_path, "S-run1")
    live = read_recording(path)  # what a SIGKILL now would leave: every record, no torn line
    assert live.warnings == [] and len(live.records) == rec.records
    await rec.aclose()
    return path, [r.msg for r in read_recording(path).records]


async def test_a_gzip_recording_cut_anywhere_reads_up_to_the_cut(tmp_path: Path) -> None:
    path, whole = await gz_recording(tmp_path)
    data = path.read_bytes()
    assert gzip.decompress(data).count(b"\n") == len(whole)  # a closed file is plain gzip
    cut_file = tmp_path / "cut" / "S-run1.jsonl.gz"
    cut_file.parent.mkdir()
    counts = []
    for cut in [*range(0, len(data), max(1, len(data) // 97)), len(data) - 8, len(data) - 1]:
        cut_file.write_bytes(data[:cut])
        recording = read_recording(cut_file)
        got = [r.msg for r in recording.records]
        assert got == whole[: len(got)], f"cut at byte {cut}: not a prefix of the run"
        lines = list(iter_complete_lines(cut_file))
        assert [json.loads(x)["msg"] for x in lines] == got
        counts.append(len(got))
    assert counts == sorted(counts) and counts[-1] == len(whole)  # the trailer holds no record
    assert 0 < counts[len(counts) // 2] < len(whole)


async def test_damaged_compressed_data_is_an_error_naming_the_line(tmp_path: Path) -> None:
    path, _ = await gz_recording(tmp_path)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 40] = b"\xff" * 40
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=r"S-run1\.jsonl\.gz, line \d+: compressed data"):
        read_recording(path)
    path.write_bytes(gzip.compress(b'{"wall_ns": 1, "msg": {"type": "recording"}}\n') + b"junk")
    with pytest.raises(RecordingError, match="data after the end of the compressed stream"):
        read_recording(path)


async def test_gzip_and_plain_recordings_download_as_json_lines_and_mcap(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    runs = tmp_path / "runs"
    path, whole = await gz_recording(runs)
    old = runs / "S-run7.jsonl"  # a format 1 recording, from before
    old.write_text(
        json.dumps({"wall_ns": 5, "msg": {"type": "recording", "format": 1, "run_id": 7}})
        + "\n"
        + json.dumps({"wall_ns": 6, "msg": {"type": "sensors", "run_id": 7, "t": 0.04}})
        + "\n"
    )
    controller = Controller(SimSource(load_builtin("tiny-3x2"), seed=3))
    with TestClient(create_app(controller, runs_dir=runs, stamp="T0")) as client:
        listed = {r["id"]: r for r in client.get("/api/runs").json()}
        assert set(listed) == {"S-run1", "S-run7"} and listed["S-run1"]["run_id"] == 1
        response = client.get("/api/runs/S-run1")
        assert response.status_code == 200
        assert 'filename="S-run1.jsonl"' in response.headers["content-disposition"]
        assert [json.loads(line)["msg"] for line in response.text.splitlines()] == whole
        assert len(client.get("/api/runs/7").text.splitlines()) == 2
        for ident in ("S-run1", "S-run7"):
            mcap = client.get(f"/api/runs/{ident}", params={"format": "mcap"})
            assert mcap.status_code == 200 and mcap.content.startswith(b"\x89MCAP")
            assert f'filename="{ident}.mcap"' in mcap.headers["content-disposition"]
    assert main(["export", str(path), "--mcap"]) == 0  # default --out: the id, not .jsonl.mcap
    assert (runs / "S-run1.mcap").read_bytes().startswith(b"\x89MCAP")


async def test_an_id_taken_in_the_other_layout_is_not_reused(tmp_path: Path) -> None:
    (tmp_path / "S-run1.jsonl").write_text('{"wall_ns": 1, "msg": {"type": "recording"}}\n')
    hub = TelemetryHub()
    rec = Recorder(hub, tmp_path, stamp="S")
    rec.start()
    hub.publish({"type": "state", "state": "running", "run_id": 1, "reason": ""})
    await rec.flushed()
    await rec.aclose()
    assert rec.current_id == "S-2-run1" and (tmp_path / "S-2-run1.jsonl.gz").is_file()
    assert find_run(tmp_path, "S-run1").name == "S-run1.jsonl"  # the old file, untouched
