from pathfinder.agent.gridmap import GridMap
from pathfinder.maze.files import load_builtin
from pathfinder.render import map_ascii, map_doc_ascii, map_svg, maze_ascii
from pathfinder.types import EdgeState, Heading, Pose


def test_paper_ascii_of_a_whole_maze():
    maze = load_builtin("tiny-3x2")
    assert maze_ascii(maze) == (" x x x\nxO-OxFx\n | | |\nxSxO-Ox\n x x x\n")


def test_ascii_shows_unknown_connections_of_known_fields():
    m = GridMap(2, 1, (0, 0))
    m.set_connection((0, 0), Heading.E, EdgeState.FREE)
    assert map_ascii(m) == " x x\nxS- x\n x x\n"  # the boundary is always known
    m.visit((1, 0))
    assert map_ascii(m) == " x x\nxS-Ox\n x x\n"
    big = GridMap(2, 2, (0, 0))
    assert map_ascii(big) == " x x\nx   x\n ?\nxS? x\n x x\n"
    for gmap, robot in ((m, (1, 0)), (big, None)):  # a replay draws it from the JSON document
        assert map_doc_ascii(gmap.to_json(), robot) == map_ascii(gmap, robot)


def test_svg_has_walls_robot_path_and_optional_truth():
    maze = load_builtin("tiny-3x2")
    m = GridMap(3, 2, maze.start)
    m.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED)
    svg = map_svg(m, pose=Pose(0.225, 0.225, 1.57), path=[(0, 0), (0, 1)])
    assert svg.startswith("<svg") and svg.rstrip().endswith("</svg>")
    assert 'class="robot"' in svg and 'class="path"' in svg and 'class="walls"' in svg
    assert 'class="truth"' not in svg
    assert 'class="truth"' in map_svg(m, truth=maze)
