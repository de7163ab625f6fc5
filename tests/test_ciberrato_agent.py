"""The agent driving the CiberRato robot: whole runs on our emulator, and the parts they need."""

from __future__ import annotations

import asyncio
import math
import random

import pytest

from pathfinder.agent.config import DeadReckoningConfig, FilterConfig
from pathfinder.agent.dead_reckoning import DeadReckoner
from pathfinder.agent.sensor_filters import SensorFilter
from pathfinder.ciberrato.connection import CiberRatoConnection
from pathfinder.ciberrato.physics import Body, motor_output, next_pose
from pathfinder.config import FULL_SPEED, IRModelConfig
from pathfinder.connection import Observation
from pathfinder.maze.files import resolve_maze
from pathfinder.maze.generate import generate_maze
from pathfinder.robots.ciberrato import ROBOT, UNIT_M
from pathfinder.testing.ciberrato_runs import run_on_emulator
from pathfinder.types import Pose

LAB = "lab-8x8.xml"


def _lab_14x7(seed: int):
    return generate_maze(
        14, 7, seed=seed, loop_fraction=0.05, start=(2, 3), target=(12, 3), name=f"lab-{seed}"
    )


def _check_competition_run(run, shortest: int) -> None:
    s = run.summary
    assert s["outcome"] == "home", s["outcome"]
    assert s["frame"] == "start"
    assert s["return_path"][-1] == [0, 0]
    assert s["return_cells"] == shortest  # home by the true shortest route
    assert s["proof"] in ("complete", "not needed")
    c = s["ciberrato"]
    assert c["collisions"] <= 1
    sent = run.connection.leds_sent
    # the visit, then the return started on the target a later cycle, then home
    assert sent["visiting"] is not None and sent["returning"] is not None
    assert sent["visiting"] < sent["returning"] < sent["end"]
    assert c["score"] <= 2 * c["collisions"] + 1  # 200 − visit − return + what is left
    assert c["cycles"] < c["sim_time"]
    assert run.dead_reckoning_error_m < 0.1


@pytest.mark.slow
async def test_a_run_on_the_built_in_lab_finds_the_target_and_comes_home_shortest() -> None:
    maze = resolve_maze(LAB, None, require_target=True)
    run = await run_on_emulator(maze, seed=1)
    _check_competition_run(run, maze.shortest_return_length())


@pytest.mark.slow
async def test_a_runtime_slow_to_answer_runs_the_same_lockstep_run(monkeypatch) -> None:
    """The benches and tests rely on lockstep runs repeating exactly on a loaded machine.

    The emulator used to run a cycle without the robot's answer after 1 s (2 of 30
    bench runs came out different under load); a runtime 1.5 s late twice now changes
    nothing: the same cycles, the same robot time, nothing skipped.
    """
    maze = resolve_maze(LAB, None, require_target=True)
    plain = await run_on_emulator(maze, seed=1)
    send = CiberRatoConnection.send_motors
    answers = 0

    async def late(self, left: int, right: int, ttl_ms: int = 200) -> None:
        nonlocal answers
        answers += 1
        if answers in (300, 700):
            await asyncio.sleep(1.5)  # the loaded laptop: this answer comes 1.5 s late
        await send(self, left, right, ttl_ms)

    monkeypatch.setattr(CiberRatoConnection, "send_motors", late)
    slow = await run_on_emulator(maze, seed=1)
    assert answers > 700
    a, b = plain.summary, slow.summary
    assert b["ciberrato"]["link"]["skipped_measures"] == 0
    assert b["ciberrato"]["cycles"] == a["ciberrato"]["cycles"]
    assert b["sim_time_s"] == a["sim_time_s"]
    assert b["return_path"] == a["return_path"]


@pytest.mark.slow
async def test_a_run_on_a_14x7_lab_of_our_own() -> None:
    maze = _lab_14x7(5)
    run = await run_on_emulator(maze, seed=2)
    _check_competition_run(run, maze.shortest_return_length())


def test_dead_reckoning_follows_the_simulators_motor_model_exactly_without_noise() -> None:
    """The reckoner's pose is the emulator's true pose when nothing is noisy."""
    robot = ROBOT.config
    body = Body(x=5.0, y=7.0, theta=0.3)
    reckoner = DeadReckoner(robot, DeadReckoningConfig(), heading=0.0)
    reckoner.advance(0.3, False)  # the first compass reading sets the heading
    rng = random.Random(4)
    for _ in range(400):
        left, right = rng.uniform(-100, 100), rng.uniform(-100, 100)
        reckoner.commanded(left, right)
        body.in_left, body.in_right = left * 0.0015, right * 0.0015
        body.out_left = motor_output(body.in_left, body.out_left, 1.0)
        body.out_right = motor_output(body.in_right, body.out_right, 1.0)
        body.x, body.y, body.theta = next_pose(body)
        pose = reckoner.advance(body.theta, False)
        assert math.isclose(pose.theta, math.remainder(body.theta, math.tau), abs_tol=1e-9)
    # the frame starts at the start pose, +x along the compass's 0
    assert math.hypot(pose.x - (body.x - 5.0) * UNIT_M, pose.y - (body.y - 7.0) * UNIT_M) < 1e-9


