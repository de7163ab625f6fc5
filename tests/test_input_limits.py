"""Issue 11: every reader refuses a maze beyond 64 x 64 before allocating it; CLI input errors
exit 2 with a message (seeds, empty names, unreadable or oversized config files, token files)."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import pytest

from pathfinder.cli import main
from pathfinder.limits import MAX_MAZE_FILE_BYTES, MAX_MAZE_SIDE, TooLarge, read_capped
from pathfinder.maze.lab_xml import parse_lab
from pathfinder.maze.model import Maze, MazeError
from pathfinder.maze.text import parse_text

GRID = '<Grid><Position X="1" Y="1" Dir="0"/></Grid>'


def lab(width: str, height: str) -> str:
    return f'<Lab Width="{width}" Height="{height}"><Target X="1" Y="1" Radius="1"/></Lab>'


def open_text(width: int, height: int) -> str:
    """An open text maze with a closed boundary and the goal in the north-east cell."""
    wall = "o" + "---o" * width
    rows = [wall]
    for y in range(height):
        rows.append(
            "|"
            + "".join(
                (" G " if (x, y) == (width - 1, 0) else "   ") + ("|" if x == width - 1 else " ")
                for x in range(width)
            )
        )
        rows.append(wall if y == height - 1 else "o" + "   o" * width)
    return "\n".join(rows) + "\n"


def test_the_largest_maze_is_accepted_and_one_more_cell_is_not() -> None:
    assert parse_text(open_text(64, 64), source="m", name="m").width == MAX_MAZE_SIDE
    with pytest.raises(MazeError, match=r"65 x 2 cell maze is larger than the maximum of 64 x 64"):
        parse_text(open_text(65, 2), source="wide.txt", name="wide")
    with pytest.raises(MazeError, match=r"2 x 65 cell maze is larger"):
        parse_text(open_text(2, 65), source="tall.txt", name="tall")


@pytest.mark.parametrize("height", ["130", "2e5", "4e7", "1e308"])
def test_a_huge_lab_is_refused_before_anything_of_its_size_is_allocated(height: str) -> None:
    tracemalloc.start()
    try:
        with pytest.raises(MazeError, match="larger than the maximum of 64 x 64 cells"):
            parse_lab(lab("2", height), GRID, source="big.xml", grid_source="g", name="big")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 200_000  # bytes: the check runs before the row list of 2*height-1 entries


def test_an_error_never_echoes_a_long_attribute() -> None:
    with pytest.raises(MazeError) as info:
        parse_lab(lab("2", "9" * 5000), GRID, source="big.xml", grid_source="g", name="big")
    assert len(str(info.value)) < 300 and "5000 characters" in str(info.value)


def test_a_maze_built_in_code_has_the_same_maximum() -> None:
    with pytest.raises(MazeError, match="larger than the maximum"):
        Maze.from_walls(MAX_MAZE_SIDE + 1, 1, [])


def test_files_are_read_with_a_size_cap(tmp_path: Path) -> None:
    with pytest.raises(TooLarge):
        read_capped(Path("/dev/zero"), 1000)  # an endless device: a read of limit+1 bytes
    big = tmp_path / "big.txt"
    big.write_bytes(b"o" * 2000)
    with pytest.raises(TooLarge, match="2000 bytes"):
        read_capped(big, 1000)
    assert read_capped(big, 2000) == b"o" * 2000


def test_maze_from_dev_zero_is_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["maze", "/dev/zero"]) == 2
    assert f"larger than the maximum maze file of {MAX_MAZE_FILE_BYTES}" in capsys.readouterr().err


def test_oversized_lab_on_the_command_line_is_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "big.xml"
    path.write_text(lab("2", "1e308"))
    assert main(["maze", str(path)]) == 2
    assert "larger than the maximum of 64 x 64" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv", [["run", "--maze", ""], ["run", "--grid", "", "--maze", "lab-8x8.xml"]]
)
def test_empty_names_are_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert "empty" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "serve", "emulate"])
@pytest.mark.parametrize("seed", ["-1", "4294967296", "x"])
def test_bad_seeds_are_usage_errors(
    command: str, seed: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as info:
        main([command, "--seed", seed])
    assert info.value.code == 2
    assert "--seed" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("bin.toml", b"\xff\xfe\x00\x01", "not a text file"),
        ("deep.toml", b"a = " + b"[" * 100_000, "nested too deeply"),
        ("deep.json", b"[" * 100_000, "nested too deeply"),
        ("list.json", b"[1, 2]", "must be a JSON object"),
        ("big.toml", b"#" * (300 * 1024), "larger than the maximum configuration file"),
    ],
)
def test_unusable_config_files_are_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, content: bytes, message: str
) -> None:
    path = tmp_path / name
    path.write_bytes(content)
    assert main(["run", "--maze", "tiny-3x2", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_a_bom_prefixed_config_loads(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[motion]\ncruise = 40\n")
    assert main(["run", "--maze", "tiny-3x2", "--config", str(path), "--json"]) == 0


def test_make_token_where_no_directory_can_be_made_is_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    target = blocker / "sub" / "token.txt"
    assert main(["serve", "--token-file", str(target), "--make-token"]) == 2
    assert f"cannot create {target}" in capsys.readouterr().err
