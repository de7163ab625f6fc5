"""The micromouse text reader: coordinates, round trips, and every refusal."""

from __future__ import annotations

from pathlib import Path

import pytest

from pathfinder.maze.files import builtin_names, load_builtin, load_maze
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze, MazeError
from pathfinder.maze.text import parse_text
from pathfinder.types import Heading

BAD = Path(__file__).parent / "data" / "bad_mazes"

TINY = """\
o---o---o---o
|       | G |
o   o   o   o
| S |       |
o---o---o---o
"""


def parse(text: str, **kwargs: bool) -> Maze:
    return parse_text(text, source="test.txt", name="test", **kwargs)


def test_tiny_maze_follows_the_reference_coordinates() -> None:
    maze = parse(TINY)
    assert (maze.width, maze.height) == (3, 2)
    assert maze.start == (0, 0) and maze.heading is Heading.N
    assert maze.targets == ((2, 1),)
    assert maze.has_wall((0, 0), Heading.E) and maze.has_wall((1, 0), Heading.W)
    assert not maze.has_wall((0, 0), Heading.N)
    assert maze.has_wall((1, 1), Heading.E) and not maze.has_wall((2, 1), Heading.S)
    assert maze.open_neighbours((1, 0)) == ((1, 1), (2, 0))


def test_plus_posts_trimmed_lines_and_crlf_mean_the_same_maze() -> None:
    variant = "\r\n".join(line.replace("o", "+").rstrip() for line in TINY.splitlines())
    assert parse(variant + "\r\n\r\n") == parse(TINY)


def test_short_cell_line_means_no_walls_past_its_end() -> None:
    text = "o---o---o\n|       |\no   o   o\n|   |   |\no---o---o\n"
    maze = parse(text, require_target=False)
    assert not maze.has_wall((0, 1), Heading.E)
    assert maze.has_wall((0, 0), Heading.E)


def test_without_s_the_start_is_the_south_west_cell() -> None:
    maze = parse(TINY.replace("S", " "))
    assert maze.start == (0, 0)


def test_several_g_make_one_goal_area() -> None:
    maze = parse(TINY.replace("|       | G |", "| G   G | G |"))
    assert maze.targets == ((0, 1), (1, 1), (2, 1))


@pytest.mark.parametrize("name", [n for n in builtin_names() if not n.endswith(".xml")])
def test_builtin_text_maze_round_trips_through_text(name: str) -> None:
    maze = load_builtin(name)
    assert maze.targets, "every built-in maze has a goal"
    assert maze.distances_from([maze.start]).keys() >= set(maze.targets)
    again = parse_text(maze.to_text(), source="again", name=maze.name)
    assert again == maze


def test_text_written_by_to_text_is_the_file_itself(tmp_path: Path) -> None:
    for name in ("8x8-loops-a", "16x16-loops", "tiny-3x2"):
        maze = load_builtin(name)
        path = tmp_path / f"{name}.txt"
        path.write_text(maze.to_text())
        assert load_maze(path) == maze


@pytest.mark.parametrize(
    ("text", "start", "targets"),
    [("o---o\n| G |\no---o\n", (0, 0), ((0, 0),)), ("o---o\n| S |\no---o\n", (0, 0), ())],
)
def test_one_by_one_maze_round_trips(text: str, start: tuple[int, int], targets: tuple) -> None:
    maze = parse(text, require_target=False)
    assert (maze.width, maze.height, maze.start, maze.targets) == (1, 1, start, targets)
    assert maze.to_text() == text
    assert parse(maze.to_text(), require_target=False) == maze


def test_generated_64_by_64_round_trips_through_text() -> None:
    maze = generate_maze(64, 64, seed=7, loop_fraction=0.1, name="test")
    assert parse(maze.to_text()) == maze


def test_no_goal_is_refused_only_when_a_target_is_required() -> None:
    with pytest.raises(MazeError, match=r"no-goal\.txt: no goal cell"):
        load_maze(BAD / "no-goal.txt")
    maze = load_maze(BAD / "no-goal.txt", require_target=False)
    assert maze.targets == () and maze.start == (0, 0)


@pytest.mark.parametrize(
    ("file", "message"),
    [
        ("open-north.txt", r"line 1: the outer boundary is open on the north side of cell \(1, 1"),
        ("open-south.txt", r"line 5: the outer boundary is open on the south side of cell \(2, 0"),
        ("open-west.txt", r"line 4: the outer boundary is open on the west side of cell \(0, 0\)"),
        ("open-east.txt", r"line 2: the outer boundary is open on the east side of cell \(2, 1\)"),
        ("two-starts.txt", r"line 4: a second start 'S' at cell \(0, 0\) .*line 2"),
        ("truncated.txt", r"line 4: the file ends inside a row of cells; it looks truncated"),
        ("truncated-mid-line.txt", r"line 5: the line stops at column 10, before the post"),
        ("bad-character.txt", r"line 2, column 7: unexpected 'x' in a cell centre"),
        ("doubled-line.txt", r"line 4, column 1: unexpected 'o' .* missing or doubled"),
        ("half-wall.txt", r"line 3, columns 6-8: '-- ' is neither a wall"),
        ("misaligned-post.txt", r"line 3, column 9: expected a post"),
        ("bad-width.txt", r"line 1: the north wall line is 14 characters long"),
        ("too-long.txt", r"line 2: 17 characters, but line 1 makes the maze 3 cells wide"),
        ("empty.txt", r"the file is empty"),
    ],
)
def test_bad_text_file_names_file_line_and_problem(file: str, message: str) -> None:
    with pytest.raises(MazeError, match=message) as caught:
        load_maze(BAD / file)
    assert str(caught.value).startswith(str(BAD / file))


def test_one_line_file_is_called_truncated() -> None:
    with pytest.raises(MazeError, match=r"line 1: the file ends after 1 line"):
        parse("o---o\n")