@pytest.mark.parametrize("every", [1, 3, 7])
def test_dead_reckoning_counts_the_cycles_it_did_not_see(every: int) -> None:
    """A loaded laptop acts on the newest Measures and skips the rest; the simulator kept
    the last inputs through those cycles, so the robot moved through them too."""
    robot = ROBOT.config
    cycle_s = robot.cycle_ms / 1000.0
    body = Body(x=5.0, y=7.0, theta=0.0)
    reckoner = DeadReckoner(robot, DeadReckoningConfig(), heading=0.0)
    reckoner.advance(0.0, False, 0.0)
    rng = random.Random(7)
    left = right = 0.0
    for cycle in range(1, 421):
        body.in_left, body.in_right = left * 0.0015, right * 0.0015
        body.out_left = motor_output(body.in_left, body.out_left, 1.0)
        body.out_right = motor_output(body.in_right, body.out_right, 1.0)
        body.x, body.y, body.theta = next_pose(body)
        if cycle % every:
            continue  # this Measures was skipped: no observation, no new command
        pose = reckoner.advance(body.theta, False, cycle * cycle_s)
        left, right = rng.uniform(20, 100), rng.uniform(20, 100)
        reckoner.commanded(left, right)
    travelled = math.hypot(body.x - 5.0, body.y - 7.0) * UNIT_M
    assert travelled > 3.0  # metres: several cells
    off = math.hypot(pose.x - (body.x - 5.0) * UNIT_M, pose.y - (body.y - 7.0) * UNIT_M)
    assert off < 1e-6
    assert reckoner.cycles == 420 and reckoner.caught_up == 420 - 420 // every


@pytest.mark.parametrize(("limit", "left"), [(0.0, 0.0), (1.5, 1.5), (None, 3.0)])
def test_a_wrong_turn_from_the_walls_is_taken_back_by_the_compass(
    limit: float | None, left: float
) -> None:
    """A heading correction from the walls is taken at once, and the compass, which is
    absolute, undoes what is past ``frame_turn_max_deg`` if the robot did not turn.  Kept
    in the frame alone (unset), 2.5° taken wrongly at a corner stayed for good: four
    cells on the robot was 9 cm off sideways, read walls as obstacles and stood 50 s
    against one."""
    robot = ROBOT.config
    config = DeadReckoningConfig(frame_turn_max_deg=limit)
    sensors = SensorFilter(FilterConfig(), robot, IRModelConfig(), Pose(0.0, 0.0, 0.0), config)
    cycle_s = robot.cycle_ms / 1000.0
    blind = (math.inf,) * len(robot.ir_sensors)
    floor = (False,) * robot.ground_sensors

    def drive(cycles: int, start: int) -> Pose:
        pose = Pose(0.0, 0.0, 0.0)
        for k in range(start, start + cycles):
            sensors.commanded(0.6 * FULL_SPEED, 0.6 * FULL_SPEED)
            pose = sensors.update(Observation(k * cycle_s, blind, floor, None, 0.0, 0)).pose
        return pose

    assert abs(drive(20, 0).theta) < 1e-9  # straight along the compass's 0
    sensors.report_offset(Pose(0.0, 0.0, math.radians(3.0)))  # the walls' wrong turn
    assert math.degrees(drive(1, 20).theta) == pytest.approx(3.0, abs=0.3)  # taken at once
    after = math.degrees(drive(60, 21).theta)  # three seconds on, the compass still reads 0
    assert after == pytest.approx(left, abs=0.4)


def test_the_same_cycle_seen_twice_moves_the_reckoner_once() -> None:
    reckoner = DeadReckoner(ROBOT.config, DeadReckoningConfig(), heading=0.0)
    cycle_s = ROBOT.config.cycle_ms / 1000.0
    reckoner.advance(0.0, False, 0.0)
    reckoner.commanded(100, 100)
    once = reckoner.advance(0.0, False, cycle_s)
    again = reckoner.advance(0.0, False, cycle_s)
    assert once.x > 0 and again == once


