"""CiberRato lab XML: the same mazes as the text files, and every refusal."""

from __future__ import annotations

from pathlib import Path

import pytest

from pathfinder.maze.files import builtin_names, load_builtin, load_maze
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.lab_xml import parse_lab, to_lab_xml
from pathfinder.maze.model import Maze, MazeError
from pathfinder.types import Heading

BAD = Path(__file__).parent / "data" / "bad_mazes"
MAZES = Path(__file__).parent.parent / "pathfinder" / "mazes"
GOOD_GRID = BAD / "tiny-grid.xml"

TINY_LAB = """\
<Lab Name="tiny" Width="6" Height="4">
  <Target X="5" Y="3" Radius="1.0"/>
  <Row Pos="2" Pattern="     |      "/>
  <Row Pos="1" Pattern="            "/>
  <Row Pos="0" Pattern="  |         "/>
</Lab>
"""
TINY_GRID = '<Grid><Position X="1" Y="1" Dir="90"/></Grid>'


def write_lab(folder: Path, name: str, lab: str, grid: str | None) -> Path:
    path = folder / f"{name}.xml"
    path.write_text(lab)
    if grid is not None:
        (folder / f"{name}-grid.xml").write_text(grid)
    return path


def through_xml(maze: Maze, folder: Path) -> Maze:
    lab, grid = to_lab_xml(maze)
    return load_maze(write_lab(folder, maze.name, lab, grid), require_target=False)


def test_lab_8x8_xml_is_the_same_maze_as_its_text_version() -> None:
    xml = load_maze(MAZES / "lab-8x8.xml", MAZES / "lab-8x8-grid.xml")
    text = load_maze(MAZES / "lab-8x8.txt")
    assert xml == text
    assert xml.start == (0, 6) and xml.heading is Heading.N and xml.targets == ((6, 3),)


def test_reference_tiny_lab_equals_tiny_text(tmp_path: Path) -> None:
    maze = load_maze(write_lab(tmp_path, "tiny-3x2", TINY_LAB, TINY_GRID))
    assert maze == load_builtin("tiny-3x2")


def test_writer_reproduces_the_packaged_lab_files_byte_for_byte() -> None:
    lab, grid = to_lab_xml(load_builtin("lab-8x8"))
    assert lab == (MAZES / "lab-8x8.xml").read_text()
    assert grid == (MAZES / "lab-8x8-grid.xml").read_text()


@pytest.mark.parametrize("name", [n for n in builtin_names() if not n.endswith(".xml")])
def test_every_text_maze_round_trips_through_xml(name: str, tmp_path: Path) -> None:
    maze = load_builtin(name)
    assert through_xml(maze, tmp_path) == maze


@pytest.mark.parametrize("size", [(1, 1), (64, 64), (5, 1), (1, 7)])
def test_generated_sizes_round_trip_through_xml(size: tuple[int, int], tmp_path: Path) -> None:
    maze = generate_maze(*size, seed=3, loop_fraction=0.2)
    assert through_xml(maze, tmp_path) == maze


@pytest.mark.parametrize(
    ("degrees", "heading"),
    [
        ("0", Heading.E),
        ("90", Heading.N),
        ("180.0", Heading.W),
        ("-90", Heading.S),
        ("270", Heading.S),
        ("-180", Heading.W),
        ("450", Heading.N),
    ],
)
def test_grid_dir_is_degrees_counter_clockwise_from_east(degrees: str, heading: Heading) -> None:
    grid = f'<Grid><Position X="3.0" Y="1" Dir="{degrees}"/></Grid>'
    maze = parse_lab(TINY_LAB, grid, source="lab", grid_source="grid", name="t")
    assert maze.start == (1, 0) and maze.heading is heading


def test_heading_survives_a_round_trip(tmp_path: Path) -> None:
    for heading in Heading:
        maze = Maze.from_walls(2, 2, [], start=(1, 0), heading=heading, targets=[(0, 1)], name="h")
        assert through_xml(maze, tmp_path).heading is heading


