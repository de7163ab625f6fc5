"""``pathfinder maze`` as a user runs it: output, JSON, listing and error exits."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pathfinder.cli import main
from pathfinder.maze.files import builtin_names, load_builtin

BAD = Path(__file__).parent / "data" / "bad_mazes"
MAZES = Path(__file__).parent.parent / "pathfinder" / "mazes"

TINY_MAP = """\
tiny-3x2: 3 x 2 cells, start (0, 0) facing N, target (2, 1)
 x x x
xO-OxFx
 | | |
xSxO-Ox
 x x x
"""


def test_shows_the_paper_style_map(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["maze", "tiny-3x2"]) == 0
    assert capsys.readouterr().out == TINY_MAP


def test_a_path_prints_like_its_builtin_name(capsys: pytest.CaptureFixture[str]) -> None:
    main(["maze", str(MAZES / "tiny-3x2.txt")])
    assert capsys.readouterr().out == TINY_MAP


def test_json_is_the_maze_model(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["maze", "lab-8x8.xml", "--json"]) == 0
    out = capsys.readouterr().out
    assert out == json.dumps(load_builtin("lab-8x8").to_json()) + "\n"
    doc = json.loads(out)
    assert doc["start"] == [0, 6] and doc["heading"] == "N" and doc["targets"] == [[6, 3]]
    cell = next(c for c in doc["cells"] if (c["x"], c["y"]) == (0, 6))
    assert cell == {"x": 0, "y": 6, "N": "free", "E": "free", "S": "free", "W": "occupied"}


def test_without_file_shows_the_default_maze(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["maze"]) == 0
    assert capsys.readouterr().out.startswith("8x8-loops-a: 8 x 8 cells")


def test_maze_without_target_is_shown(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["maze", str(BAD / "no-goal.txt")]) == 0
    out = capsys.readouterr().out
    assert "no target (a run needs one)" in out and "F" not in out


def test_explicit_grid_moves_the_start(capsys: pytest.CaptureFixture[str]) -> None:
    grid = BAD / "tiny-grid.xml"  # X=1 Y=1: cell (0, 0) of any lab
    assert main(["maze", str(MAZES / "lab-8x8.xml"), "--grid", str(grid), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["start"] == [0, 0]


def test_list_prints_builtin_names(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["maze", "--list"]) == 0
    assert capsys.readouterr().out.splitlines() == builtin_names()
    assert main(["maze", "--list", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == builtin_names()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["maze", str(BAD / "open-west.txt")], "line 4: the outer boundary is open on the west"),
        (["maze", str(BAD / "wall-polygon.xml")], "line 6, <Wall>: free-form"),
        (["maze", str(BAD / "no-grid.xml")], "missing grid file"),
        (["maze", "does-not-exist.txt"], "does-not-exist.txt: no such file"),
    ],
)
def test_errors_exit_2_with_one_line(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("pathfinder: error: ") and message in captured.err
    assert len(captured.err.splitlines()) == 1


def test_error_exit_from_a_real_process() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "pathfinder", "maze", str(BAD / "two-starts.txt")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert result.stderr.startswith(f"pathfinder: error: {BAD / 'two-starts.txt'}, line 4:")
    assert "Traceback" not in result.stderr and result.stdout == ""
