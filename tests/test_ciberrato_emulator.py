"""The emulated CiberRato simulator: the robot's models, scoring, and its protocol behaviour."""

from __future__ import annotations

import asyncio
import math
import random
from collections.abc import AsyncIterator
from pathlib import Path

import pytest
from ciberrato_support import OpenLoopRun, corridor, fake_socket, open_room

from pathfinder.ciberrato.client import CiberRatoClient
from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.connection import CiberRatoConnection
from pathfinder.ciberrato.emulator import Emulator, Robot, RunState, StartPose, start_poses
from pathfinder.ciberrato.physics import Body, Lab, Physics, next_pose
from pathfinder.ciberrato.protocol import (
    Actions,
    Leds,
    Measures,
    RobotState,
    RobotStatus,
    encode_reply,
    parse_measures,
    parse_message,
    parse_reply,
    registration,
)
from pathfinder.ciberrato.scoring import LedInputs, Scorer
from pathfinder.clock import MonotonicClock
from pathfinder.maze.files import load_builtin
from pathfinder.maze.model import Maze
from pathfinder.robots.ciberrato import DEFAULT_IR_ANGLES
from pathfinder.types import Heading

QUIET = EmulatorConfig(port=0, lockstep=True).without_noise()


def physics(maze: Maze, *, noise: bool = False, seed: int = 1) -> Physics:
    config = EmulatorConfig() if noise else QUIET
    return Physics(
        Lab.from_maze(maze),
        random.Random(seed),
        motors_noise=config.motors_noise,
        obstacle_noise=config.obstacle_noise,
        compass_noise=config.compass_noise,
        line_true_prob=config.line_sensor_true_prob,
    )


# -- motors and kinematics ----------------------------------------------------------------


@pytest.mark.parametrize("u", [0.15, 0.07, -0.1])
def test_motor_output_follows_u_times_one_minus_two_to_the_minus_t(u: float) -> None:
    sim = physics(open_room(8, 8))
    body = Body(8.0, 8.0, 0.0, in_left=u, in_right=u)
    for t in range(1, 12):
        sim.move([body])
        assert body.out_left == pytest.approx(u * (1 - 2.0**-t), abs=1e-12)
        assert body.out_right == pytest.approx(u * (1 - 2.0**-t), abs=1e-12)


def test_kinematics_moves_along_the_old_heading_then_turns() -> None:
    body = Body(3.0, 4.0, math.radians(30), out_left=0.05, out_right=0.11)
    x, y, theta = next_pose(body)
    v, omega = 0.08, 0.06  # (L + R) / 2 and (R − L) / (2 · 0.5)
    assert x == pytest.approx(3.0 + v * math.cos(math.radians(30)))
    assert y == pytest.approx(4.0 + v * math.sin(math.radians(30)))
    assert theta == pytest.approx(math.radians(30) + omega)


def test_heading_wraps_into_minus_pi_pi() -> None:
    body = Body(1.0, 1.0, math.pi - 0.01, out_left=-0.1, out_right=0.1)
    assert next_pose(body)[2] == pytest.approx(-math.pi + 0.19)


def test_motor_noise_is_seeded() -> None:
    runs = []
    for seed in (7, 7, 8):
        sim = physics(open_room(8, 8), noise=True, seed=seed)
        body = Body(8.0, 8.0, 0.0, in_left=0.1, in_right=0.12)
        for _ in range(50):
            sim.move([body])
        runs.append((body.x, body.y, body.theta))
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


# -- IR sensors, by hand -----------------------------------------------------------------


def stub_maze() -> Maze:
    """3 x 3 cells, one interior wall: cell (0, 0)'s east side, x ∈ [1.9, 2.1], y ∈ [0, 2]."""
    return Maze.from_walls(3, 3, [((0, 0), Heading.E)], start=(0, 0), targets=[(2, 2)])


