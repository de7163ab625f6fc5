"""The controller's state machine and the actor runtime's failure handling."""

import asyncio

import pytest

from pathfinder.arena import Arena
from pathfinder.clock import ManualClock
from pathfinder.maze.files import load_builtin
from pathfinder.results import SourceKind
from pathfinder.runtime.controller import Controller, IllegalTransition, RunState
from pathfinder.runtime.source import RobotSource, SimSource
from pathfinder.testing.mock import MockConnection, blank_frame
from pathfinder.types import Heading


class MockSource(RobotSource):
    kind = SourceKind.MOCK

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
    outcomes = []
    for _ in range(3):
        for _ in range(4):  # stop and resume the same run a few times on the way
            await c.start()
            assert c.state is RunState.RUNNING
            for _ in range(200):
                await asyncio.sleep(0)
            await c.stop()
            assert c.state is RunState.STOPPED
            robot = c.session.connection.robot
            assert robot.motors == (0, 0)  # stopped means the wheels are commanded to zero
        await c.start()
        await c.wait_finished()
        assert c.state is RunState.FINISHED
        outcomes.append((c.snapshot()["phase"], c.session.agent.return_trail))
        await c.reset()
        assert c.state is RunState.IDLE and c.session is None
    assert outcomes[0][0] == "home"
    assert outcomes[0] == outcomes[1] == outcomes[2]  # the same run each time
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
    from pathfinder.connection import Command, RobotConnectionError

    orig = source.connect

    def refusing(clock):
        conn = orig(clock)
        conn.refuse.add(Command.ARM)
        return conn

    source.connect = refusing
    with pytest.raises(RobotConnectionError, match="refused to arm"):
        await c.start()
    await c.aclose()


class SlowSource(MockSource):
    """A robot whose connection takes a while, like a serial handshake."""

    def __init__(self, clock_gate: asyncio.Event) -> None:
        super().__init__(lambda conn: blank_frame(t_ms=conn.frames_sent * 40))
        self.gate = clock_gate

    def connect(self, clock):
        conn = super().connect(clock)
        original = conn.connect

        async def slow_connect() -> None:
            await self.gate.wait()
            await original()

        conn.connect = slow_connect
        return conn


async def test_estop_while_starting_wins():
    gate = asyncio.Event()
    source = SlowSource(gate)
    c = Controller(source, clock=ManualClock())
    starting = asyncio.create_task(c.start())
    await asyncio.sleep(0)
    await c.estop()
    gate.set()
    with pytest.raises(IllegalTransition, match="estopped"):
        await starting
    assert c.state is RunState.ESTOPPED
    from pathfinder.connection import Command

    assert Command.ESTOP in source.connections[0].commands
    assert all(m[:2] == (0, 0) for m in source.connections[0].motors)
    await c.reset()
    assert c.state is RunState.IDLE
    await c.aclose()


async def test_estop_while_stopping_stays_estopped():
    c = tiny_controller()
    await c.start()
    stopping = asyncio.create_task(c.stop())
    await asyncio.sleep(0)
    await c.estop()
    await stopping
    assert c.state is RunState.ESTOPPED
    with pytest.raises(IllegalTransition):
        await c.start()
    await c.aclose()


async def test_stale_data_stops_a_moving_robot_at_once():
    clock = ManualClock(10.0)

    def frames(conn):
        n = conn.frames_sent
        if n >= 160:
            return None
        # an open corridor ahead; from frame 120 on, every frame arrives 0.5 s late.  The
        # odometry stands still, so the robot is commanded to turn (and turn) towards its
        # first look: wheels moving until the data goes stale.
        late = 0.5 if n >= 120 else 0.0
        return blank_frame(
            t_ms=n * 40, x_mm=0, ir_left=390, ir_right=390, received_s=clock.now() - late
        )

    source = MockSource(frames)
    c = Controller(source, clock=clock)
    await c.start()
    await c.wait_finished()
    motors = source.connections[0].motors
    assert any(abs(m[0]) + abs(m[1]) > 10 for m in motors[100:120])  # it was moving
    assert all(m[:2] == (0, 0) for m in motors[120:160])  # the first stale frame stops it
    await c.aclose()


async def test_estop_zeroes_motors_first_and_says_when_the_robot_did_not_confirm():
    from pathfinder.connection import Command, LinkLost

    source = MockSource(lambda conn: blank_frame(t_ms=conn.frames_sent * 40))
    c = Controller(source, clock=ManualClock())
    await c.start()
    for _ in range(100):
        await asyncio.sleep(0)
    conn = source.connections[0]
    sent_before = len(conn.motors)
    original = conn.command

    async def flaky(command):
        if command is Command.ESTOP:
            assert conn.motors[-1][:2] == (0, 0), "motors must be zero before ESTOP is even sent"
            raise LinkLost("no COMMAND_ACK for ESTOP after 6 tries")
        return await original(command)

    conn.command = flaky
    await c.estop()
    assert c.state is RunState.ESTOPPED
    assert "NOT confirmed" in c.error and "disarmed instead" in c.error
    assert conn.commands[-1] is Command.DISARM
    assert all(m[:2] == (0, 0) for m in conn.motors[sent_before:])
    await c.aclose()


async def test_prepare_connects_without_arming_so_the_link_shows_before_start():
    from pathfinder.connection import Command

    source = MockSource(lambda conn: blank_frame(t_ms=conn.frames_sent * 40))
    c = Controller(source, clock=ManualClock())
    await c.prepare()
    assert c.state is RunState.IDLE
    assert c.snapshot()["link"]["state"] == "live"
    assert source.connections[0].commands == []  # not armed: nothing may move yet
    await c.start()
    assert c.state is RunState.RUNNING and source.connections[0].commands == [Command.ARM]
    await c.stop()
    await c.reset()
    assert len(source.connections) == 2 and c.snapshot()["link"]["state"] == "live"  # again
    await c.aclose()


async def test_prepare_reports_an_unreachable_robot_and_start_tries_again():
    from pathfinder.connection import RobotConnectionError

    tries = []

    class Unplugged(MockSource):
        def connect(self, clock):
            conn = super().connect(clock)

            async def refuse() -> None:
                tries.append(1)
                raise RobotConnectionError("nothing on /dev/ttyUSB0")

            conn.connect = refuse
            return conn

    c = Controller(Unplugged(lambda conn: blank_frame()), clock=ManualClock())
    logs = c.hub.subscribe(types={"log"})
    await c.prepare()
    assert c.session is None and "cannot be reached" in logs.get_nowait()["message"]
    with pytest.raises(RobotConnectionError):
        await c.start()
    assert len(tries) == 2
    await c.aclose()
