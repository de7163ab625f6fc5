"""SimConnection: lockstep time moves only when the runtime answers; real time follows the clock."""

from __future__ import annotations

import asyncio

import pytest

from pathfinder.clock import ManualClock
from pathfinder.config import SimConfig
from pathfinder.connection import (
    Command,
    CommandResult,
    LinkLost,
    LinkState,
    RobotConnectionError,
    RobotStatus,
)
from pathfinder.maze.model import Maze
from pathfinder.sim.connection import SimConnection
from pathfinder.sim.robot import SimRobot

MAZE = Maze.from_walls(1, 6, [])
CYCLE_S = SimConfig().robot.cycle_ms / 1000


def make(mode: str = "lockstep", speed: float = 1.0, start: float = 0.0) -> SimConnection:
    return SimConnection(
        SimRobot(MAZE, SimConfig(), seed=2), ManualClock(start), mode=mode, speed=speed
    )


async def spin(times: int = 5) -> None:
    for _ in range(times):
        await asyncio.sleep(0)


async def test_lockstep_first_frame_is_t0_and_reads_block_until_the_runtime_answers() -> None:
    conn = make(start=10.0)
    assert conn.status().state is LinkState.DISCONNECTED
    with pytest.raises(RobotConnectionError, match="before connect"):
        await conn.read_frame()
    await conn.connect()
    await conn.connect()  # idempotent
    assert conn.status().state is LinkState.LIVE
    first = await conn.read_frame()
    assert first.t_ms == 0 and first.received_s == 10.0
    pending = asyncio.ensure_future(conn.read_frame())
    await spin()
    assert not pending.done()  # no answer yet: simulated time stands still
    assert conn.clock.now() == 10.0
    await conn.send_motors(0, 0)
    frame = await asyncio.wait_for(pending, 1.0)
    assert frame.t_ms == 40
    assert frame.received_s == pytest.approx(10.0 + CYCLE_S)
    assert conn.clock.now() == pytest.approx(10.0 + CYCLE_S)


async def test_lockstep_time_advances_exactly_one_cycle_per_answer() -> None:
    conn = make()
    await conn.connect()
    assert await conn.command(Command.ARM) is CommandResult.DONE
    frame = await conn.read_frame()
    for i in range(1, 51):
        await conn.send_motors(60, 60)
        await conn.send_motors(60, 60)  # answering twice still buys one cycle
        frame = await conn.read_frame()
        assert frame.t_ms == 40 * i
        assert conn.clock.now() == pytest.approx(i * CYCLE_S)
    assert frame.status & RobotStatus.ARMED and frame.x_mm > 500
    assert conn.status().counters == {"frames": 51}
    assert conn.status().boot_id == conn.robot.boot_id
    assert conn.world is conn.robot.world


async def test_lockstep_sleepers_on_the_clock_wake_as_cycles_pass() -> None:
    conn = make()
    await conn.connect()
    await conn.read_frame()
    woke: list[float] = []

    async def timer() -> None:
        await conn.clock.sleep(0.1)
        woke.append(conn.clock.now())

    task = asyncio.ensure_future(timer())
    await spin()  # let the timer start sleeping at t = 0
    for _ in range(3):
        await conn.send_motors(0, 0)
        await conn.read_frame()
        await spin()
    await asyncio.wait_for(task, 1.0)  # guard only: it is already done
    assert woke == [pytest.approx(3 * CYCLE_S)]


async def test_close_stops_the_motors_wakes_a_blocked_reader_and_is_idempotent() -> None:
    conn = make()
    await conn.connect()
    await conn.command(Command.ARM)
    await conn.read_frame()
    await conn.send_motors(70, 70)
    await conn.read_frame()
    pending = asyncio.ensure_future(conn.read_frame())
    await spin()
    await conn.close()
    with pytest.raises(LinkLost):
        await pending
    await conn.close()
    assert conn.robot.motors == (0, 0) and not conn.robot.armed
    assert conn.status().state is LinkState.CLOSED
    with pytest.raises(LinkLost):
        await conn.send_motors(10, 10)


async def test_lockstep_needs_a_manual_clock_and_valid_options() -> None:
    from pathfinder.clock import MonotonicClock

    robot = SimRobot(MAZE, SimConfig(), seed=1)
    with pytest.raises(ValueError, match="ManualClock"):
        SimConnection(robot, MonotonicClock())
    with pytest.raises(ValueError, match="speed"):
        SimConnection(robot, ManualClock(), mode="realtime", speed=0)
    with pytest.raises(ValueError, match="mode"):
        SimConnection(robot, ManualClock(), mode="fast")  # type: ignore[arg-type]


async def test_realtime_waits_for_each_slot_and_for_the_answer_never_stepping_alone() -> None:
    conn = make("realtime", speed=2.0, start=5.0)  # 2x: one 40 ms cycle at most every 20 ms
    wall = conn.clock
    assert isinstance(wall, ManualClock) and conn.robot_clock() is not wall
    await conn.connect()
    first = await conn.read_frame()
    assert first.t_ms == 0 and first.received_s == 0.0  # robot time, from 0 as headless
    pending = asyncio.ensure_future(conn.read_frame())
    await spin()
    wall.advance(1.0)  # the runtime has not answered: however long, the world waits
    await spin()
    assert not pending.done() and conn.robot.world.t_ms == 0
    await conn.send_motors(0, 0)
    assert (await asyncio.wait_for(pending, 1.0)).t_ms == 40  # one cycle, no catching up
    assert conn.robot_clock().now() == pytest.approx(CYCLE_S)
    # In time: the next cycle waits for its slot, 20 ms of wall time after the last.
    await conn.send_motors(0, 0)
    pending = asyncio.ensure_future(conn.read_frame())
    await spin()
    assert not pending.done()
    assert wall.next_deadline() == pytest.approx(6.02)
    wall.advance(0.02)
    assert (await asyncio.wait_for(pending, 1.0)).t_ms == 80


async def test_realtime_says_the_speed_it_reached_when_the_machine_is_too_slow() -> None:
    conn = make("realtime", speed=10.0)  # a cycle every 4 ms asked
    wall = conn.clock
    assert isinstance(wall, ManualClock)
    await conn.connect()
    await conn.read_frame()
    for _ in range(100):  # the runtime takes 10 ms a cycle: 4x real time at most
        wall.advance(0.01)
        await conn.send_motors(0, 0)
        await conn.read_frame()
    status = conn.status()
    assert status.speed == {"asked": 10.0, "reached": pytest.approx(4.0), "kept": False}
    assert "reached x4" in status.detail and "cannot keep up" in status.detail
    assert conn.robot.world.t_ms == 100 * 40  # every cycle simulated, none skipped