def test_ir_facing_a_wall_face() -> None:
    sim = physics(stub_maze())
    body = Body(1.0, 1.0, 0.0)
    # Sensor point (1.5, 1); the axis ray meets the face x = 1.9 at 0.4, the ±30° rays at
    # 0.4 / cos 30° ≈ 0.46; both corners (1.9, 0) and (1.9, 2) lie 68° off the axis.
    assert sim.ir_distance(body, 0.0) == pytest.approx(0.4)
    assert sim.ir_value(body, 0.0) == 2.5
    # Rear sensor: (0.5, 1) looking west meets the border x = 0 at 0.5.
    assert sim.ir_value(body, math.pi) == 2.0
    # Left sensor: (1, 1.5) looking north.  The +30° ray meets the border x = 0 at
    # 1 / sin 30° = 2; the −30° ray reaches x = 1.9 at y = 3.06, above the wall, and goes
    # on; the nearest corner in the cone is the border's (0, 6), 4.6 away.
    assert sim.ir_distance(body, math.pi / 2) == pytest.approx(2.0)
    assert sim.ir_value(body, math.pi / 2) == 0.5


def test_ir_sees_a_wall_corner_inside_its_cone() -> None:
    sim = physics(stub_maze())
    # Sensor (1.5, 2.7) facing east: the −30° ray reaches x = 1.9 at y = 2.47, above the
    # wall; the wall's corners are 60° and 49° off the axis: only the border is seen, 4.5 away.
    assert sim.ir_distance(Body(1.0, 2.7, 0.0), 0.0) == pytest.approx(4.5)
    # Turned 10° to the right from (1, 2.3): the axis ray passes over the wall's top, the
    # −40° ray meets its face x = 1.9 at 0.53 (1/d → 1.9), but the corner (1.9, 2.0) is
    # 17.6° off the axis and nearer: it sets the value.
    body = Body(1.0, 2.3, math.radians(-10))
    sx = 1.0 + 0.5 * math.cos(math.radians(-10))
    sy = 2.3 + 0.5 * math.sin(math.radians(-10))
    corner = math.hypot(1.9 - sx, 2.0 - sy)
    assert sim.ir_distance(body, 0.0) == pytest.approx(corner)
    assert sim.ir_value(body, 0.0) == 2.2


def test_ir_reads_100_when_touching() -> None:
    sim = physics(corridor(3))
    body = Body(1.0, 1.0, math.pi / 2)  # sensor at (1, 1.5), border y = 2 at 0.5
    assert sim.ir_value(body, 0.0) == 2.0
    body = Body(1.0, 1.495, math.pi / 2)
    assert sim.ir_value(body, 0.0) == 100.0


def test_ir_sees_another_robot() -> None:
    sim = physics(open_room(8, 8))
    me, other = Body(4.0, 4.0, 0.0), Body(6.0, 4.0, 0.0)
    assert sim.ir_distance(me, 0.0, [other]) == pytest.approx(1.0)  # 2 − 0.5 − 0.5


# -- collisions --------------------------------------------------------------------------


def test_driving_into_a_wall_stops_half_a_unit_from_its_face() -> None:
    sim = physics(stub_maze())
    body = Body(1.0, 1.0, 0.0, in_left=0.15, in_right=0.15)
    flags = []
    for _ in range(60):
        flags.append(sim.move([body])[0][0])
        assert body.x <= 1.9 - 0.5 + 1e-12
    assert any(flags) and flags[-1]
    assert body.x == pytest.approx(1.4, abs=0.15)


