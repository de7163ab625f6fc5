"""What a new user tripped over on the command line (issue 25)."""

from __future__ import annotations

import asyncio
import io
import json
import re
import select
import subprocess
import sys
import threading
import time
from pathlib import Path
from queue import Empty, Queue

import pytest

from pathfinder.cli import build_parser, main
from pathfinder.clock import ManualClock
from pathfinder.commands.run import ProgressReport
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.headless import Progress, headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource

ROOT = Path(__file__).resolve().parent.parent


def pathfinder(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pathfinder", *args], capture_output=True, text=True, timeout=timeout
    )


# -- run --json: one JSON document on stdout ------------------------------------------


def test_run_json_pipes_into_a_json_reader() -> None:
    proc = pathfinder("run", "--maze", "tiny-3x2", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["outcome"] == "home"  # as `| jq .outcome` reads it
    assert "outcome: home" in proc.stderr and "S" in proc.stderr


# -- --version ---------------------------------------------------------------------------


def test_version() -> None:
    import pathfinder as package

    proc = pathfinder("--version")
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"pathfinder {package.__version__}"


# -- progress of a real-time run ----------------------------------------------------


def test_progress_is_a_line_every_few_seconds_when_not_a_terminal() -> None:
    out = io.StringIO()
    report = ProgressReport(out)
    assert not report.tty and report.every_s >= 2
    with report:
        report(Progress("searching", 4, 0, 12.34))
    assert out.getvalue() == (
        "pathfinder: searching: 4 cells explored, 0 on the way home, robot time 12.3 s\n"
    )


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_a_terminal_is_one_live_line_that_goes_when_the_run_ends() -> None:
    out = Terminal()
    report = ProgressReport(out)
    assert report.tty and report.every_s < 1
    with report:
        report(Progress("searching", 4, 0, 12.34))
        report(Progress("returning", 9, 2, 40.0))
    text = out.getvalue()
    assert "searching: 4 cells explored" in text and "returning: 9 cells explored" in text
    assert "pathfinder: " not in text  # redrawn in place, not a log of lines


def test_a_run_reports_its_progress_on_its_clock() -> None:
    seen: list[Progress] = []
    source = SimSource(load_builtin("tiny-3x2"), seed=1)
    summary = asyncio.run(
        headless_run(
            source, RunConfig(), clock=ManualClock(), progress=seen.append, progress_every_s=5.0
        )
    )
    assert summary["outcome"] == "home"
    assert len(seen) == int(summary["sim_time_s"] // 5)  # every 5 s of this run's clock
    assert [p.robot_time_s for p in seen] == pytest.approx(
        [5.0 * (i + 1) for i in range(len(seen))], abs=0.05
    )
    assert seen[0].phase == "searching" and seen[-1].explore_cells >= seen[0].explore_cells


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals")
def test_a_serial_run_logged_to_a_file_shows_it_is_alive(tmp_path: Path) -> None:
    emulator = subprocess.Popen(
        [sys.executable, "-m", "pathfinder", "emulate", "--pty", "--maze", "tiny-3x2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert emulator.stdout is not None
        ready, _, _ = select.select([emulator.stdout], [], [], 30)
        assert ready, "the emulator did not start"
        line = emulator.stdout.readline()
        port = re.search(r"(/dev/\S+)", line)
        assert port, line
        log = tmp_path / "run.log"
        with log.open("w") as err:
            started = time.monotonic()
            proc = subprocess.run(
                [sys.executable, "-m", "pathfinder", "run", "--serial", port.group(1),
                 "--arena", "3x2", "--start", "0,0", "--heading", "N", "--json"],
                stdout=subprocess.PIPE, stderr=err, text=True, timeout=240,
            )  # fmt: skip
        wall = time.monotonic() - started
        assert proc.returncode == 0, log.read_text()
        assert json.loads(proc.stdout)["outcome"] == "home"
        lines = [ln for ln in log.read_text().splitlines() if "cells explored" in ln]
        assert len(lines) >= int(wall // 5) - 2 >= 1, log.read_text()
        assert "\r" not in log.read_text()  # no terminal frames in a file
    finally:
        emulator.terminate()
        emulator.wait(10)


# -- a configuration file's mistakes: all of them, in our words -------------------------


def test_a_config_file_with_four_mistakes_reports_all_four(tmp_path: Path) -> None:
    bad = tmp_path / "agent.toml"
    bad.write_text(
        'strategy = "fastest"\n'
        "[motion]\n"
        "cruse = 40.0\n"
        "slew_step = -1\n"
        "[runtime]\n"
        "queue_size = 2.5\n"
    )
    proc = pathfinder("run", "--config", str(bad))
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        f"pathfinder: error: {bad}: 4 mistakes in the configuration:",
        f"  {bad}:1: strategy: must be 'proven' or 'paper', not 'fastest'",
        f"  {bad}:3: motion.cruse: unknown key; did you mean motion.cruise?",
        f"  {bad}:4: motion.slew_step: must be greater than 0, not -1",
        f"  {bad}:6: runtime.queue_size: must be a whole number, not 2.5",
    ]
    for jargon in ("Extra inputs", "Input should", "pydantic", "errors.pydantic.dev"):
        assert jargon not in proc.stderr


def test_an_unknown_section_in_json_gets_the_nearest_one(tmp_path: Path) -> None:
    bad = tmp_path / "agent.json"
    bad.write_text('{"moton": {"cruise": 40}}')
    proc = pathfinder("run", "--config", str(bad))
    assert proc.returncode == 2
    assert f"{bad}: moton: unknown key; did you mean motion?" in proc.stderr


# -- help texts ---------------------------------------------------------------------------

# bench's own options (its --max-sim-time, --jobs) are issue 27's; every other command here
HELPED = ("run", "serve", "emulate", "maze", "config", "export")


@pytest.mark.parametrize("command", HELPED)
def test_help_has_no_rest_markup_and_every_option_says_what_it_does(command: str) -> None:
    import argparse

    parser = build_parser([command])
    (sub,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helped = sub.choices[command]
    text = helped.format_help()
    assert "``" not in text, text
    silent = [
        a.option_strings or a.dest
        for a in helped._actions
        if not a.help and not isinstance(a, argparse._HelpAction)
    ]
    assert silent == []


def test_a_mistyped_option_is_refused_by_its_command_with_the_nearest_one(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # argparse left this to the top-level parser: "pathfinder COMMAND ..." usage, no hint.
    with pytest.raises(SystemExit) as exit_:
        main(["run", "--maze", "tiny-3x2", "--seeds", "3"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "usage: pathfinder run" in err
    assert "pathfinder run: error: unrecognized arguments: --seeds 3 (did you mean --seed?)" in err


def test_an_option_like_none_gets_no_guess(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["maze", "tiny-3x2", "--zzzz"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "pathfinder maze: error: unrecognized arguments: --zzzz" in err
    assert "did you mean" not in err


def test_the_help_of_baud_says_what_it_is() -> None:
    proc = pathfinder("run", "--help")
    assert re.search(r"--baud BAUD\s+the serial line's speed \(default 115200\)", proc.stdout)


# -- grid files under the challenge's names -------------------------------------------------

MAZES = ROOT / "pathfinder" / "mazes"


@pytest.mark.parametrize(
    ("lab", "grid"),
    [
        ("pathFinderDefault_lab.xml", "pathGrid0.xml"),
        ("pathFinderEval9.xml", "pathGridEval9.xml"),
        ("pathFinder_PC_Scenario9_lab.xml", "pathGridPC_Scenario9.xml"),
        ("mylab.xml", "mylab-grid.xml"),
    ],
)
def test_a_lab_finds_its_grid_under_the_challenges_names(
    tmp_path: Path, lab: str, grid: str, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / lab).write_text((MAZES / "lab-8x8.xml").read_text())
    (tmp_path / grid).write_text((MAZES / "lab-8x8-grid.xml").read_text())
    assert main(["maze", str(tmp_path / lab), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["start"] == [0, 6]  # the grid's start


def test_a_lab_without_a_grid_says_which_files_it_looked_for(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    lab = tmp_path / "pathFinderDefault_lab.xml"
    lab.write_text((MAZES / "lab-8x8.xml").read_text())
    assert main(["maze", str(lab)]) == 2
    err = capsys.readouterr().err
    for name in ("pathFinderDefault_lab-grid.xml", "pathGrid0.xml"):
        assert str(tmp_path / name) in err
    assert "--grid GRIDFILE" in err


# -- the ASCII legend -------------------------------------------------------------------------


def test_the_ascii_legend_has_every_symbol_a_robot_map_uses() -> None:
    help_text = " ".join(pathfinder("maze", "--help").stdout.split())
    docs = " ".join((ROOT / "docs" / "maze-formats.md").read_text().split())
    for text in (help_text, docs):
        for symbol in ("`R` the robot", "`X` an occupied cell", "`?` a connection not yet known"):
            wanted = symbol if text is docs else symbol.replace("`", "")
            assert wanted in text


# -- emulate's hints: the options that drive it ----------------------------------------------


def first_lines(args: list[str], count: int) -> list[str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "pathfinder", "emulate", *args],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        # lines come from a reader thread: select() on the pipe would not see lines that one
        # readline() has already pulled into the file object's buffer
        queue: Queue[str] = Queue()
        stdout = proc.stdout
        threading.Thread(target=lambda: [queue.put(ln) for ln in stdout], daemon=True).start()
        lines: list[str] = []
        for _ in range(count):
            try:
                lines.append(queue.get(timeout=30))
            except Empty:
                raise AssertionError(f"emulate printed only {lines}") from None
        return lines
    finally:
        proc.terminate()
        proc.wait(10)


@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals")
def test_emulate_pty_hints_the_arena_start_and_heading() -> None:
    (line,) = first_lines(["--pty", "--maze", "8x8-loops-b"], 1)
    assert re.search(
        r"run: pathfinder serve --serial /dev/\S+ --arena 8x8 --start 6,4 --heading N$", line
    ), line


def test_emulate_ciberrato_hints_the_labs_size() -> None:
    lines = first_lines(["--ciberrato", "--maze", "lab-8x8.xml", "--port", "0"], 3)
    port = re.search(r"on 127\.0\.0\.1:(\d+)", lines[0])
    assert port, lines
    assert lines[2].strip() == (
        f"drive it with: pathfinder run --ciberrato 127.0.0.1:{port[1]} --arena 8x8 "
        "--heading N --start-sim"
    )
