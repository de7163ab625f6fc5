from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.planner import (
    frontier,
    look_turns,
    nearest_unexplored,
    path_between,
    path_home,
    prove_route,
    shortest_path,
)
from pathfinder.maze.files import load_builtin
from pathfinder.maze.model import Maze
from pathfinder.types import EdgeState, Heading

F, OCC = EdgeState.FREE, EdgeState.OCCUPIED


def known(maze: Maze) -> GridMap:
    """A map that knows the whole maze."""
    m = GridMap(maze.width, maze.height, maze.start)
    for cell in maze.cells():
        m.visit(cell)
        for side in Heading:
            m.set_connection(cell, side, OCC if maze.has_wall(cell, side) else F, 3)
    return m


def test_path_home_is_the_shortest_known():
    maze = load_builtin("8x8-loops-a")
    m = known(maze)
    (target,) = maze.targets
    route = path_home(m, target)
    assert route is not None
    assert route.cells[0] == target and route.cells[-1] == maze.start
    assert route.moves == maze.shortest_return_length() == 26
    for a, b in zip(route.cells, route.cells[1:], strict=False):
        assert not maze.has_wall(a, Heading.between(a, b))


def test_turns_break_ties_between_equal_routes():
    # open 3x3: from (0,0) to (2,2) every monotone route has 4 moves; the straightest has 1 turn
    m = GridMap(3, 3, (0, 0))
    for cell in m.cells():
        for side in Heading:
            if m.contains(side.step(cell)):
                m.set_connection(cell, side, F)
    route = path_between(m, (0, 0), (2, 2), heading=Heading.N)
    assert route is not None and route.moves == 4 and route.turns == 1
    assert route.cells[:3] == ((0, 0), (0, 1), (0, 2))  # straight on first: it faces north


def test_turn_cost_can_buy_a_longer_straighter_route():
    m = GridMap(3, 3, (0, 0))
    zigzag = [((0, 0), Heading.E), ((1, 0), Heading.N), ((1, 1), Heading.E), ((2, 1), Heading.N)]
    for cell, side in zigzag:
        m.set_connection(cell, side, F)
    for cell, side in [
        ((0, 0), Heading.N),
        ((0, 1), Heading.N),
        ((0, 2), Heading.E),
        ((1, 2), Heading.E),
    ]:
        m.set_connection(cell, side, F)
    plain = path_between(m, (0, 0), (2, 2), heading=Heading.E)
    assert plain is not None and plain.moves == 4
    straighter = path_between(m, (0, 0), (2, 2), heading=Heading.N, turn_cost=1.5)
    assert straighter is not None and straighter.turns == 1


def test_optimistic_path_counts_unknown_as_open():
    m = GridMap(3, 1, (0, 0))
    assert path_between(m, (0, 0), (2, 0)) is None
    route = path_between(m, (0, 0), (2, 0), optimistic=True)
    assert route is not None and route.moves == 2


def test_proof_needs_unknowns_to_be_no_shortcut():
    m = GridMap(2, 2, (0, 0))
    # known detour (0,0)→(0,1)→(1,1)→(1,0); the direct (0,0)–(1,0) is unknown
    m.set_connection((0, 0), Heading.N, F)
    m.set_connection((0, 1), Heading.E, F)
    m.set_connection((1, 1), Heading.S, F)
    proof = prove_route(m, [(1, 0)])
    assert proof.known is not None and proof.known.moves == 3
    assert proof.optimistic is not None and proof.optimistic.moves == 1
    assert not proof.proven
    m.set_connection((0, 0), Heading.E, OCC)
    assert prove_route(m, [(1, 0)]).proven


def test_nearest_unexplored_field():
    m = GridMap(4, 1, (0, 0))
    m.set_connection((0, 0), Heading.E, F)
    m.visit((1, 0))
    m.set_connection((1, 0), Heading.E, F)
    m.visit((2, 0))
    m.set_connection((0, 0), Heading.N, OCC)
    m.set_connection((1, 0), Heading.N, OCC)
    route = nearest_unexplored(m, (0, 0))
    assert route is not None and route.cells[-1] == (2, 0)  # (2,0) still has its east side unknown


def test_a_frontier_that_needs_a_turn_to_look_costs_that_turn():
    m = GridMap(4, 2, (0, 0))
    m.set_connection((0, 0), Heading.N, OCC)
    m.set_connection((0, 0), Heading.E, F)
    m.visit((1, 0))
    m.set_connection((1, 0), Heading.E, F)  # (2, 0) never visited, seen open from (1, 0)
    # (1, 0)'s north side is still unknown: a stop there and a quarter turn to look at it
    plain = shortest_path(m, [(0, 0)], frontier(m), heading=Heading.E, turn_cost=1.5)
    assert plain is not None and plain.cells[-1] == (1, 0)
    looked = shortest_path(
        m,
        [(0, 0)],
        frontier(m),
        heading=Heading.E,
        turn_cost=1.5,
        goal_cost=look_turns(m, 1.5),
    )
    # one cell further, straight on, entered on the move: nearer in time
    assert looked is not None and looked.cells == ((0, 0), (1, 0), (2, 0))