def test_several_targets_and_beacons(tmp_path: Path) -> None:
    extra = '  <Target X="1.5" Y="2.9" Radius="1"/>\n  <Beacon X="5" Y="3" Height="4"/>\n'
    lab = TINY_LAB.replace("</Lab>", extra + "</Lab>")
    maze = load_maze(write_lab(tmp_path, "multi", lab, TINY_GRID))
    assert maze.targets == ((0, 1), (2, 1))


def test_first_position_of_a_multi_robot_grid_is_the_start() -> None:
    grid = '<Grid><Position X="3" Y="3" Dir="0"/><Position X="1" Y="1" Dir="90"/></Grid>'
    maze = parse_lab(TINY_LAB, grid, source="lab", grid_source="grid", name="t")
    assert maze.start == (1, 1) and maze.heading is Heading.E


@pytest.mark.parametrize(
    ("file", "message"),
    [
        ("malformed.xml", r"line 6, column 3: malformed XML: mismatched tag"),
        ("wall-polygon.xml", r"line 6, <Wall>: free-form <Wall> polygons are not a grid maze"),
        ("bad-pos.xml", r'line 4, <Row Pos="one">: Pos is not a number'),
        ("pos-out-of-range.xml", r'line 4, <Row Pos="3">: Pos must be 0 … 2'),
        ("duplicate-pos.xml", r'line 4, <Row Pos="2">: a second row with this Pos .*line 3'),
        ("missing-row.xml", r'line 1, <Lab>: no <Row Pos="1">'),
        ("no-target.xml", r"line 1, <Lab>: no <Target>"),
        ("wall-off-column.xml", r"line 5, <Row Pos=\"0\">: '\|' at column 2 .* east side"),
        ("dash-in-cell-row.xml", r"line 5, <Row Pos=\"0\">: '-' at column 6 .* row of cells"),
        ("half-wall.xml", r"line 4, <Row Pos=\"1\">: '-' at column 2 .* half a wall"),
        ("bar-in-wall-row.xml", r"line 4, <Row Pos=\"1\">: '\|' at column 4"),
        ("too-wide-pattern.xml", r"line 5, <Row Pos=\"0\">: '\|' at column 13 .* beyond"),
        ("odd-width.xml", r'line 1, <Lab Width="7">: Width must be a multiple of 2'),
        ("missing-attribute.xml", r"line 2, <Target>: missing attribute Y"),
        ("target-outside.xml", r'line 2, <Target X="7" Y="3">: the point lies outside'),
        ("not-a-lab.xml", r"line 1, <Maze>: a CiberRato lab's root element is <Lab>"),
        ("unknown-element.xml", r"line 6, <Robot>: unexpected element"),
        ("tiny-grid.xml", r"line 1, <Grid>: this is a grid file, not a lab"),
    ],
)
def test_bad_lab_names_file_line_and_element(file: str, message: str) -> None:
    with pytest.raises(MazeError, match=message) as caught:
        load_maze(BAD / file, GOOD_GRID)
    assert str(caught.value).startswith(str(BAD / file))


@pytest.mark.parametrize(
    ("file", "message"),
    [
        ("grid-dir-45.xml", r'line 2, <Position Dir="45">: Dir must be a multiple of 90'),
        ("grid-outside.xml", r'line 2, <Position X="1" Y="9">: the point lies outside'),
        ("grid-empty.xml", r"line 1, <Grid>: no <Position>"),
    ],
)
def test_bad_grid_names_the_grid_file(file: str, message: str) -> None:
    with pytest.raises(MazeError, match=message) as caught:
        load_maze(BAD / "no-grid.xml", BAD / file)
    assert str(caught.value).startswith(str(BAD / file))


def test_missing_grid_names_the_expected_sibling() -> None:
    with pytest.raises(MazeError) as caught:
        load_maze(BAD / "no-grid.xml")
    assert f"missing grid file: looked for {BAD / 'no-grid-grid.xml'};" in str(caught.value)
    assert str(caught.value).startswith(str(BAD / "no-grid.xml"))


def test_lab_without_target_can_still_be_shown() -> None:
    maze = load_maze(BAD / "no-target.xml", GOOD_GRID, require_target=False)
    assert maze.targets == () and maze.width == 3
