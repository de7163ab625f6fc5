"""``pathfinder bench`` as a tuner uses it: progress, a table that fits, configs compared.

Issue 25 §3 (the bench papercuts) and issue 27 §3 (comparing two configurations).
"""

from __future__ import annotations

import io
import os
import pty
import re
import select
import subprocess
import sys
from pathlib import Path

import pytest

from pathfinder.cli import main

SLOW_CRUISE = "[motion]\ncruise = 60\n"


def _bench(*args: str) -> list[str]:
    return [sys.executable, "-m", "pathfinder", "bench", *args]


def test_the_table_fits_in_100_columns_and_says_which_columns_are_medians_and_means(capsys):
    long_name = "tiny-3x2"
    assert main(["bench", long_name, "5x5-small", "--seeds", "1", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert max(len(line) for line in lines) <= 100
    legend = " ".join(lines)
    assert "medians over the runs: robot s" in legend
    assert "means over the runs: ret/sh" in legend
    assert "totals over the runs: fail" in legend
    assert "--wide" in legend


def test_wide_shows_every_column(capsys):
    assert main(["bench", "tiny-3x2", "--seeds", "1", "--jobs", "1", "--wide"]) == 0
    head = capsys.readouterr().out.splitlines()[0].split()
    for column in ("worst", "explore", "prove", "recov", "cut", "err", "speed"):
        assert column in head


def test_two_configs_in_one_table_with_a_delta(tmp_path, capsys):
    slow = tmp_path / "slow.toml"
    slow.write_text(SLOW_CRUISE)
    fast = tmp_path / "fast.toml"
    fast.write_text("")
    assert (
        main(
            [
                "bench",
                "5x5-small",
                "--seeds",
                "1",
                "--jobs",
                "1",
                "--config",
                str(fast),
                "--config",
                str(slow),
            ]
        )
        == 0
    )
    lines = capsys.readouterr().out.splitlines()
    head = lines[0]
    assert head.startswith("config") and "Δ s" in head
    col = head.index("Δ s") + len("Δ s")
    rows = {
        (line.split()[0], line.split()[1]): line
        for line in lines[2:]
        if line[:4] in ("fast", "slow")
    }
    # the reference row has no delta; the other one's is its median minus the reference's
    assert rows[("fast", "5x5-small")][col - 7 : col].strip() == ""
    delta = float(rows[("slow", "5x5-small")][col - 7 : col])
    fast_s = float(rows[("fast", "5x5-small")].split()[5])
    slow_s = float(rows[("slow", "5x5-small")].split()[5])
    assert delta == pytest.approx(slow_s - fast_s, abs=0.11) and delta > 0


def test_strategies_compared_get_a_delta_too(capsys):
    args = ["bench", "tiny-3x2", "--seeds", "1", "--jobs", "1", "--strategy", "proven,paper"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert out.startswith("strategy") and "Δ s" in out.splitlines()[0]


def test_help_shows_the_jobs_default_and_explains_max_sim_time(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    text = re.sub(r"\s+", " ", capsys.readouterr().out)
    assert f"--jobs JOBS parallel processes (default: one per CPU, {os.cpu_count()} here)" in text
    assert "--max-sim-time SECONDS give a run up after this much robot time" in text


def test_progress_into_a_file_is_lines_without_carriage_returns(tmp_path):
    err = tmp_path / "bench.log"
    with err.open("w") as stderr:
        code = subprocess.run(
            _bench("tiny-3x2", "--seeds", "2", "--jobs", "1"), stderr=stderr, stdout=subprocess.PIPE
        ).returncode
    assert code == 0
    text = err.read_text()
    assert "\r" not in text and "\x1b" not in text
    last = text.strip().splitlines()[-1]
    assert last.startswith("2/2 runs, elapsed 0:00:") and "ETA" in last


def test_plain_progress_lines_are_spaced_by_the_injected_clock():
    from pathfinder.progress import Progress

    now = [0.0]
    out = io.StringIO()
    with Progress(5, "runs", stream=out, clock=lambda: now[0], terminal=False) as p:
        for _ in range(5):
            now[0] += 4.0
            p.advance(status="best 12.0 s")
    lines = out.getvalue().splitlines()
    # 4, 8, 12, 16, 20 s: a line at 4 s, 16 s (12 s later) and the last one
    assert lines[0] == "1/5 runs, elapsed 0:00:04, ETA 0:00:16, best 12.0 s"
    assert len(lines) == 3 and lines[-1].startswith("5/5 runs, elapsed 0:00:20, ETA 0:00:00")


def test_progress_on_a_terminal_is_a_bar_with_elapsed_and_eta():
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        _bench("tiny-3x2", "--seeds", "2", "--jobs", "1"),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=slave,
    )
    os.close(slave)
    seen = b""
    while True:
        ready, _, _ = select.select([master], [], [], 60)
        if not ready:
            break
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the process closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    assert proc.wait(60) == 0
    os.close(master)
    text = seen.decode("utf-8", "replace")
    assert "━" in text  # rich's bar
    assert "2/2" in text and "elapsed" in text and "ETA" in text


def test_bench_report_is_written_and_names_html(tmp_path, capsys):
    report = tmp_path / "bench.html"
    assert main(["bench", "tiny-3x2", "--seeds", "1", "--jobs", "1", "--report", str(report)]) == 0
    html = report.read_text()
    assert html.startswith("<!doctype html>") and "<svg" in html and "tiny-3x2" in html
    assert main(["bench", "tiny-3x2", "--report", str(tmp_path / "bench.png")]) == 2
    assert "name it FILE.html" in capsys.readouterr().err


def test_a_failed_run_is_marked_in_the_report(tmp_path: Path):
    crash = tmp_path / "blind.toml"  # front walls never seen: the robot drives into them
    # (and the obstacle watch off, which would stop it short of a wall it cannot tell apart)
    crash.write_text(
        "[survey]\nfront_wall_cm = 1\nfront_free_cm = 2\n[obstacles]\nenabled = false\n"
    )
    report = tmp_path / "bench.html"
    main(
        [
            "bench",
            "tiny-3x2",
            "--seeds",
            "1",
            "--jobs",
            "1",
            "--max-sim-time",
            "120",
            "--config",
            str(crash),
            "--report",
            str(report),
        ]
    )
    html = report.read_text()
    assert 'class="fail"' in html and "collisions" in html and 'tr class="failed"' in html
