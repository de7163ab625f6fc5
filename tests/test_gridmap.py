from pathfinder.agent.gridmap import GridMap
from pathfinder.maze.files import load_builtin
from pathfinder.types import EdgeState, Heading

F, U, OCC = EdgeState.FREE, EdgeState.UNDEFINED, EdgeState.OCCUPIED


def test_new_map_knows_only_the_boundary_and_the_start():
    m = GridMap(3, 2, (0, 0))
    assert m.cell_state((0, 0)) is F
    assert m.cell_state((1, 1)) is U
    assert m.connection((0, 0), Heading.S) is OCC
    assert m.connection((0, 0), Heading.W) is OCC
    assert m.connection((2, 1), Heading.E) is OCC
    assert m.connection((0, 0), Heading.N) is U
    assert m.undefined_sides((0, 0)) == [Heading.N, Heading.E]


def test_a_connection_is_shared_by_both_cells():
    m = GridMap(3, 2, (0, 0))
    assert m.set_connection((0, 0), Heading.E, OCC)
    assert m.connection((1, 0), Heading.W) is OCC
    assert not m.set_connection((1, 0), Heading.W, OCC)  # the same fact again changes nothing


def test_a_glance_never_undoes_a_careful_look():
    m = GridMap(3, 2, (0, 0))
    v = m.version
    m.set_connection((0, 0), Heading.N, F, confidence=3)
    assert not m.set_connection((0, 0), Heading.N, OCC, confidence=1)
    assert m.connection((0, 0), Heading.N) is F
    assert m.set_connection((0, 0), Heading.N, OCC, confidence=3)
    assert m.version == v + 2


def test_the_boundary_cannot_be_opened():
    m = GridMap(2, 2, (0, 0))
    assert not m.set_connection((0, 0), Heading.S, F, confidence=3)
    assert m.connection((0, 0), Heading.S) is OCC


def test_errors_against_the_truth():
    maze = load_builtin("tiny-3x2")
    m = GridMap(3, 2, maze.start)
    assert m.errors_against(maze) == []
    m.set_connection((0, 0), Heading.E, F)  # there is a wall there
    m.set_connection((0, 0), Heading.N, OCC)  # there is none there
    errors = m.errors_against(maze)
    assert len(errors) == 2
    assert any("opening where there is a wall" in e for e in errors)
    assert any("wall where there is none" in e for e in errors)


def test_json_lists_every_cell_with_all_four_sides():
    m = GridMap(2, 1, (0, 0))
    m.mark_target((1, 0))
    doc = m.to_json()
    assert doc["width"] == 2 and doc["targets"] == [[1, 0]] and doc["start"] == [0, 0]
    assert doc["cells"][0] == {
        "x": 0,
        "y": 0,
        "state": "free",
        "N": "occupied",
        "E": "undefined",
        "S": "occupied",
        "W": "occupied",
    }
