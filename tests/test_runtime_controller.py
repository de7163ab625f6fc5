"""The controller's state machine and the actor runtime's failure handling."""

import asyncio

import pytest

from pathfinder.clock import ManualClock
from pathfinder.maze_files import load_builtin
from pathfinder.mock import MockConnection, blank_frame
from pathfinder.runtime.controller import Controller, IllegalTransition, RunState
from pathfinder.runtime.source import Arena, RobotSource, SimSource
from pathfinder.types import Heading


class MockSource(RobotSource):
    kind = "mock"

    def __init__(self, factory) -> None:
        self.arena = Arena(3, 2, (0, 0), Heading.N)
        self.factory = factory
        self.connections: list[MockConnection] = []

    def connect(self, clock):
        conn = MockConnection(self.factory)
        self.connections.append(conn)
        return conn


def tiny_controller() -> Controller:
    return Controller(SimSource(load_builtin("tiny-3x2"), seed=1), clock=ManualClock())


async def test_start_stop_reset_any_number_of_times():
    c = tiny_controller()
    for _ in range(3):
        await c.start()
        assert c.state is RunState.RUNNING
        await asyncio.sleep(0)
        await c.stop()
        assert c.state is RunState.STOPPED
        await c.start()  # resumes the same run
        await c.stop()
        await c.reset()
        assert c.state is RunState.IDLE and c.session is None
    await c.aclose()


async def test_illegal_transitions_are_refused_with_a_reason():
    c = tiny_controller()
    with pytest.raises(IllegalTransition, match="cannot stop while idle"):
        await c.stop()
    await c.start()
    with pytest.raises(IllegalTransition, match="cannot start while running"):
        await c.start()
    with pytest.raises(IllegalTransition, match="cannot reset while running: stop the run first"):
        await c.reset()
    await c.aclose()


async def test_a_run_finishes_home_and_must_be_reset():
    c = tiny_controller()
    run_ids = []
    for _ in range(2):
        await c.start()
        await c.wait_finished()
        assert c.state is RunState.FINISHED
        assert c.snapshot()["phase"] == "home"
        with pytest.raises(IllegalTransition, match="reset to start a new one"):
            await c.start()
        run_ids.append(c.run_id)
        await c.reset()
    assert run_ids[0] != run_ids[1]
    await c.aclose()


async def test_estop_latches_until_reset():
    c = tiny_controller()
    await c.start()
    for _ in range(50):
        await asyncio.sleep(0)
    session = c.session
    await c.estop()
    assert c.state is RunState.ESTOPPED
    robot = session.connection.robot
    assert robot.estopped and not robot.armed and robot.motors == (0, 0)
    with pytest.raises(IllegalTransition):
        await c.start()
    await c.reset()
    assert c.state is RunState.IDLE
    await c.aclose()


async def test_a_failing_actor_stops_the_run_with_motors_at_zero():
    def frames(conn):
        if conn.frames_sent > 30:
            raise ValueError("sensor board on fire")
        return blank_frame(t_ms=conn.frames_sent * 40)

    source = MockSource(frames)
    c = Controller(source, clock=ManualClock())
    await c.start()
    await c.wait_finished()
    assert c.state is RunState.FAILED
    assert "sensor board on fire" in c.error
    assert source.connections[0].motors[-1][:2] == (0, 0)
    await c.reset()
    await c.aclose()


async def test_a_lost_link_pauses_and_nothing_resumes_by_itself():
    def frames(conn):
        return None if conn.frames_sent >= 20 else blank_frame(t_ms=conn.frames_sent * 40)

    source = MockSource(frames)
    c = Controller(source, clock=ManualClock())
    await c.start()
    await c.wait_finished()
    assert c.state is RunState.PAUSED
    conn = source.connections[0]
    assert conn.motors[-1][:2] == (0, 0)
    sent = len(conn.motors)
    for _ in range(20):
        await asyncio.sleep(0)
    assert len(conn.motors) == sent  # paused means paused
    await c.stop()
    assert c.state is RunState.STOPPED
    await c.aclose()


async def test_stale_sensor_data_makes_the_robot_stand_still():
    clock = ManualClock(10.0)

    def frames(conn):
        n = conn.frames_sent
        if n >= 80:
            return None
        late = 0.5 if n < 40 else 0.0  # the first 40 frames arrive half a second late
        return blank_frame(t_ms=n * 40, received_s=clock.now() - late)

    source = MockSource(frames)
    c = Controller(source, clock=clock)
    await c.start()
    await c.wait_finished()
    motors = source.connections[0].motors
    assert all(m[:2] == (0, 0) for m in motors[:40])
    assert any(m[:2] != (0, 0) for m in motors[40:80])  # fresh data: the explorer turns
    assert c.session.arbiter.stale_cycles == 40
    await c.aclose()


async def test_refused_arm_is_reported():
    source = MockSource(lambda conn: blank_frame())
    c = Controller(source, clock=ManualClock())
    from pathfinder.connection import Command, ConnectionError_

    orig = source.connect

    def refusing(clock):
        conn = orig(clock)
        conn.refuse.add(Command.ARM)
        return conn

    source.connect = refusing
    with pytest.raises(ConnectionError_, match="refused to arm"):
        await c.start()
    await c.aclose()
