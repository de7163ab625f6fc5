"""Several robots in one lab on our emulator: each sees the others, and none is a wall."""

from __future__ import annotations

import asyncio
import functools
from collections.abc import Callable

import pytest

from pathfinder.ciberrato.client import CiberRatoClient
from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.emulator import Emulator, Robot, StartPose
from pathfinder.ciberrato.physics import Body
from pathfinder.ciberrato.protocol import Actions
from pathfinder.ciberrato.scoring import Scorer
from pathfinder.cli import main
from pathfinder.maze.generate import generate_maze
from pathfinder.maze.model import Maze
from pathfinder.results import Outcome
from pathfinder.testing.ciberrato_runs import RobotRun, run_robots_on_emulator
from pathfinder.types import Cell

STARTS: tuple[Cell, ...] = ((1, 3), (1, 1), (1, 5))


def _lab(seed: int) -> Maze:
    """Our own 14 x 7 lab with loops: the target on the right, robots on the left."""
    return generate_maze(
        14, 7, seed=seed, loop_fraction=0.2, start=STARTS[0], target=(12, 3), name=f"own-{seed}"
    )


def _poses(cells: tuple[Cell, ...]) -> list[StartPose]:
    return [StartPose(2.0 * x + 1.0, 2.0 * y + 1.0, 0.0) for x, y in cells]


# One lab where three robots meet.  The emulator runs them in lockstep, waiting for every
# robot that is not home, and each agent goes by the simulator's Time: the run is the same
# every time, in any process, however loaded the machine, so issue 22's figures are asserted.
@functools.cache
def _three(seed: int) -> tuple[RobotRun, ...]:
    """Each of these runs is seconds of lockstep; the tests that read one run share it."""
    return tuple(asyncio.run(run_robots_on_emulator(_lab(seed), seed, _poses(STARTS))))


@pytest.mark.parametrize("seed", [2])
def test_three_robots_meet_and_all_come_home(seed: int) -> None:
    runs = _three(seed)
    assert len(runs) == 3
    for run in runs:
        summary = run.summary
        assert summary["outcome"] == "home", (run.robot_id, summary["outcome"], run.logs)
        assert run.collisions <= 2, (run.robot_id, run.collisions)
        assert run.score is not None and run.score <= 2 * run.collisions + 5
    # they met: each saw the others as obstacles, not walls
    assert all(r.summary["obstacles"]["sighting_cycles"] > 0 for r in runs)
    # (that the same lab, seed and config give the same run again: the five robots' test)


def test_three_robots_map_no_wall_where_the_lab_has_none() -> None:
    # Robot 2 glanced at (1, 2) E while another robot stood just beyond it, and its own look
    # from the centre then saw that robot: the glance, not the look, used to stay a wall.
    # Robot 1 glanced at (9, 1) E with robot 2 waiting just beyond the line (it reads like
    # the wall) and then only turned there on arcs: a beam through it now undoes the glance.
    assert [run.phantom_walls for run in _three(2)] == [[], [], []]


# Five robots: a PathFinder grid's full house, on our own 8 x 5 lab with many loops (places to
# pass).  Seeds 1-16 of this lab: 2 meet every figure (3 and 8), most misses are one robot's
# wall where the lab has none or one robot out of time (issue 22, open); 8 is asserted.
# (Seed 12 met them before the final approach onto the start point changed the timing.)
FIVE: tuple[Cell, ...] = ((1, 2), (0, 0), (0, 4), (3, 0), (3, 4))


def _five(seed: int) -> list[RobotRun]:
    maze = generate_maze(8, 5, seed=seed, loop_fraction=0.6, start=FIVE[0], target=(6, 2))
    return asyncio.run(run_robots_on_emulator(maze, seed, _poses(FIVE)))


def _assert_the_figures(runs: list[RobotRun]) -> None:
    for run in runs:
        assert run.summary["outcome"] == "home", (run.robot_id, run.summary["outcome"], run.logs)
        assert run.collisions <= 2, (run.robot_id, run.collisions)
        assert run.score is not None and run.score <= 2 * run.collisions + 5
        assert run.phantom_walls == [], (run.robot_id, run.phantom_walls)


def test_five_robots_meet_and_all_come_home_with_no_wall_where_the_lab_has_none() -> None:
    runs = _five(8)
    assert len(runs) == 5
    _assert_the_figures(runs)
    assert sum(r.summary["obstacles"]["sighting_cycles"] > 0 for r in runs) >= 4  # they met
    again = _five(8)
    # a cycle run without a robot's answer (a stall of LOCKSTEP_IDLE_S) would explain a
    # difference: said first, so a failure names it
    assert [r.lockstep_timeouts for r in runs + again] == [0] * 10
    assert [_outcome(r) for r in again] == [_outcome(r) for r in runs]


@pytest.mark.xfail(
    strict=True,
    reason="issue 22, open: robot 4 comes home at 238.9 s with 3 collisions, held up by the "
    "others again and again round (-2, 2) and (-3, 4).  (Its phantom walls are gone: robot "
    "3's two, (0, 0) N and (7, 0) N of the lab, were walls read with another robot near, "
    "doubted to the end, and a doubted wall is no wall in the map: nineteenth round)",
)
def test_five_robots_on_lab_12_meet_every_figure() -> None:
    _assert_the_figures(_five(12))


