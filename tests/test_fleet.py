"""The fleet channel: CiberRato's Say relayed by distance, PF1 messages, frames aligned."""

from __future__ import annotations

import asyncio
import functools
import re

import pytest
from agent_helpers import perception

from pathfinder.agent.config import AgentConfig, FleetConfig
from pathfinder.agent.fleet import Fleet, Said, decode, encode
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.survey import Surveyor
from pathfinder.arena import Arena
from pathfinder.ciberrato.config import EmulatorConfig
from pathfinder.ciberrato.emulator import Emulator, Robot, StartPose
from pathfinder.ciberrato.physics import Body
from pathfinder.ciberrato.protocol import Actions, parse_actions, parse_measures
from pathfinder.ciberrato.scoring import Scorer
from pathfinder.config import ArenaConfig
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze
from pathfinder.types import Cell, EdgeState, Heading, Pose

ON = FleetConfig(enabled=True)
GEOMETRY = ArenaConfig()
C = GEOMETRY.cell_m


class _Wire:
    """A robot's socket in the emulator: keeps what was sent to it."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []
        self.unreachable = False

    def send(self, data: bytes, _addr: object) -> None:
        self.sent.append(data)


def _heard(wire: _Wire) -> tuple[tuple[int, str], ...]:
    return parse_measures(wire.sent[-1]).messages


def test_the_emulator_relays_a_say_to_robots_within_8_units_for_one_cycle() -> None:
    maze = generate_maze(8, 2, seed=1, start=(0, 0), target=(7, 1))
    xs = (1.0, 8.0, 10.0)  # robot 2 is 7 units from robot 1, robot 3 is 9
    poses = [StartPose(x, 1.0, 0.0) for x in xs]
    emulator = Emulator(maze, EmulatorConfig(port=0), poses=poses)
    wires = []
    for k, pose in enumerate(poses, start=1):
        wire = _Wire()
        wires.append(wire)
        robot = Robot(k, f"r{k}", [0.0] * 4, Body(pose.x, pose.y, 0.0), Scorer(), ("x", 0))
        robot.socket = wire  # type: ignore[assignment]
        emulator.robots[k] = robot
    emulator._on_actions(emulator.robots[1], Actions(0.0, 0.0, say="first").encode())
    emulator._on_actions(emulator.robots[1], Actions(0.0, 0.0, say="PF1 hello").encode())
    emulator.step()
    # the last Say of the cycle, to every robot within 8 units, the speaker included
    assert [_heard(w) for w in wires] == [((1, "PF1 hello"),), ((1, "PF1 hello"),), ()]
    emulator.step()
    assert [_heard(w) for w in wires] == [(), (), ()]  # a Say lasts one cycle


def test_a_say_goes_out_in_cdata_and_an_unsayable_one_is_refused() -> None:
    assert parse_actions(Actions(1.0, 1.0, say="PF1 <&>").encode()).say == "PF1 <&>"
    for bad in ("x" * 101, "a]]>b", "caf\u00e9"):
        with pytest.raises(ValueError):
            Actions(say=bad)


def test_a_garbled_message_is_dropped_and_counted_and_the_measures_kept() -> None:
    data = (
        b'<Measures Time="7"><Sensors Compass="0"><IRSensor Id="0" Value="1.5"/>'
        b'<Message From="x"><![CDATA[PF1 E 1 1 0 0 0]]></Message>'
        b'<Message From="2"><![CDATA[PF1 E 10 20 0 0 0]]></Message></Sensors>'
        b'<Leds EndLed="Off" ReturningLed="Off" VisitingLed="Off"/>'
        b'<Buttons Start="On" Stop="Off"/></Measures>'
    )
    m = parse_measures(data)
    assert m.time == 7 and m.ir[0] == 1.5
    assert m.messages == ((2, "PF1 E 10 20 0 0 0"),) and m.bad_messages == 1
    arena = Arena.start_frame(5, 5, Heading.E, GEOMETRY)
    fleet = Fleet(ON, arena, own_id=1)
    gmap = GridMap.for_arena(arena)
    here = Pose(*GEOMETRY.centre(arena.start), 0.0)
    heard = ((2, "PF1 E 10 20"), (3, "hello"), (4, "PF1 E 9 9 0 7 7"), (5, "PF1 N 9 9 0 0 0"))
    fleet.listen(heard, 0.0, here, gmap)
    assert (fleet.garbled, fleet.foreign, fleet.peers) == (3, 1, {})  # a cell not at its pose
    fleet.listen(((1, "PF1 E 9 9 0 0 0"),), 0.0, here, gmap)
    assert fleet.peers == {}  # our own words, relayed back
    fleet.listen(((2, "PF1 E 9 9 0 0 0"),), 0.0, here, gmap)
    assert fleet.company() and set(fleet.peers) == {2}


def test_a_message_round_trips_and_fits_a_say() -> None:
    said = Said(
        Heading.E,
        -50,
        20,
        -90,
        (-3, 1),
        ((((0, 0), Heading.N), True), (((-2, 5), Heading.E), False)),
    )
    text = encode(said)
    assert len(text) <= 100 and decode(text, C) == said


# -- frames ------------------------------------------------------------------------------

# A few walls of a 5 x 5 arena, by report cell (relative to robot A's start), as A saw them.
WALLS: tuple[tuple[Cell, Heading], ...] = (
    ((0, 0), Heading.N),
    ((1, 0), Heading.E),
    ((1, 1), Heading.N),
    ((-1, 2), Heading.E),
    ((2, -1), Heading.N),
    ((0, 2), Heading.N),
    ((2, 1), Heading.E),
)
OPENS: tuple[tuple[Cell, Heading], ...] = (
    ((0, 1), Heading.E),
    ((1, 0), Heading.N),
    ((0, -1), Heading.N),
    ((-1, 0), Heading.E),
    ((-1, -1), Heading.N),
    ((2, 0), Heading.N),
    ((1, 2), Heading.E),
)
SIDES = tuple((w, True) for w in WALLS) + tuple((o, False) for o in OPENS)
B_START = (2, 1)  # robot B starts two cells east and one north of A: offset (2, 1)


def _our_map(arena: Arena) -> GridMap:
    gmap = GridMap.for_arena(arena)
    s = arena.start
    for ((x, y), side), wall in SIDES:
        state = EdgeState.OCCUPIED if wall else EdgeState.FREE
        gmap.set_connection((x + s[0], y + s[1]), side, state, 3)
    return gmap


def _b_says(sides, x_cells: float = 0.5, y_cells: float = 0.5) -> str:
    """Robot B's message: its pose and sides in its own frame (its start is its (0, 0))."""
    own = tuple((((x - B_START[0], y - B_START[1]), side), w) for ((x, y), side), w in sides)
    cell = (int(x_cells // 1), int(y_cells // 1))
    return encode(Said(Heading.E, round(x_cells * C * 100), round(y_cells * C * 100), 0, cell, own))


def _listening(gmap: GridMap, arena: Arena, texts: list[str], fleet: Fleet) -> Fleet:
    here = Pose(*GEOMETRY.centre(arena.start), 0.0)
    for k, text in enumerate(texts):
        fleet.listen(((2, text),), k * 1.0, here, gmap)
    return fleet


def test_a_speakers_frame_offset_is_learnt_from_its_walls_and_hearings() -> None:
    arena = Arena.start_frame(5, 5, Heading.E, GEOMETRY)
    gmap = _our_map(arena)
    fleet = Fleet(ON, arena, own_id=1)
    _listening(gmap, arena, [_b_says(SIDES[:6]), _b_says(SIDES[6:])], fleet)
    assert fleet.peers[2].offset == B_START
    assert any("moved by (2, 1)" in line for line in fleet.news)
    # B stands at its (0.5, 0.5): our (2.5, 1.5), in the internal frame
    s = arena.start
    assert fleet.bodies() == [pytest.approx(((2.5 + s[0]) * C, (1.5 + s[1]) * C), abs=0.01)]


def test_too_few_walls_or_a_contradiction_place_nobody() -> None:
    arena = Arena.start_frame(5, 5, Heading.E, GEOMETRY)
    gmap = _our_map(arena)
    few = _listening(
        gmap, arena, [_b_says(SIDES[:5]), _b_says(SIDES[5:10])], Fleet(ON, arena, own_id=1)
    )
    assert few.peers[2].offset is None  # ten sides agree: fewer than align_sides
    # Two of B's walls are open on our map at that offset: no offset, never a wrong one.
    s = arena.start
    for (x, y), side in WALLS[:2]:
        gmap.set_connection((x + s[0], y + s[1]), side, EdgeState.FREE, 5)
    wrong = _listening(gmap, arena, [_b_says(SIDES[:6]), _b_says(SIDES[6:])], Fleet(ON, arena))
    assert wrong.peers[2].offset is None


def test_a_robot_standing_where_a_wall_would_read_is_no_wall_with_the_channel_on() -> None:
    # We stand at our start facing east; robot B stands just beyond our east side, where
    # a wall would be read (a robot waiting in the doorway).  The look from the centre
    # reads 11.5 cm: off, that is a wall; on, B said where it is, and it is no wall.
    arena = Arena.start_frame(5, 5, Heading.E, GEOMETRY)
    config = AgentConfig()
    results = []
    for fleet_on in (False, True):
        gmap = _our_map(arena)
        surveyor = Surveyor(
            config.survey,
            GEOMETRY,
            config.robot.ir_sensors,
            (config.ir.min_range_cm, config.filter.ir_max_cm),
            config.obstacles,
        )
        fleet = Fleet(FleetConfig(enabled=fleet_on), arena, own_id=1)
        _listening(gmap, arena, [_b_says(SIDES[:6]), _b_says(SIDES[6:], -0.8, -0.5)], fleet)
        surveyor.fleet_lines = fleet.lines()
        here = Pose(*GEOMETRY.centre(arena.start), 0.0)
        surveyor.observe(gmap, perception(here, (70, 11.5, 70)), here, still_cycles=5)
        results.append(gmap.connection(arena.start, Heading.E))
    assert results == [EdgeState.OCCUPIED, EdgeState.UNDEFINED]


# -- on our emulator ----------------------------------------------------------------------


@pytest.mark.slow
def test_robots_on_our_emulator_learn_each_others_offsets_and_never_a_wrong_one() -> None:
    from pathfinder.runtime.run_config import RunConfig
    from pathfinder.testing.ciberrato_runs import run_robots_on_emulator

    five: tuple[Cell, ...] = ((1, 2), (0, 0), (0, 4), (3, 0), (3, 4))
    maze = generate_maze(8, 5, seed=8, loop_fraction=0.6, start=five[0], target=(6, 2))
    poses = [StartPose(2.0 * x + 1.0, 2.0 * y + 1.0, 0.0) for x, y in five]
    settings = RunConfig().model_copy(update={"fleet": ON})
    runs = asyncio.run(run_robots_on_emulator(maze, 8, poses, settings=settings))
    placed = []
    for run in runs:
        me = five[run.robot_id - 1]
        for line in run.logs:
            m = re.search(r"robot (\d)'s frame is ours moved by \((-?\d+), (-?\d+)\)", line)
            if m:
                other = five[int(m[1]) - 1]
                truth = (other[0] - me[0], other[1] - me[1])
                assert (int(m[2]), int(m[3])) == truth, (run.robot_id, line)
                placed.append((run.robot_id, int(m[1])))
    assert len(placed) >= 2
    assert all(run.summary["outcome"] == "home" for run in runs)


def test_sightings_of_a_robot_moving_where_it_says_it_is_place_it() -> None:
    # B drives east along its row; our IR sees something that is no wall on its near face
    # each time.  Standing still, it would place nobody: another robot could be the thing.
    arena = Arena.start_frame(5, 5, Heading.E, GEOMETRY)
    gmap = GridMap.for_arena(arena)
    s = arena.start
    here = Pose(*GEOMETRY.centre(s), 0.0)
    for moving, expected in ((False, None), (True, B_START)):
        fleet = Fleet(ON, arena, own_id=1)
        for k in range(6):
            x = 0.5 + (0.3 * k if moving else 0.0)
            fleet.listen(((2, _b_says((), x, 0.5)),), k * 0.1, here, gmap)
            # B's centre in our internal frame, less its radius towards us
            bx, by = (x + B_START[0] + s[0]) * C - 0.2 * C, (0.5 + B_START[1] + s[1]) * C
            fleet.sighted([(bx, by)], gmap)
        assert fleet.peers[2].offset == expected


# -- the traffic rule --------------------------------------------------------------------


def test_a_message_says_where_the_robot_heads_next_and_whether_it_is_returning() -> None:
    said = Said(Heading.E, 70, 20, 180, (1, 0), (), Heading.W, True)
    text = encode(said)
    assert " >Wr" in text and decode(text, C) == said
    assert decode("PF1 E 22 22 0 0 0", C).ahead is None  # nowhere to go: no token, or '.'
    assert decode("PF1 E 22 22 0 0 0 >.", C) == decode("PF1 E 22 22 0 0 0", C)
    for bad in ("PF1 E 22 22 0 0 0 >X", "PF1 E 22 22 0 0 0 >N r", "PF1 E 22 22 0 0 0 >Nrr"):
        with pytest.raises(ValueError):
            decode(bad, C)


def _said(cell: Cell, ahead: Heading | None, returning: bool = False) -> Said:
    x, y = (round((c + 0.5) * C * 100) for c in cell)
    return Said(Heading.E, x, y, 0, cell, (), ahead, returning)


def _hearing(own_id: int, other_id: int, said: Said, offset: Cell, cfg=ON) -> Fleet:
    """A robot that has placed another: ``offset`` takes the other's report cells to ours."""
    arena = Arena.start_frame(9, 9, Heading.E, GEOMETRY)
    fleet = Fleet(cfg, arena, own_id)
    here = Pose(*GEOMETRY.centre(arena.start), 0.0)
    fleet.listen(((other_id, encode(said)),), 1.0, here, GridMap.for_arena(arena))
    fleet.peers[other_id].offset = offset
    return fleet


def _internal(fleet: Fleet, report: Cell) -> Cell:
    return (report[0] + fleet.arena.offset[0], report[1] + fleet.arena.offset[1])


# Robot 1 starts at (0, 0), robot 2 four cells east of it, in one corridor along y = 0:
# robot 2's report cells are robot 1's moved by (-4, 0).
def _head_on(returning2: bool = False, returning1: bool = False) -> tuple[Fleet, Fleet]:
    # 1 stands in (1, 0) heading east into (2, 0), where 2 stands heading west (robot 1's cells)
    one = _hearing(1, 2, _said((-2, 0), Heading.W, returning2), (4, 0))
    two = _hearing(2, 1, _said((1, 0), Heading.E, returning1), (-4, 0))
    return one, two


def _traffic(fleet: Fleet, here: Cell, ahead: Cell, returning: bool = False):
    return fleet.traffic(_internal(fleet, here), _internal(fleet, ahead), returning)


def test_head_on_exactly_one_robot_gives_way_and_both_agree_which() -> None:
    one, two = _head_on()
    # the lower id has the way: robot 1 drives on, robot 2 backs off (gives way to 1's cell)
    assert _traffic(one, (1, 0), (2, 0)) == (None, False)
    assert _traffic(two, (-2, 0), (-3, 0)) == (_internal(two, (-3, 0)), False)
    assert "comes head-on" in two.news[-1]
    # on its way home, robot 2 has the way over robot 1, still searching
    one, two = _head_on(returning2=True)
    assert _traffic(one, (1, 0), (2, 0)) == (_internal(one, (2, 0)), False)
    assert _traffic(two, (-2, 0), (-3, 0), returning=True) == (None, False)


def test_wanting_the_same_cell_the_robot_without_the_way_holds_still_for_a_while() -> None:
    # 1 in (1, 0) and 2 in (3, 0) both want (2, 0)
    one = _hearing(1, 2, _said((-1, 0), Heading.W), (4, 0))
    two = _hearing(2, 1, _said((1, 0), Heading.E), (-4, 0))
    assert _traffic(one, (1, 0), (2, 0)) == (None, False)
    assert _traffic(two, (-1, 0), (-2, 0)) == (None, True)
    # a hold is bounded: past hold_s the obstacles' own patience takes over
    two._now += ON.hold_s
    two.peers[1].heard_at = two._now
    assert _traffic(two, (-1, 0), (-2, 0)) == (None, False)


def test_giving_way_again_and_again_is_not_allowed_it_holds_meanwhile() -> None:
    _one, two = _head_on()
    assert _traffic(two, (-2, 0), (-3, 0))[0] is not None
    for later in (1.0, ON.yield_again_s):  # heard again then
        two._now += later
        two.peers[1].heard_at = two._now
        if later < ON.yield_again_s:
            assert _traffic(two, (-2, 0), (-3, 0)) == (None, True)  # too soon: it holds
    assert _traffic(two, (-2, 0), (-3, 0))[0] is not None


def test_no_rule_for_a_robot_not_placed_or_heard_long_ago_or_with_the_rule_off() -> None:
    _one, two = _head_on()
    two.peers[1].offset = None
    assert _traffic(two, (-2, 0), (-3, 0)) == (None, False)
    _one, two = _head_on()
    two._now += ON.fresh_s + 0.1
    assert _traffic(two, (-2, 0), (-3, 0)) == (None, False)
    off = _hearing(
        2, 1, _said((1, 0), Heading.E), (-4, 0), FleetConfig(enabled=True, traffic=False)
    )
    assert _traffic(off, (-2, 0), (-3, 0)) == (None, False)
    unknown = _hearing(0, 1, _said((1, 0), Heading.E), (-4, 0))  # no id: nothing to agree on
    assert _traffic(unknown, (-2, 0), (-3, 0)) == (None, False)


def _two_rooms() -> Maze:
    """Two rooms of 3 x 3 joined by a one-cell corridor four cells long along y = 1; the
    target at the far end of the east room.  Robots 1 and 2 start in the west room's
    first column, (0, 1) and (0, 0): robot 1 comes back from the target into robot 2,
    which has followed it to the corridor's mouth."""
    walls = [((2, 0), "E"), ((3, 0), "N"), ((4, 0), "N"), ((5, 0), "N"), ((6, 0), "N")]
    walls += [((6, 0), "E"), ((9, 0), "N"), ((3, 1), "N"), ((4, 1), "N"), ((5, 1), "N")]
    walls += [((6, 1), "N"), ((8, 1), "N"), ((2, 2), "E"), ((6, 2), "E")]
    return Maze.from_walls(
        11,
        3,
        [(c, Heading[h]) for c, h in walls],
        start=(0, 1),
        heading=Heading.E,
        targets=[(10, 1)],
        name="two-rooms",
    )


@functools.cache  # a few seconds of lockstep each; the tests that read one run share it
def _two_robots(traffic: bool, hold: bool = True):
    from pathfinder.runtime.run_config import RunConfig
    from pathfinder.testing.ciberrato_runs import run_robots_on_emulator

    settings = RunConfig().model_copy(update={"fleet": ON.model_copy(update={"traffic": traffic})})
    if not hold:  # no holding off finishing at home (docs/agent.md, sixteenth round)
        obstacles = settings.obstacles.model_copy(update={"home_pocket_wait_s": 0.0})
        settings = settings.model_copy(update={"obstacles": obstacles})
    poses = [StartPose(1.0, 3.0, 0.0), StartPose(1.0, 1.0, 0.0)]
    runs = asyncio.run(run_robots_on_emulator(_two_rooms(), 1, poses, settings=settings))
    return tuple(sorted(runs, key=lambda r: r.robot_id))


def test_two_robots_head_on_on_our_emulator_one_gives_way_and_both_come_home() -> None:
    # Robot 1, returning, meets robot 2, searching, head-on: robot 2 gives way (it backs
    # off to the nearest place to pass), robot 1 drives on home; then robot 2 finishes.
    runs = _two_robots(traffic=True)
    for run in runs:
        assert run.summary["outcome"] == "home", (run.robot_id, run.summary["outcome"], run.logs)
        assert run.collisions == 0 and run.score == 0
    two = next(r for r in runs if r.robot_id == 2)
    assert any(
        "robot 1 at" in line and "comes head-on and has the way" in line for line in two.logs
    )
    one = next(r for r in runs if r.robot_id == 1)
    assert not any("has the way" in line for line in one.logs)  # the one with the way drives on


def test_without_the_traffic_rule_the_robot_coming_home_finds_its_start_held() -> None:
    # What the rule is for.  Without it robot 2, searching, drives on into the west room
    # and stands in robot 1's start cell when robot 1 comes back: robot 1 has to back off
    # and make room, and is home 10 s later than with the rule, where robot 2 gives way.
    # (Robot 1 never explored the west room, so its start looks like the only way into
    # (0, 0) and (0, 2): home, it would hold off finishing, here left out.)
    with_rule = _two_robots(traffic=True, hold=False)
    without = _two_robots(traffic=False, hold=False)
    one_with, one_without = with_rule[0], without[0]
    assert not any("making room first" in line for line in one_with.logs)
    assert any(
        "(0, 1) is held by something; making room first" in line for line in one_without.logs
    )
    assert one_without.summary["sim_time_s"] >= one_with.summary["sim_time_s"] + 10.0


def test_without_the_traffic_rule_both_robots_come_home_as_a_doubt_outlives_its_stop() -> None:
    # The channel on, the rule off.  Robot 2 reads robot 1, standing across the corridor's
    # line, as its wall (7 cm); it used to confirm that doubt at once, settling its own
    # undecided looks, and was still out there when the time was up.  A doubt now outlives
    # the stop that wrote it (docs/agent.md, fifteenth round): robot 2 comes home too.
    runs = _two_robots(traffic=False)
    assert [r.summary["outcome"] for r in runs] == ["home", "home"]
