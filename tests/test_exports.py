"""Exports other viewers draw: MCAP in robot time with Foxglove scenes; Rerun's .rrd."""

from __future__ import annotations

import asyncio
import importlib.util
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from mcap.reader import make_reader

from pathfinder.cli import main
from pathfinder.maze.files import load_builtin
from pathfinder.recording.reader import read_recording
from pathfinder.recording.writer import Recorder
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.hub import TelemetryHub

SCENE_TOPICS = {
    "/maze/truth": "foxglove.SceneUpdate",
    "/map/walls": "foxglove.SceneUpdate",
    "/map/path": "foxglove.SceneUpdate",
    "/robot/marker": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/robot/pose": "foxglove.PoseInFrame",
    "/log": "foxglove.Log",
}


async def _record(runs: Path) -> dict[str, Any]:
    hub = TelemetryHub()
    source = SimSource(load_builtin("5x5-small"), seed=2)

    def header() -> dict[str, Any]:
        return {"source": source.describe(), "cell_m": 0.45, "truth": source.truth.to_json()}

    recorder = Recorder(hub, runs, stamp="X", header=header)
    recorder.start()
    summary = await headless_run(source, RunConfig(), hub)
    await recorder.flushed()
    await recorder.aclose()
    return summary


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    runs = tmp_path_factory.mktemp("runs")
    summary = asyncio.run(_record(runs))
    [path] = runs.glob("X-run1.jsonl*")
    return path, summary


def test_export_without_a_format_flag_writes_mcap(run: tuple[Path, dict[str, Any]]) -> None:
    path, _ = run
    assert main(["export", "X-run1", "--runs-dir", str(path.parent)]) == 0
    assert (path.parent / "X-run1.mcap").read_bytes().startswith(b"\x89MCAP")


def test_mcap_is_in_robot_time_and_its_scene_is_well_formed(
    run: tuple[Path, dict[str, Any]], tmp_path: Path
) -> None:
    path, summary = run
    out = tmp_path / "run.mcap"
    assert main(["export", str(path), "--mcap", "--out", str(out)]) == 0
    with out.open("rb") as fh:
        reader = make_reader(fh)
        info = reader.get_summary()
        assert info is not None
        schemas = {s.id: s for s in info.schemas.values()}
        topics = {c.topic: c for c in info.channels.values()}
        for topic, name in SCENE_TOPICS.items():
            assert topic in topics, f"no {topic} channel"
            assert schemas[topics[topic].schema_id].name == name
        stats = info.statistics
        assert stats is not None
        span_s = (stats.message_end_time - stats.message_start_time) / 1e9
        assert span_s == pytest.approx(summary["sim_time_s"], rel=0.01)
        checked: dict[str, int] = {}
        wall_times = []
        for schema, channel, message in reader.iter_messages():
            payload = json.loads(message.data)
            assert message.log_time == message.publish_time
            if channel.topic in SCENE_TOPICS or channel.topic == "/pathfinder/arbiter":
                jsonschema.validate(payload, json.loads(schema.data))
                checked[channel.topic] = checked.get(channel.topic, 0) + 1
            if channel.topic.startswith("/pathfinder/"):
                wall_times.append(payload["wall_ns"])  # the wall clock stays in the payload
            if channel.topic == "/tf":
                stamp = payload["timestamp"]
                assert stamp["sec"] * 10**9 + stamp["nsec"] == message.log_time
    assert set(SCENE_TOPICS) <= checked.keys()
    assert wall_times == sorted(wall_times) and wall_times[0] > 1e18
    # the true maze's walls are drawn: a 5 x 5 maze has at least its 20 outer sides
    truth = _first(out, "/maze/truth")
    [line] = truth["entities"][0]["lines"]
    assert len(line["points"]) >= 2 * 20


def _first(path: Path, topic: str) -> dict[str, Any]:
    with path.open("rb") as fh:
        for _, _, message in make_reader(fh).iter_messages(topics=[topic]):
            return dict(json.loads(message.data))
    raise AssertionError(f"no {topic}")


def test_export_refuses_two_formats(run: tuple[Path, dict[str, Any]], tmp_path: Path) -> None:
    path, _ = run
    with pytest.raises(SystemExit):
        main(["export", str(path), "--mcap", "--rerun", str(tmp_path / "x.rrd")])


@pytest.mark.skipif(importlib.util.find_spec("rerun") is None, reason="the rerun extra")
def test_rerun_export_holds_the_maze_pose_and_sensors(
    run: tuple[Path, dict[str, Any]], tmp_path: Path
) -> None:
    import rerun.chunk

    path, _ = run
    out = tmp_path / "run.rrd"
    assert main(["export", str(path), "--rerun", str(out)]) == 0
    reader = rerun.chunk.RrdReader(str(out))
    lines = reader.store().summary().splitlines()
    entities = {line.split()[0]: line for line in lines}
    assert "static=True" in entities["/maze/truth"]  # the true maze, once for the whole run
    for entity in ("/maze/walls", "/robot/pose", "/robot/trail", "/robot/path", "/log"):
        assert "'robot_time'" in entities[entity], f"{entity} is not on the robot-time timeline"
    assert "Scalars" in entities["/sensors/ir_cm/front"]
    assert "Scalars" in entities["/motors/command/left"]
    rows: dict[str, int] = {}
    for chunk in reader.store().stream().to_chunks():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    arbiters = sum(1 for r in read_recording(path).records if r.msg["type"] == "arbiter")
    assert rows["/robot/pose"] == arbiters  # a pose per recorded decision


def test_rerun_missing_says_what_to_install(
    run: tuple[Path, dict[str, Any]], tmp_path: Path, monkeypatch, capsys
) -> None:  # type: ignore[no-untyped-def]
    import builtins

    real = builtins.__import__

    def no_rerun(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "rerun" or name.startswith("rerun."):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rerun)
    path, _ = run
    assert main(["export", str(path), "--rerun", str(tmp_path / "x.rrd")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'pathfinder[rerun]'" in err[0]
    assert not (tmp_path / "x.rrd").exists()