def test_a_target_in_a_dead_end_is_found_with_company() -> None:
    # Lab 1's target lies in a dead end.  Entered 10 cm short of its centre (the MR32's
    # figure) the CiberRato robots, its target sensor firing only within 11 cm of the
    # disc's centre, passed over it unseen and two of three said "target not found".
    # (Two of them still run out of time behind the others: issue 22, open.)
    runs = asyncio.run(run_robots_on_emulator(_lab(1), 1, _poses(STARTS)))
    outcomes = [Outcome(run.summary["outcome"]) for run in runs]
    assert Outcome.TARGET_NOT_FOUND not in outcomes, outcomes
    assert runs[0].summary["found_target"] and outcomes[0] is Outcome.HOME


def test_proven_with_company_a_robot_goes_home_without_a_second_trip_to_the_target() -> None:
    # The emulator, like CiberRato, takes the return at the target's first visit: a robot
    # whose proof ends elsewhere goes home from there once it has company
    # (behaviours.return_from, docs/agent.md eleventh round).  On lab 8 three robots prove
    # away from the target; driving back there first (main's way, ``target``), robot 3 met
    # the others on the way and touched them three times.
    runs = asyncio.run(run_robots_on_emulator(_lab(8), 8, _poses(STARTS)))
    _assert_the_figures(runs)
    acted = [r.robot_id for r in runs if any("not via the target" in line for line in r.logs)]
    assert acted, "no robot went home from where its proof ended"
    for run in runs:
        if run.robot_id in acted:  # its return starts where the proof ended, not at the target
            assert run.summary["return_path"][0] != run.summary["target"]


def _outcome(run: RobotRun) -> tuple[object, ...]:
    s = run.summary
    return (s["outcome"], s["sim_time_s"], s["cycles"], run.score, run.collisions, s["map"])


def test_each_robot_is_scored_by_its_own_home() -> None:
    maze = _lab(4)
    emulator = Emulator(maze, EmulatorConfig(port=0), poses=_poses(STARTS))
    at_home_2 = Body(2.0 * 1 + 1.0, 2.0 * 1 + 1.0, 0.0)
    assert emulator._home_distance(at_home_2, 2) == 0.0
    assert emulator._home_distance(at_home_2, 1) > 0.0


def test_a_start_waits_for_every_robot() -> None:
    async def scenario() -> list[bool]:
        maze = _lab(4)
        config = EmulatorConfig(port=0, robots=2, start_on_register=True)
        emulator = Emulator(maze, config, poses=_poses(STARTS))
        emulator._pending.start = True
        started = []
        emulator.robots[1] = _fake_robot(emulator, 1)
        emulator.step()
        started.append(emulator.running)
        emulator.robots[2] = _fake_robot(emulator, 2)
        emulator.step()
        emulator.step()
        started.append(emulator.running)
        return started

    assert asyncio.run(scenario()) == [False, True]


def _fake_robot(emulator: Emulator, robot_id: int) -> Robot:
    """A registered robot without a socket: enough for the cycle to count it."""
    pose = emulator.poses[robot_id - 1]
    return Robot(robot_id, f"r{robot_id}", [0.0] * 4, Body(pose.x, pose.y, 0.0), Scorer(), ("x", 0))


def test_emulate_robots_needs_that_many_start_positions(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["emulate", "--ciberrato", "--maze", "lab-8x8.xml", "--robots", "3"]) == 2
    assert "--robots 3: the grid has 1 start position" in capsys.readouterr().err


async def _until(condition: Callable[[], bool]) -> None:
    """Let the loop turn (datagrams delivered, the cycle loop woken) until ``condition``."""
    for _ in range(10_000):
        if condition():
            return
        await asyncio.sleep(0)
    raise AssertionError("the condition never held")


async def test_an_answer_to_an_older_measures_does_not_run_the_next_lockstep_cycle() -> None:
    # Before the Start the cycles come on the timer, robots or not.  Under load a robot's
    # answer to a Measures from before the Start arrived after the Start's Measures had gone
    # out: taken for the answer to that one, the next cycle ran without it, and the robot
    # drove a cycle behind until it skipped a Measures: where, the load decided, and five
    # robots' runs came out different.  Robot 2 here is that slow robot, made slow by hand.
    config = EmulatorConfig(port=0, lockstep=True, robots=2, cycle_ms=5, lockstep_idle_s=60)
    emulator = Emulator(_lab(4), config, poses=_poses(STARTS))
    port = await emulator.open()
    cycles = asyncio.create_task(emulator.run())
    slow = CiberRatoClient(ClientConfig(port=port, robot_id=2, lost_after_s=60))
    first = CiberRatoClient(ClientConfig(port=port, robot_id=1, start_sim=True, lost_after_s=60))
    try:
        await slow.open()
        before = await slow.next_measures()  # read before the Start, answered after it
        assert not before.start_button
        await first.open()  # it starts the run
        started = await first.wait_for_start()  # and answers the Start's Measures
        assert started.time == 0
        answers = emulator.robots[2].actions
        slow.send_actions(Actions(0.0, 0.0))
        await _until(lambda: emulator.robots[2].actions > answers)
        for _ in range(100):  # were the cycle woken, this is time enough for it to run
            await asyncio.sleep(0)
        assert emulator.time == 0, "a cycle ran before robot 2 answered the Start's Measures"
        m = await slow.newest_measures()
        assert m.start_button and m.time == 0
        slow.send_actions(Actions(0.0, 0.0))  # now every robot has answered: Time moves
        m = await slow.newest_measures()
        assert m.time == 1
    finally:
        slow.close()
        first.close()
        emulator.close()
        cycles.cancel()
        await asyncio.gather(cycles, return_exceptions=True)
