import json
import os
import subprocess
import sys

import pytest

from pathfinder.cli import main


def test_run_json_stdout_is_one_json_document_and_the_map_goes_to_stderr(capsys):
    assert main(["run", "--maze", "tiny-3x2", "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # the whole of stdout: `pathfinder run --json | jq`
    out = captured.err.strip().splitlines()
    for key in (
        "outcome",
        "found_target",
        "returned_home",
        "explore_cells",
        "return_cells",
        "return_path",
        "sim_time_s",
        "wall_time_s",
        "cycles",
        "collisions",
        "map",
        "phase_times",
        "proof",
        "return_estimate_s",
        "time_limit_s",
        "recoveries",
    ):
        assert key in summary
    assert summary["outcome"] == "home"
    assert summary["return_path"][0] == [2, 1] and summary["return_path"][-1] == [0, 0]
    assert summary["frame"] == "arena" and summary["map"]["frame"] == "arena"
    assert set(summary["map"]) == {
        "frame",
        "origin",
        "width",
        "height",
        "start",
        "targets",
        "cells",
    }
    assert summary["map"]["origin"] == [0, 0]
    assert "S" in "\n".join(out)  # the ASCII map, on stderr
    phases = summary["phase_times"]
    assert sum(phases.values()) == pytest.approx(summary["sim_time_s"], abs=0.2)
    # and the human summary says it too, phase by phase
    assert any(line.startswith("phases: to target") for line in out)


def test_timeout_exits_1(capsys):
    assert main(["run", "--maze", "8x8-tree-b", "--max-sim-time", "5", "--json"]) == 1
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["outcome"] == "timeout"


def test_bad_input_exits_2_without_traceback(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("o---o\n|   |\n")
    for args in (
        ["--maze", str(bad)],
        ["--maze", "no-such-maze"],
        ["--max-sim-time", "-1"],
        ["--config", str(tmp_path / "missing.toml")],
    ):
        proc = subprocess.run(
            [sys.executable, "-m", "pathfinder", "run", *args],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert proc.returncode == 2, args
        assert proc.stderr.startswith("pathfinder: error:"), proc.stderr
        assert "Traceback" not in proc.stderr


def test_config_file_overrides_and_names_bad_fields(tmp_path, capsys):
    good = tmp_path / "agent.toml"
    good.write_text('strategy = "paper"\n[motion]\ncruise = 40.0\n')
    assert main(["run", "--maze", "tiny-3x2", "--config", str(good), "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["strategy"] == "paper"
    bad = tmp_path / "bad.toml"
    bad.write_text("[motion]\ncruise = 'fast'\n")
    assert main(["run", "--config", str(bad)]) == 2
    assert "motion.cruise" in capsys.readouterr().err


def test_bench_prints_a_table(tmp_path, capsys):
    out = tmp_path / "report.json"
    assert (
        main(
            [
                "bench",
                "tiny-3x2",
                "--seeds",
                "2",
                "--strategy",
                "proven,paper",
                "--jobs",
                "2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    table = capsys.readouterr().out
    assert "ret/sh" in table and "tiny-3x2" in table and "paper" in table
    report = json.loads(out.read_text())
    assert len(report) == 4 and all(r["outcome"] == "home" for r in report)


def test_real_robot_options_are_checked(capsys):
    from pathfinder.commands.sources import parse_arena
    from pathfinder.types import Heading

    arena = parse_arena("5x4", "1,2", "e")
    assert (arena.width, arena.height, arena.start, arena.heading) == (5, 4, (1, 2), Heading.E)
    for args, message in (
        (["--arena", "8by8"], "--arena must look like 8x8"),
        (["--start", "9,9"], "outside the 8x8 arena"),
        (["--heading", "up"], "--heading"),
        (["--maze", "tiny-3x2"], "--maze is for the simulator"),
    ):
        assert main(["run", "--serial", "/dev/null-robot", *args]) == 2
        assert message in capsys.readouterr().err


def test_arena_from_the_config_file_unless_the_command_line_says_otherwise(tmp_path):
    import argparse

    from pathfinder.commands.sources import serial_source
    from pathfinder.runtime.config_file import load_run_config
    from pathfinder.types import Heading

    cfg = tmp_path / "robot.toml"
    cfg.write_text('[arena]\nwidth = 6\nheight = 5\nstart = [2, 1]\nheading = "W"\n')
    config = load_run_config(cfg)
    ns = argparse.Namespace(
        serial="/dev/ttyUSB0", baud=115200, maze=None, arena=None, start=None, heading=None
    )
    arena = serial_source(ns, config).arena
    assert (arena.width, arena.height, arena.start, arena.heading) == (6, 5, (2, 1), Heading.W)
    ns.heading = "N"
    assert serial_source(ns, config).arena.heading is Heading.N
    bad = tmp_path / "bad.toml"
    bad.write_text("[arena]\nwidth = 4\nstart = [7, 0]\n")
    assert main(["run", "--serial", "/dev/x", "--config", str(bad)]) == 2


def _pathfinder(*args: str, stdout_file=None, code: str | None = None):
    """``pathfinder`` in a process of its own, as a user starts it (``cli.entry``)."""
    command = [sys.executable, "-c", code] if code else [sys.executable, "-m", "pathfinder"]
    return subprocess.run(
        [*command, *args],
        stdout=stdout_file if stdout_file is not None else subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
    )


def test_a_headless_process_ends_with_all_its_output_and_files(tmp_path):
    # `run` and `bench` end their process as soon as they are done (no interpreter shut-down):
    # the summary (to a file, so it is block-buffered), the exit status and the report are whole
    out = tmp_path / "run.txt"
    with out.open("w") as f:
        proc = _pathfinder("run", "--maze", "tiny-3x2", "--json", stdout_file=f)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(out.read_text())["outcome"] == "home"  # --json: stdout is the document
    assert "outcome: home" in proc.stderr
    with out.open("w") as f:
        proc = _pathfinder("run", "--maze", "tiny-3x2", stdout_file=f)
    assert any(line.startswith("outcome: home") for line in out.read_text().splitlines())
    timeout = _pathfinder("run", "--maze", "8x8-tree-b", "--max-sim-time", "5", "--json")
    assert timeout.returncode == 1
    assert json.loads(timeout.stdout.splitlines()[-1])["outcome"] == "timeout"
    report = tmp_path / "report.json"
    bench = _pathfinder("bench", "tiny-3x2", "--seeds", "2", "--jobs", "2", "--out", str(report))
    assert bench.returncode == 0, bench.stderr
    assert "tiny-3x2" in bench.stdout
    assert [r["outcome"] for r in json.loads(report.read_text())] == ["home", "home"]
    assert _pathfinder("run", "--no-such-option").returncode == 2
    helped = _pathfinder("run", "--help")
    assert helped.returncode == 0 and "--max-sim-time" in helped.stdout


def test_a_headless_process_still_runs_atexit_handlers():
    # a script that wraps the command keeps its clean-up, and what the handler prints is out
    code = (
        "import atexit, sys\n"
        "atexit.register(print, 'clean-up ran')\n"
        "sys.argv = ['pathfinder', 'run', '--maze', 'tiny-3x2']\n"
        "from pathfinder.cli import entry\n"
        "sys.exit(entry())\n"
    )
    proc = _pathfinder(code=code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "clean-up ran"
    assert "outcome: home" in proc.stdout


def test_headless_commands_run_pydantic_without_plugins_unless_the_user_names_them(
    monkeypatch,
):
    from pathfinder import cli

    monkeypatch.delenv("PYDANTIC_DISABLE_PLUGINS", raising=False)
    cli._without_pydantic_plugins()
    assert os.environ["PYDANTIC_DISABLE_PLUGINS"] == "__all__"  # also for processes it starts
    # a user who chose the plugins (an empty value enables them all) keeps that choice
    monkeypatch.setenv("PYDANTIC_DISABLE_PLUGINS", "")
    cli._without_pydantic_plugins()
    assert os.environ["PYDANTIC_DISABLE_PLUGINS"] == ""
