"""A wall read only while another robot was near is not a wall in the map.

The last stop's real-simulator phantom walls (pathFinderDefault_lab, 5 robots, CycleTime
10 and 50) were both such sides: robot 2 drove south into (5, 3) with robot 3 turning on
the spot 0.44 units past the line X = 12, its edge on the line, and read it 8.3-10.2 cm,
just as the wall would read; robot 4 stopped in (5, 4) with robot 2 standing 0.3 units
across the line X = 10 and read it 4.3-5.4 cm.  Both were written *doubted* (an obstacle
had been seen near), neither was ever looked at again (the line lay between a visited
cell and one never visited, off every route, and the return was the shortest there can
be without it), and the map reported both as walls to the end.
"""

from agent_helpers import GEOMETRY

from pathfinder.agent.config import AgentConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.survey import Surveyor
from pathfinder.maze.model import Maze
from pathfinder.types import EdgeState, Heading


def _doubted_line() -> GridMap:
    """(0, 0) E of a 3 x 1 map: a wall read while company was near, doubted since 4 s."""
    gmap = GridMap(3, 1, (0, 0))
    gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 3)
    gmap.doubt((0, 0), Heading.E, since=4.0)
    return gmap


OPEN_LAB = Maze.from_walls(3, 1, [], start=(0, 0), heading=Heading.E, targets=[(2, 0)])


def test_a_doubted_wall_is_undecided_in_the_map_it_reports() -> None:
    gmap = _doubted_line()
    assert gmap.cell_json((0, 0))["E"] == "undefined"
    assert gmap.cell_json((1, 0))["W"] == "undefined"
    assert gmap.cell_json((0, 0))["doubted"] == ["E"]  # drawn as doubted, not as a wall
    assert gmap.cell_json((1, 0))["doubted"] == ["W"]
    assert not [e for e in gmap.errors_against(OPEN_LAB) if "a wall where" in e]


def test_a_doubted_wall_still_keeps_driving_off_it() -> None:
    gmap = _doubted_line()
    assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED
    assert gmap.known((0, 0), Heading.E) is EdgeState.UNDEFINED
    assert not gmap.passable((0, 0), Heading.E)  # driving: as the wall it reads
    assert gmap.passable((0, 0), Heading.E, optimistic=True)  # a proof: possibly open


def test_confirmed_by_a_look_with_nothing_near_it_is_a_wall() -> None:
    gmap = _doubted_line()
    assert gmap.confirm((0, 0), Heading.E)
    assert gmap.cell_json((0, 0))["E"] == "occupied"
    assert gmap.cell_json((1, 0))["W"] == "occupied"
    errors = gmap.errors_against(OPEN_LAB)
    assert errors == ["(0, 0) E: a wall where there is none"], errors


def test_alone_nothing_changes() -> None:
    # Alone nothing is ever doubted: a wall read is a wall in the map.
    gmap = GridMap(3, 1, (0, 0))
    gmap.set_connection((0, 0), Heading.E, EdgeState.OCCUPIED, 3)
    assert gmap.known((0, 0), Heading.E) is EdgeState.OCCUPIED
    assert gmap.cell_json((0, 0))["E"] == "occupied"


class TestAWallReadBeforeSomethingIsSeenThereIsDoubted:
    """``obstacles.doubt_after_s``: a robot standing just across a line reads exactly like
    its wall, and is seen as something only once it moves.  Our emulator, the default lab
    with five robots, seed 1: robot 4 glanced at (6, 5) E at 45.35 s with robot 2 standing
    0.16 units across that line, its face where the wall's would be; robot 2 then drove
    through the line after robot 4 and was seen in that cell from 47.85 s, 2.5 s later
    (past ``suspect_s``, when a wall read is only taken back).  Confirmed by no look, the
    wall was in robot 4's map to the end."""

    def _wall_then_seen(self, after_s: float, seen_dt: float, seen_cells: float = 0.0):  # type: ignore[no-untyped-def]
        config = AgentConfig()
        obstacles = config.obstacles.model_copy(update={"doubt_after_s": after_s})
        gmap = GridMap(4, 1, (0, 0))
        surveyor = Surveyor(
            config.survey,
            GEOMETRY,
            config.robot.ir_sensors,
            (config.ir.min_range_cm, config.filter.ir_max_cm),
            obstacles,
        )
        surveyor.now = 3.0
        assert surveyor._front_look(gmap, (0, 0), Heading.E, 11.0, 11.5)  # alone: a wall
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED
        assert not gmap.doubted((0, 0), Heading.E)
        surveyor.now = 3.0 + seen_dt
        x, y = GEOMETRY.centre((int(seen_cells), 0))
        surveyor.obstacle_seen(gmap, [(x, y)])  # something seen, lasting, in that cell
        return gmap

    def test_seen_near_its_line_a_little_later_the_wall_is_doubted(self) -> None:
        gmap = self._wall_then_seen(after_s=5.0, seen_dt=2.5)
        assert gmap.doubted((0, 0), Heading.E)
        assert gmap.connection((0, 0), Heading.E) is EdgeState.OCCUPIED  # driving: a wall
        assert gmap.known((0, 0), Heading.E) is EdgeState.UNDEFINED  # the map: undecided
        assert gmap.cell_json((1, 0))["doubted"] == ["W"]

    def test_off_it_stays_a_wall(self) -> None:
        gmap = self._wall_then_seen(after_s=0.0, seen_dt=2.5)
        assert not gmap.doubted((0, 0), Heading.E)

    def test_seen_long_after_or_far_away_it_stays_a_wall(self) -> None:
        assert not self._wall_then_seen(after_s=5.0, seen_dt=6.0).doubted((0, 0), Heading.E)
        assert not self._wall_then_seen(after_s=5.0, seen_dt=2.5, seen_cells=3).doubted(
            (0, 0), Heading.E
        )