def test_random_driving_never_passes_a_wall() -> None:
    maze = load_builtin("8x8-loops-a")
    sim = physics(maze, noise=True, seed=3)
    rng = random.Random(5)
    x, y = maze.start
    body = Body(2 * x + 1.0, 2 * y + 1.0, maze.heading.angle)
    for cycle in range(3000):
        if cycle % 20 == 0:
            body.in_left, body.in_right = rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15)
        cell_before = (int(body.x // 2), int(body.y // 2))
        sim.move([body])
        assert sim.lab.wall_clearance(body.x, body.y) >= 0.5 - 1e-9
        cell_after = (int(body.x // 2), int(body.y // 2))
        if cell_after != cell_before:  # into a neighbour through an open side (or diagonally)
            reachable = set(maze.open_neighbours(cell_before))
            if cell_after not in reachable:
                reachable = {c for n in reachable for c in maze.open_neighbours(n)}
            assert cell_after in reachable


# -- scoring ----------------------------------------------------------------------------


def score(scorer: Scorer, t: int, *, on_target: bool, d: float, **leds: bool) -> float:
    scorer.cycle(
        t, LedInputs(**leds), on_target=on_target, home_distance=d, wall_hit=False, robot_hit=False
    )
    return scorer.score


def test_a_perfect_run_scores_zero() -> None:
    s = Scorer()
    assert s.score == 0  # nothing shown before the first running cycle
    assert score(s, 1, on_target=False, d=0.0) == 200
    assert score(s, 40, on_target=True, d=10.0, visiting=True) == 200  # 100 + P while lit
    assert s.snapshot().visited_mask == 1 and s.arrival_time == 40
    assert score(s, 41, on_target=True, d=10.0) == 100
    assert score(s, 42, on_target=True, d=10.0, returning=True, returning_sent=True) == 100
    assert s.state is RobotState.RETURNING
    assert score(s, 50, on_target=False, d=4.0, returning=True) == 40  # 0 + ⌊100 · 4/10⌋
    assert s.returning_time == 8
    assert score(s, 60, on_target=False, d=0.0, returning=True, end=True) == 0
    assert s.state is RobotState.FINISHED
    assert score(s, 61, on_target=False, d=6.0, returning=True, end=True) == 0  # frozen


def test_visit_and_return_in_the_same_cycle_get_no_return_credit() -> None:
    s = Scorer()
    score(s, 1, on_target=False, d=0.0)
    both = score(s, 5, on_target=True, d=10.0, visiting=True, returning=True, returning_sent=True)
    assert s.state is RobotState.RETURNING
    assert both == 100  # the visit counted, the return did not; no distance term
    assert score(s, 6, on_target=False, d=8.0, returning=True) == 100
    # Sending ReturningLed again on the target starts the return clock with a distance.
    assert score(s, 7, on_target=True, d=10.0, returning=True, returning_sent=True) == 200


def test_returning_led_away_from_the_target_finishes_the_run() -> None:
    s = Scorer()
    score(s, 1, on_target=False, d=0.0)
    assert score(s, 2, on_target=False, d=4.0, returning=True, returning_sent=True) == 200
    assert s.state is RobotState.FINISHED


def test_end_led_on_a_visited_target_while_running() -> None:
    s = Scorer()
    score(s, 1, on_target=True, d=10.0, visiting=True)
    assert score(s, 2, on_target=True, d=10.0, end=True) == 200  # P 100 + 100
    assert s.state is RobotState.FINISHED


def test_visiting_led_off_the_target_costs_five_a_cycle() -> None:
    s = Scorer()
    for t in range(1, 11):
        score(s, t, on_target=False, d=2.0, visiting=True)
    assert s.penalty == 250


def test_a_steady_push_into_a_wall_is_one_collision() -> None:
    s = Scorer()
    for t, hit in enumerate([False, True, True, True, False, True], start=1):
        s.cycle(t, LedInputs(), on_target=False, home_distance=0.0, wall_hit=hit, robot_hit=False)
    assert s.collisions == 2
    assert s.score == 204


def test_the_clock_running_out_while_returning_costs_fifteen() -> None:
    s = Scorer()
    score(s, 1, on_target=True, d=10.0, visiting=True)
    score(s, 2, on_target=True, d=10.0, returning=True, returning_sent=True)
    s.end_of_time(home_distance=5.0)
    assert s.score == 0 + 15 + 50


# -- the emulator over UDP -------------------------------------------------------------------


@pytest.fixture
async def emulator(request: pytest.FixtureRequest) -> AsyncIterator[Emulator]:
    maze, config = getattr(request, "param", (corridor(4), QUIET))
    emu = Emulator(maze, config)
    await emu.open()
    task = asyncio.create_task(emu.run())
    yield emu
    task.cancel()
    emu.close()


async def started_client(emu: Emulator, **settings: object) -> CiberRatoClient:
    client = CiberRatoClient(
        ClientConfig.model_validate({"port": emu.port, "start_sim": True, **settings})
    )
    await client.open()
    await client.wait_for_start()
    return client


async def test_registration_id_rules(emulator: Emulator) -> None:
    sock = await fake_socket()
    main_port = ("127.0.0.1", emulator.port)
    sock.send(b'<Robot Id="2" Name="x"/>', main_port)  # past the last grid position
    reply, source = await sock.received.get()
    assert parse_reply(reply).status == "Refused"
    assert source[1] == emulator.port  # a refusal costs no socket: it leaves the main port
    sock.send(b'<RobotBeacon Id="1" Name="x" Height="1"/>', main_port)
    assert parse_reply((await sock.received.get())[0]).status == "Refused"
    sock.send(b"<Robot Id='1' Name='x'><Whatever/></Robot>", main_port)  # unparsable: silence
    sock.send(b'<Robot Id="0" Name="x"/>', main_port)  # 0 = first free
    reply, source = await sock.received.get()
    assert parse_reply(reply).status == "Ok"
    assert emulator.stats.garbage == 1
    assert 1 in emulator.robots
    sock.close()


async def test_measures_before_start_then_start_then_motion(emulator: Emulator) -> None:
    sock = await fake_socket()
    sock.send(registration(1, "probe", (0, 90, -90, 180)), ("127.0.0.1", emulator.port))
    _, robot_port = await sock.received.get()
    first = parse_measures((await sock.received.get())[0])
    assert first.time == 0 and first.stop_button and not first.start_button
    # IR at the start, (1, 1) facing east in a 4-cell corridor: left/right 0.5 from the border
    assert first.ir[1:3] == (2.0, 2.0)
    viewer = await fake_socket()
    viewer.send(b"<View/>", ("127.0.0.1", emulator.port))
    _, viewer_port = await viewer.received.get()
    viewer.send(b"<Start/>", viewer_port)
    times = []
    while not times or times[-1][0] < 1:
        sock.send(Actions(0.1, 0.1).encode(), robot_port)
        m = parse_measures((await sock.received.get())[0])
        times.append((m.time, m.start_button, m.stop_button))
    # Stopped at Time 0 until Start; Start shows for one cycle still at Time 0; then it runs.
    assert set(times[:-2]) <= {(0, False, True)}
    assert times[-2:] == [(0, True, False), (1, True, False)]
    while True:
        status = parse_message((await viewer.received.get())[0])
        if isinstance(status, RobotStatus) and status.time == 1:
            break
    assert status.x == pytest.approx(1.05)  # 0.1 · (1 − 2^−1) in the first running cycle
    assert status.state is RobotState.RUNNING
    sock.close()
    viewer.close()


@pytest.mark.parametrize(
    "emulator", [(corridor(4), QUIET.model_copy(update={"sim_time": 5}))], indirect=True
)
async def test_the_run_ends_at_sim_time(emulator: Emulator) -> None:
    client = await started_client(emulator)
    seen: list[tuple[Measures, float]] = []

    def drive(m: Measures) -> Actions:
        seen.append((m, emulator.robots[1].body.x))
        return Actions(0.1, 0.1)

    await client.run(drive, until=lambda m: len(seen) >= 12)
    assert [m.time for m, _ in seen] == [1, 2, 3, 4, 5, 5, 5, 5, 5, 5, 5, 5]
    last, x_end = seen[-1]
    assert not last.start_button and not last.stop_button
    assert x_end == seen[4][1]  # the robot stopped with the clock
    assert emulator.finished
    client.close()


@pytest.mark.parametrize(
    "emulator", [(corridor(3), QUIET.model_copy(update={"score_sensor": True}))], indirect=True
)
async def test_a_scripted_run_visits_returns_and_scores_zero(emulator: Emulator) -> None:
    client = await started_client(emulator)
    phase = "out"

    def drive(m: Measures) -> Actions:
        nonlocal phase
        x = emulator.robots[1].body.x
        if phase == "out":
            if m.ground == 0:
                phase = "visit"
                return Actions(0.0, 0.0, visiting_led=True)
            return Actions(0.1, 0.1)
        if phase == "visit":
            phase = "return"
            return Actions(0.0, 0.0, visiting_led=False, returning_led=True)
        if phase == "return":
            if x <= 1.3:
                phase = "end"
                return Actions(0.0, 0.0, end_led=True)
            return Actions(-0.1, -0.1)
        return Actions(0.0, 0.0)

    last = await client.run(drive, until=lambda m: m.leds.end)
    assert last.score is not None and last.score.visited_mask == 1
    final = await client.run(lambda m: Actions(0.0, 0.0), until=lambda m: True)
    assert emulator.robots[1].scorer.state is RobotState.FINISHED
    assert final.score is not None and final.score.score == 0
    assert final.score.collisions == 0
    client.close()


async def test_same_seed_same_measures() -> None:
    async def run(seed: int) -> list[tuple[float | None, ...]]:
        maze = load_builtin("lab-8x8.xml")
        emu = Emulator(maze, EmulatorConfig(port=0, lockstep=True, seed=seed))
        await emu.open()
        task = asyncio.create_task(emu.run())
        client = await started_client(emu)
        readings: list[tuple[float | None, ...]] = []

        def drive(m: Measures) -> Actions:
            readings.append((*m.ir, m.compass))
            return Actions(0.06, 0.08)

        await client.run(drive, until=lambda m: m.time >= 60)
        client.close()
        task.cancel()
        emu.close()
        return readings

    a, b, c = await run(4), await run(4), await run(5)
    assert a == b
    assert a != c


def test_start_poses_come_from_every_grid_position(tmp_path: Path) -> None:
    grid = tmp_path / "grid.xml"
    grid.write_text('<Grid><Position X="1" Y="1" Dir="0"/><Position X="3" Y="1" Dir="90"/></Grid>')
    poses = start_poses(corridor(3), grid)
    assert poses == [StartPose(1.0, 1.0, 0.0), StartPose(3.0, 1.0, math.pi / 2)]


async def test_in_lockstep_an_answer_drives_the_very_next_cycle(emulator: Emulator) -> None:
    run = OpenLoopRun()
    config = ClientConfig(port=emulator.port, start_sim=True)
    client = CiberRatoClient(config, status_sink=run.record)
    await client.open()
    backlog = []

    def kick(m: Measures) -> Actions:
        backlog.append(client.stats.measures - client.stats.actions)
        return Actions(0.1, 0.1) if m.time == 3 else Actions(0.0, 0.0)

    await client.run(kick, until=lambda m: m.time >= 6)
    for _ in range(50):
        if 6 in run.statuses:
            break
        await asyncio.sleep(0)
    assert set(backlog) == {1}  # never a Measures waiting behind the one being answered
    xs = [run.statuses[t].x for t in range(7)]
    assert xs[:4] == [1.0] * 4  # the answer to Measures(3) moves the robot in cycle 4
    assert xs[4] == pytest.approx(1.05)
    client.close()


async def test_a_robot_that_signals_its_return_before_its_visit_never_moves_again(
    emulator: Emulator,
) -> None:
    # The real simulator sets such a robot FINISHED and no longer moves it, whatever its
    # motors say: a real run stood turning "on the spot" for 230 s, compass unmoved.
    run = OpenLoopRun()
    config = ClientConfig(port=emulator.port, start_sim=True)
    client = CiberRatoClient(config, status_sink=run.record)
    await client.open()
    await client.run(
        lambda m: Actions(0.1, 0.1, returning_led=m.time == 3), until=lambda m: m.time >= 10
    )
    for _ in range(50):
        if 10 in run.statuses:
            break
        await asyncio.sleep(0)
    xs = [run.statuses[t].x for t in range(11)]
    assert xs[1] < xs[2] < xs[3] < xs[4]  # driving, until the ReturningLed is scored
    assert xs[4:] == [xs[4]] * 7  # finished: held where it stood
    assert run.statuses[10].state is RobotState.FINISHED
    client.close()


def test_start_stop_and_the_end_of_time_move_one_run_state() -> None:
    emu = Emulator(corridor(3), QUIET.model_copy(update={"sim_time": 3}))
    seen: list[tuple[RunState, int]] = []

    def cycle(*, start: bool = False, stop: bool = False) -> None:
        emu._pending.start, emu._pending.stop = start, stop
        emu.step()
        seen.append((emu.state, emu.time))

    cycle()
    cycle(start=True)  # shown at once, the clock moves from the next cycle
    cycle()
    cycle(stop=True)
    cycle()
    cycle(start=True)
    cycle()
    cycle()
    cycle(start=True)  # the end of time is final
    assert seen == [
        (RunState.IDLE, 0),
        (RunState.RUNNING, 0),
        (RunState.RUNNING, 1),
        (RunState.STOPPED, 2),
        (RunState.STOPPED, 2),
        (RunState.RUNNING, 2),
        (RunState.FINISHED, 3),
        (RunState.FINISHED, 3),
        (RunState.FINISHED, 3),
    ]
    assert not RunState.FINISHED.start_button and not RunState.FINISHED.stop_button
    assert RunState.STARTING.start_button and not RunState.STARTING.stop_button


async def test_lockstep_says_so_in_its_reply_and_the_client_goes_by_its_time() -> None:
    emu = Emulator(corridor(4), QUIET)
    await emu.open()
    task = asyncio.create_task(emu.run())
    connection = CiberRatoConnection(ClientConfig(port=emu.port, start_sim=True), MonotonicClock())
    try:
        await connection.connect()
        assert connection.parameters is not None and connection.parameters.lockstep
        clock = connection.robot_clock()
        assert clock is not None  # staleness judged on the simulator's Time, not the wall
        timed = Emulator(corridor(4), QUIET.model_copy(update={"lockstep": False}))
        reply = parse_reply(encode_reply(timed.parameters))
        assert reply.parameters is not None and not reply.parameters.lockstep
    finally:
        await connection.close()
        task.cancel()
        emu.close()


def test_the_returning_led_is_repeated_on_the_target_until_the_simulator_shows_it() -> None:
    # At CycleTime 10 a robot lost its return (score 106, returning_time 0): the one
    # ReturningLed pulse reached the simulator a cycle late, with the robot already off the
    # target.  Now it goes again every cycle on the target until the simulator's Leds
    # (in its Measures) show it taken there; off the target it is never sent.
    connection = CiberRatoConnection(ClientConfig(), MonotonicClock())

    def cycle(time: int, ground: int, returning_shown: bool = False) -> tuple[bool, bool]:
        return _leds_at(connection, time, ground, visiting=time == 11, returning=returning_shown)

    assert cycle(10, 0) == (True, False)  # on the target: the visit first, alone
    assert cycle(11, 0) == (False, True)  # the visit shown taken: the return
    assert cycle(12, 0) == (False, True)  # not shown taken yet: again
    assert cycle(13, -1) == (False, False)  # off the target: it would not count
    assert cycle(14, 0) == (False, True)
    assert cycle(15, 0, returning_shown=True) == (False, False)  # taken: done
    assert cycle(16, 0) == (False, False)
    assert connection.leds_sent["returning"] == 11


def _leds_at(
    connection: CiberRatoConnection, time: int, ground: int, *, visiting: bool, returning: bool
) -> tuple[bool, bool]:
    """The LEDs the connection gives for a Measures of ``time`` whose Leds show these."""
    connection._last = Measures(
        time, False, 0.0, ground, (None,) * 4, None,
        Leds(visiting=visiting, returning=returning), False, False,
    )  # fmt: skip
    leds = connection._leds_now()
    return leds.visiting, leds.returning


def test_the_visit_is_repeated_until_the_simulator_shows_it_and_the_return_waits_for_it() -> None:
    # A stalled laptop answered the VisitingLed pulse late; the next answer's VisitingLed Off
    # reached the simulator in the same tick and the visit never counted.  The ReturningLed
    # that followed made the simulator end the robot's run on the spot (FINISHED: it never
    # moved again, a 250 s timeout).  Now the visit goes again, and the return waits for it.
    connection = CiberRatoConnection(ClientConfig(), MonotonicClock())

    def cycle(time: int, ground: int, shown: bool = False) -> tuple[bool, bool]:
        return _leds_at(connection, time, ground, visiting=shown, returning=False)

    assert cycle(20, 0) == (True, False)  # on the target: the visit
    assert cycle(21, 0) == (True, False)  # not shown: again, and no return yet
    assert cycle(22, -1) == (False, False)  # off the target it would cost 5 points a cycle
    assert cycle(23, 0) == (True, False)
    assert cycle(24, 0, shown=True) == (False, True)  # taken: now the return
    assert connection.leds_sent["visiting"] == 20 and connection.leds_sent["returning"] == 24


class _SentMeasures:
    """A robot's socket that keeps what the emulator sends it."""

    unreachable = False

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def send(self, data: bytes, _addr: object) -> None:
        self.sent.append(data)


def test_one_robots_lockstep_noise_does_not_depend_on_the_cycles_before_its_start() -> None:
    # Before the Start the cycles come on the timer and each draws the sensors' noise: a
    # loaded machine, slower to send the Start, had more of them, and one robot's lockstep
    # run on lab-8x8 (seed 1) came home in 1535 cycles instead of 1539.
    def after_the_start(cycles_before: int) -> list[tuple[object, ...]]:
        emu = Emulator(corridor(4), EmulatorConfig(port=0, lockstep=True, seed=3))
        pose = emu.poses[0]
        sock = _SentMeasures()
        angles = [math.radians(a) for a in DEFAULT_IR_ANGLES]
        body = Body(pose.x, pose.y, pose.theta)
        emu.robots[1] = Robot(1, "r", angles, body, Scorer(), ("x", 0), socket=sock)  # type: ignore[arg-type]
        for _ in range(cycles_before):
            emu.step()
        emu._pending.start = True
        sent_before = len(sock.sent)
        for _ in range(6):
            emu.step()
        ms = [parse_message(data) for data in sock.sent[sent_before:]]
        return [(m.time, m.ir, m.compass) for m in ms if isinstance(m, Measures)]

    soon = after_the_start(1)
    assert len(soon) == 6 and soon[-1][0] == 5
    assert after_the_start(7) == soon


async def test_a_lockstep_cycle_run_without_an_owed_answer_is_counted() -> None:
    # The one way left for a lockstep run to depend on the machine's speed: a robot silent
    # for ``lockstep_idle_s``.  A repeatability check reads the count to tell it apart.
    emu = Emulator(corridor(4), EmulatorConfig(port=0, lockstep=True, lockstep_idle_s=0.001))
    pose = emu.poses[0]
    robot = Robot(1, "r", [0.0] * 4, Body(pose.x, pose.y, 0.0), Scorer(), ("x", 0))
    emu.robots[1] = robot
    emu.state = RunState.RUNNING
    cycles = asyncio.create_task(emu.run())
    try:
        while emu.stats.cycles < 3:  # the robot never answers
            await asyncio.sleep(0.001)
    finally:
        emu.close()
        await asyncio.gather(cycles, return_exceptions=True)
    assert emu.stats.lockstep_timeouts >= 3  # each of those cycles ran on the time-out
    robot.end = True  # home: no longer waited for, so a silent cycle is no timeout
    emu._closed = False
    before = emu.stats.lockstep_timeouts
    cycles = asyncio.create_task(emu.run())
    try:
        while emu.stats.cycles < 6:
            await asyncio.sleep(0.001)
    finally:
        emu.close()
        await asyncio.gather(cycles, return_exceptions=True)
    assert emu.stats.lockstep_timeouts == before
