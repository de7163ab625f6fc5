"""Finding mazes: built-in names, paths, format sniffing and file-system errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pathfinder.maze.files import (
    DEFAULT_MAZE,
    builtin_names,
    grid_name,
    load_builtin,
    load_maze,
    resolve_grid,
    resolve_maze,
)
from pathfinder.maze.model import MazeError

MAZES = Path(__file__).parent.parent / "pathfinder" / "mazes"


def test_builtin_names_cover_every_packaged_maze() -> None:
    names = builtin_names()
    stems = {p.stem for p in MAZES.glob("*.txt")}
    assert set(names) == stems | {"lab-8x8.xml"}
    assert names == sorted(names) and DEFAULT_MAZE in names


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_maze_loads_with_its_stem_as_name(name: str) -> None:
    maze = load_builtin(name)
    assert maze.name == Path(name).stem
    assert maze.shortest_return_length() is not None


def test_builtin_name_may_carry_txt_extension() -> None:
    assert load_builtin("tiny-3x2.txt") == load_builtin("tiny-3x2")


def test_xml_builtin_is_the_same_maze_as_its_text_twin() -> None:
    assert load_builtin("lab-8x8.xml") == load_builtin("lab-8x8")


def test_resolve_without_spec_gives_the_default_maze() -> None:
    assert resolve_maze(None) == load_builtin(DEFAULT_MAZE)


def test_unknown_name_lists_the_builtin_names() -> None:
    with pytest.raises(MazeError, match="no-such-maze: no such file, and not a built-in") as c:
        resolve_maze("no-such-maze")
    assert "8x8-loops-a" in str(c.value) and "lab-8x8.xml" in str(c.value)
    with pytest.raises(MazeError, match="'nope' is not a built-in maze; the built-in mazes are"):
        load_builtin("nope")


def test_existing_path_wins_over_builtin_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    Path("tiny-3x2.txt").write_text(load_builtin("5x5-small").to_text())
    assert resolve_maze("tiny-3x2.txt").width == 5
    assert resolve_maze("tiny-3x2").width == 3


def test_format_is_sniffed_from_content(tmp_path: Path) -> None:
    lab = tmp_path / "lab.maze"
    shutil.copy(MAZES / "lab-8x8.xml", lab)
    maze = load_maze(lab, MAZES / "lab-8x8-grid.xml")
    assert maze.start == (0, 6) and maze.name == "lab"


def test_sibling_grid_is_found_automatically(tmp_path: Path) -> None:
    shutil.copy(MAZES / "lab-8x8.xml", tmp_path / "lab-8x8.xml")
    shutil.copy(MAZES / "lab-8x8-grid.xml", tmp_path / "lab-8x8-grid.xml")
    assert load_maze(tmp_path / "lab-8x8.xml") == load_builtin("lab-8x8")


def test_the_grid_a_maze_was_read_with_can_be_found_again(tmp_path: Path) -> None:
    builtin = resolve_grid("lab-8x8.xml")
    assert builtin is not None and builtin.name == "lab-8x8-grid.xml"
    assert builtin.read_text(encoding="utf-8") == (MAZES / "lab-8x8-grid.xml").read_text()
    shutil.copy(MAZES / "lab-8x8.xml", tmp_path / "a.xml")
    assert resolve_grid(tmp_path / "a.xml") is None  # no sibling: the maze has its own start
    shutil.copy(MAZES / "lab-8x8-grid.xml", tmp_path / "a-grid.xml")
    assert resolve_grid(tmp_path / "a.xml") == tmp_path / "a-grid.xml"
    assert resolve_grid(tmp_path / "a.xml", tmp_path / "other.xml") == tmp_path / "other.xml"
    assert resolve_grid("8x8-loops-a") is None and resolve_grid("no-such-maze") is None


def test_grid_name_convention() -> None:
    assert grid_name("lab-8x8.xml") == "lab-8x8-grid.xml"
    assert grid_name("C1.XML") == "C1-grid.xml"


def test_missing_file_and_directory_are_maze_errors(tmp_path: Path) -> None:
    with pytest.raises(MazeError, match=r"absent\.txt: no such file"):
        load_maze(tmp_path / "absent.txt")
    with pytest.raises(MazeError, match="cannot read the file"):
        load_maze(tmp_path)
    with pytest.raises(MazeError, match=r"no-grid\.xml: no such file"):
        load_maze(MAZES / "lab-8x8.xml", tmp_path / "no-grid.xml")


def test_binary_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "photo.txt"
    path.write_bytes(b"o---o\n\xff\xfe\n")
    with pytest.raises(MazeError, match=r"photo\.txt: not a text file \(byte 6"):
        load_maze(path)


def test_grid_with_a_text_maze_is_refused() -> None:
    with pytest.raises(MazeError, match="only goes with a CiberRato lab XML file"):
        load_maze(MAZES / "tiny-3x2.txt", MAZES / "lab-8x8-grid.xml")


def test_a_run_needs_a_target_other_than_the_start(tmp_path) -> None:
    from pathfinder.maze.files import load_maze

    path = tmp_path / "only-start.txt"
    path.write_text("o---o---o\n| G     |\no---o---o\n")
    with pytest.raises(MazeError, match="only the start cell"):
        load_maze(path)
    assert load_maze(path, require_target=False).targets == ((0, 0),)  # still viewable