def test_dead_reckoning_drives_a_late_answer_from_the_cycle_it_reached_the_simulator() -> None:
    """A late Actions (the laptop stalled) drives from a later tick; until then the robot
    kept the command before it.  The observation says from when (``command_from_t``)."""
    robot = ROBOT.config
    cycle_s = robot.cycle_ms / 1000.0
    body = Body(x=5.0, y=7.0, theta=0.0)
    reckoner = DeadReckoner(robot, DeadReckoningConfig(), heading=0.0)
    naive = DeadReckoner(robot, DeadReckoningConfig(), heading=0.0)
    reckoner.advance(0.0, False, 0.0)
    naive.advance(0.0, False, 0.0)
    rng = random.Random(11)
    driving = (0.0, 0.0)
    pending: tuple[int, tuple[float, float]] | None = None
    command_from = None
    every = 4
    for cycle in range(1, 401):
        if pending is not None and cycle >= pending[0]:
            driving, pending = pending[1], None
        body.in_left, body.in_right = driving[0] * 0.0015, driving[1] * 0.0015
        body.out_left = motor_output(body.in_left, body.out_left, 1.0)
        body.out_right = motor_output(body.in_right, body.out_right, 1.0)
        body.x, body.y, body.theta = next_pose(body)
        if cycle % every:
            continue
        pose = reckoner.advance(body.theta, False, cycle * cycle_s, command_from)
        naive_pose = naive.advance(body.theta, False, cycle * cycle_s)
        command = (rng.uniform(-100, 100), rng.uniform(-100, 100))
        late = rng.randint(0, every)  # ticks until the answer reaches the simulator
        pending = (cycle + 1 + late, command)
        command_from = pending[0] * cycle_s
        reckoner.commanded(*command)
        naive.commanded(*command)
    true = ((body.x - 5.0) * UNIT_M, (body.y - 7.0) * UNIT_M)
    assert math.hypot(pose.x - true[0], pose.y - true[1]) < 1e-6
    assert math.isclose(pose.theta, math.remainder(body.theta, math.tau), abs_tol=1e-9)
    # taking every answer as prompt is off by far more than a robot's width
    assert math.hypot(naive_pose.x - true[0], naive_pose.y - true[1]) > 0.1


def test_the_connection_says_when_the_simulator_has_taken_the_return() -> None:
    # CiberRato accepts the ReturningLed the connection gives on the target the cycle after
    # the visit counted, whatever the agent does: from then on only the way home counts, and
    # the observation says so (Observation.return_credited), so a robot with company need
    # not drive back into the target's dead end to start home.
    from pathfinder.ciberrato.config import ClientConfig
    from pathfinder.ciberrato.connection import CiberRatoConnection
    from pathfinder.ciberrato.protocol import Leds, Measures
    from pathfinder.clock import MonotonicClock

    connection = CiberRatoConnection(ClientConfig(), MonotonicClock())

    def cycle(time: int, ground: int, visiting: bool, returning: bool) -> bool:
        m = Measures(
            time, False, 0.0, ground, (None,) * 4, None,
            Leds(visiting=visiting, returning=returning), False, False,
        )  # fmt: skip
        connection._last = m
        credited = connection._return_credited(m, ground >= 0)
        connection._leds_now()
        return credited

    assert not cycle(10, 0, False, False)  # the visit given
    assert not cycle(11, 0, True, False)  # the visit taken: the return given
    assert cycle(12, 0, False, True)  # the return shown taken
    assert cycle(13, -1, False, False)  # and it stays taken off the target


def test_the_return_stays_credited_when_the_cycle_that_showed_it_went_unanswered() -> None:
    # The runtime late: the Measures showing the return taken on the target gets no Actions
    # (so no _leds_now), and by the next one the robot is off the target.  The simulator
    # took the return all the same: the flag must not be lost.
    from pathfinder.ciberrato.config import ClientConfig
    from pathfinder.ciberrato.connection import CiberRatoConnection
    from pathfinder.ciberrato.protocol import Leds, Measures
    from pathfinder.clock import MonotonicClock

    connection = CiberRatoConnection(ClientConfig(), MonotonicClock())

    def measures(time: int, ground: int, visiting: bool, returning: bool) -> Measures:
        return Measures(
            time, False, 0.0, ground, (None,) * 4, None,
            Leds(visiting=visiting, returning=returning), False, False,
        )  # fmt: skip

    for m in (measures(10, 0, False, False), measures(11, 0, True, False)):
        connection._last = m
        connection._return_credited(m, True)
        connection._leds_now()  # the visit given, then taken and the return given
    shown = measures(12, 0, False, True)
    connection._last = shown
    assert connection._return_credited(shown, True)  # read, but never answered
    off = measures(13, -1, False, False)
    connection._last = off
    assert connection._return_credited(off, False)
