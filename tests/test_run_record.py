"""``pathfinder run --record``: a headless run written to the runs directory as ``serve`` does.

A competitor driving the real robot or CiberRato from the command line can look back at
the run afterwards (replay, compare, export); recording must not change the run.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pathfinder.cli import main
from pathfinder.recording.facts import run_facts
from pathfinder.recording.index import RunIndex

MAZE = ["--maze", "tiny-3x2", "--seed", "2"]


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict, str]:
    code = main(["run", *MAZE, "--json", *argv])
    captured = capsys.readouterr()
    return code, json.loads(captured.out), captured.err


def test_a_recorded_run_is_the_same_run_and_its_file_says_what_happened(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    runs = tmp_path / "runs"
    code, plain, _ = _run(capsys)
    assert code == 0 and "recording" not in plain
    code, recorded, err = _run(capsys, "--record", "--runs-dir", str(runs))
    assert code == 0
    for key in ("outcome", "sim_time_s", "cycles", "explore_cells", "return_path", "collisions"):
        assert recorded[key] == plain[key], key  # the recorder only listens
    path = Path(recorded["recording_path"])
    assert path.parent == runs and path.is_file()
    assert path.name.startswith(recorded["recording"])
    assert f"recorded: {path}" in err  # the person at the terminal is told where
    facts = run_facts(path)  # what the dashboard's run list shows for it
    assert facts["outcome"] == "home" and facts["source"] == "simulator"
    assert (facts["maze"], facts["seed"]) == ("tiny-3x2", 2)
    assert facts["robot_time_s"] == pytest.approx(recorded["sim_time_s"], abs=0.01)
    assert facts["return_cells"] == recorded["return_cells"]
    index = RunIndex(path)  # and the replay can step through it to its end
    assert index.span[1] == pytest.approx(recorded["sim_time_s"], abs=0.05)
    assert (index.header["truth"]["width"], index.header["truth"]["height"]) == (3, 2)


def test_a_second_recorded_run_gets_its_own_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    runs = tmp_path / "runs"
    first = _run(capsys, "--record", "--runs-dir", str(runs))[1]["recording_path"]
    second = _run(capsys, "--record", "--runs-dir", str(runs))[1]["recording_path"]
    assert first != second and {p.name for p in runs.iterdir()} == {
        Path(first).name,
        Path(second).name,
    }


def test_a_recorded_run_exports_to_mcap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = tmp_path / "runs"
    recording = _run(capsys, "--record", "--runs-dir", str(runs))[1]["recording"]
    out = tmp_path / "run.mcap"
    assert main(["export", recording, "--runs-dir", str(runs), "--out", str(out)]) == 0
    assert out.stat().st_size > 0


def test_a_runs_dir_that_cannot_be_written_is_exit_2_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    not_a_dir = tmp_path / "runs"
    not_a_dir.write_text("a file, not a directory\n")
    assert main(["run", *MAZE, "--record", "--runs-dir", str(not_a_dir)]) == 2
    captured = capsys.readouterr()
    assert "--runs-dir" in captured.err and str(not_a_dir) in captured.err
    assert "outcome" not in captured.out  # no run was driven
    assert not_a_dir.read_text() == "a file, not a directory\n"


def test_without_record_nothing_is_written(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", *MAZE]) == 0
    assert list(tmp_path.iterdir()) == []
