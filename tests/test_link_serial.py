"""SerialConnection over a real pty against a robot played by the test (ScriptedRobot)."""

from __future__ import annotations

import asyncio
import random
from collections.abc import AsyncIterator

import pytest
from link_support import ScriptedRobot, raw_frame, sensors, wait_until

from pathfinder.clock import ManualClock
from pathfinder.connection import (
    Command,
    CommandResult,
    LinkLost,
    LinkState,
    RobotConnectionError,
)
from pathfinder.link.codec import encode
from pathfinder.link.config import LinkConfig
from pathfinder.link.port import open_serial
from pathfinder.link.serial_connection import SerialConnection
from pathfinder.link.timing import Backoff
from pathfinder.link.wire_messages import CommandMsg, Hello, HelloAck, Motors, Sensors


@pytest.fixture
async def robot() -> AsyncIterator[ScriptedRobot]:
    r = ScriptedRobot()
    yield r
    r.close()


@pytest.fixture
def clock() -> ManualClock:
    return ManualClock(100.0)


@pytest.fixture
async def conn(robot: ScriptedRobot, clock: ManualClock) -> AsyncIterator[SerialConnection]:
    c = SerialConnection(robot.path, LinkConfig(), clock, rng=random.Random(3))
    yield c
    await c.close()


async def connected(conn: SerialConnection) -> SerialConnection:
    await asyncio.wait_for(conn.connect(), 3)
    return conn


async def test_handshake_opens_with_a_delimiter_then_hello_then_disarms(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    assert robot.raw[0] == 0
    assert robot.messages == [Hello(1), CommandMsg(1, Command.DISARM)]
    status = conn.status()
    assert (status.state, status.boot_id, status.firmware, status.cycle_ms) == (
        LinkState.LIVE, 0x1234ABCD, 7, 40,
    )  # fmt: skip
    assert status.kind == "serial" and status.to_json()["state"] == "live"


async def test_another_protocol_version_is_an_error_naming_both(clock: ManualClock) -> None:
    robot = ScriptedRobot(version=2)
    conn = SerialConnection(robot.path, clock=clock)
    try:
        with pytest.raises(
            RobotConnectionError, match=r"speaks link protocol v2, this runtime speaks v1"
        ):
            await asyncio.wait_for(conn.connect(), 3)
        assert conn.status().state is LinkState.DISCONNECTED
    finally:
        await conn.close()
        robot.close()


async def test_a_silent_robot_gets_three_hellos_half_a_second_apart(clock: ManualClock) -> None:
    robot = ScriptedRobot(answer_hello=False)
    conn = SerialConnection(robot.path, clock=clock)
    task = asyncio.create_task(conn.connect())
    try:
        for n in (1, 2, 3):
            await wait_until(lambda n=n: len(robot.of(Hello)) == n)
            clock.advance(0.5)
        with pytest.raises(RobotConnectionError, match=r"no HELLO_ACK .* after 3 tries of 0.5 s"):
            await asyncio.wait_for(task, 3)
        assert len(robot.of(Hello)) == 3
    finally:
        await conn.close()
        robot.close()


async def test_a_missing_port_is_a_clear_error() -> None:
    conn = SerialConnection("/dev/no-such-robot")
    with pytest.raises(RobotConnectionError, match="cannot open /dev/no-such-robot"):
        await conn.connect()


async def test_commands_are_resent_every_100_ms_at_most_five_times(
    robot: ScriptedRobot, conn: SerialConnection, clock: ManualClock
) -> None:
    await connected(conn)
    robot.ack_after = {2: 2}  # ARM (cmd_id 2) is acknowledged on its third copy
    task = asyncio.create_task(conn.command(Command.ARM))
    for n in (1, 2):
        await wait_until(lambda n=n: len([m for m in robot.of(CommandMsg) if m.cmd_id == 2]) == n)
        clock.advance(0.1)
    assert await asyncio.wait_for(task, 3) is CommandResult.DONE
    assert robot.of(CommandMsg)[-3:] == [CommandMsg(2, Command.ARM)] * 3

    robot.answer_commands = False
    task = asyncio.create_task(conn.command(Command.ESTOP))
    for n in range(1, 7):
        await wait_until(lambda n=n: len([m for m in robot.of(CommandMsg) if m.cmd_id == 3]) == n)
        clock.advance(0.1)
    with pytest.raises(RobotConnectionError, match=r"did not acknowledge ESTOP .* after 6 sends"):
        await asyncio.wait_for(task, 3)
    counters = conn.status().counters
    assert (counters["commands_resent"], counters["commands_failed"]) == (2 + 5, 1)


async def test_motors_go_out_at_once_and_bad_values_are_refused(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    await conn.send_motors(40, -40.4)
    await wait_until(lambda: robot.of(Motors))
    assert robot.of(Motors) == [Motors(40, -40, 200)]
    with pytest.raises(ValueError, match=r"Motors\.left must be in -100…100, not 130"):
        await conn.send_motors(130, 0)


async def test_frames_carry_arrival_time_and_boot_and_go_stale(
    robot: ScriptedRobot, conn: SerialConnection, clock: ManualClock
) -> None:
    await connected(conn)
    msg = sensors(40, x_mm=5)
    robot.send(msg)
    frame = await asyncio.wait_for(conn.read_frame(), 3)
    assert (frame.x_mm, frame.received_s, frame.boot_id) == (5, 100.0, 0x1234ABCD)
    assert conn.status().state is LinkState.LIVE
    clock.advance(0.21)
    assert conn.status().state is LinkState.STALE
    robot.send(sensors(80))
    await asyncio.wait_for(conn.read_frame(), 3)
    assert conn.status().state is LinkState.LIVE


async def test_joining_mid_stream_and_garbage_before_the_first_frame(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    first, second, third = sensors(40), sensors(80), sensors(120)
    half = encode(first, 50)
    robot.write(half[12:])  # the tail of a frame the PC never saw the start of
    robot.send(first)
    robot.write(b"\x13\x37 line noise \xff\xfe")  # no delimiter: merges with the next frame
    robot.send(second)
    robot.send(third)
    got = [await asyncio.wait_for(conn.read_frame(), 3) for _ in range(2)]
    assert [f.t_ms for f in got] == [40, 120]
    c = conn.status().counters
    assert c["framing"] + c["crc"] + c["length"] == 2


async def test_zero_heavy_and_extreme_frames_cross_the_pty_intact(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    extremes = [
        Sensors(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),  # the body is nearly all 0x00
        Sensors(1, 0, 256, 0, 0, 2**31 - 1, -(2**31), -3142, 256, 65536, 0, 0),
        Sensors(2**32 - 1, 1023, 1023, 1023, 31, -1, -1, 3142, -1, -1, 31, 255),
    ]  # in time order: a robot clock that goes back means a reboot
    for msg in extremes:
        robot.send(msg, seq=0)  # seq 0 too: a zero in the header
    got = [await asyncio.wait_for(conn.read_frame(), 3) for _ in extremes]
    assert [Sensors.from_frame(f) for f in got] == extremes


async def test_oversize_unknown_and_wrong_length_frames_over_the_pty(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    robot.write(bytes(range(1, 256)) * 40)  # 10 kB without a delimiter
    robot.write(b"\x00" + raw_frame(0x99, 0, b"\x00\x00") + raw_frame(0x82, 1, bytes(30)))
    robot.send(sensors(40))
    frame = await asyncio.wait_for(conn.read_frame(), 3)
    assert frame.t_ms == 40
    c = conn.status().counters
    assert (c["oversize"], c["unknown"], c["length"]) == (1, 1, 1)
    assert conn.status().state is LinkState.LIVE


async def test_sequence_gaps_duplicates_and_wrap_over_the_pty(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    base = conn.status().counters["lost"]
    jump = (250 - robot.seq) % 256  # from the robot's last seq (the DISARM ack) to 250
    seqs = [250, 251, 253, 254, 255, 0, 1, 1, 4]  # lost: 252, 2, 3; seq 1 is sent twice
    for i, seq in enumerate(seqs):
        msg = sensors(1000 + 40 * (i - (i >= 7)))  # the repeat is byte-identical
        robot.send(msg, seq)
    got = [await asyncio.wait_for(conn.read_frame(), 3) for _ in range(len(seqs) - 1)]
    assert [f.t_ms for f in got] == [1000 + 40 * i for i in range(7)] + [1280]
    c = conn.status().counters
    assert (c["lost"] - base - jump, c["duplicate"]) == (3, 1)


async def test_a_burst_keeps_the_newest_frames_and_counts_the_rest(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    robot.write(b"".join(encode(sensors(40 * (i + 1)), i % 256) for i in range(300)))
    await wait_until(lambda: conn.status().counters["rx_ok"] >= 300 + 2)
    got = [await asyncio.wait_for(conn.read_frame(), 3) for _ in range(32)]
    assert got[-1].t_ms == 40 * 300
    assert [f.t_ms for f in got] == [40 * i for i in range(269, 301)]
    assert conn.status().counters["frames_dropped"] == 300 - 32


async def test_byte_by_byte_delivery(robot: ScriptedRobot, clock: ManualClock) -> None:
    class Trickle:
        """An opener whose protocol receives every byte in its own call."""

        async def __call__(self, path, baud, factory):  # type: ignore[no-untyped-def]
            def split() -> object:
                proto = factory()
                whole = proto.data_received
                proto.data_received = lambda data: [
                    whole(data[i : i + 1]) for i in range(len(data))
                ]
                return proto

            return await open_serial(path, baud, split)

    conn = SerialConnection(robot.path, clock=clock, opener=Trickle())
    try:
        await connected(conn)
        for i in range(5):
            robot.send(sensors(40 * (i + 1), y_mm=-i))
        got = [await asyncio.wait_for(conn.read_frame(), 3) for _ in range(5)]
        assert [(f.t_ms, f.y_mm) for f in got] == [(40 * (i + 1), -i) for i in range(5)]
    finally:
        await conn.close()


async def test_link_loss_is_raised_once_then_reconnects_after_back_off_and_stays_disarmed(
    robot: ScriptedRobot, conn: SerialConnection, clock: ManualClock
) -> None:
    await connected(conn)
    robot.send(sensors(40))
    await asyncio.wait_for(conn.read_frame(), 3)
    hellos = len(robot.of(Hello))
    reader = asyncio.create_task(conn.read_frame())
    clock.advance(1.0)  # the robot says nothing for a second
    with pytest.raises(LinkLost, match=r"no valid frame for 1\.00 s"):
        await asyncio.wait_for(reader, 3)
    assert conn.status().state is LinkState.LOST
    with pytest.raises(LinkLost):
        await conn.command(Command.ARM)
    await conn.send_motors(0, 0)  # dropped, not raised: the runtime writes zeros while paused
    expected = Backoff(LinkConfig(), random.Random(3)).next_delay()
    assert 0.2 <= expected <= 0.25
    clock.advance(expected - 0.01)
    await asyncio.sleep(0.05)  # a wrong reconnect would have reopened and sent HELLO by now
    assert len(robot.of(Hello)) == hellos
    clock.advance(0.01)
    await wait_until(lambda: conn.status().state is LinkState.LIVE)
    assert len(robot.of(Hello)) == hellos + 1
    assert robot.of(CommandMsg)[-1].command == Command.DISARM
    assert conn.status().reconnects == 1 and not conn.boot_changed
    robot.send(sensors(80))
    assert (await asyncio.wait_for(conn.read_frame(), 3)).t_ms == 80  # no second LinkLost
    assert robot.of(Motors) == [Motors(0, 0, 200)]  # the stop sent at the loss, nothing else


async def test_a_fragment_left_by_a_lost_link_does_not_swallow_the_next_hello_ack(
    robot: ScriptedRobot, conn: SerialConnection, clock: ManualClock
) -> None:
    """The cable came out mid-frame; the reopened port's first HELLO_ACK gets through.

    Opening a port flushes its input, so the robot's opening delimiter may be gone:
    the PC's decoder must not carry the old port's fragment into the new one.
    """
    await connected(conn)
    half = encode(sensors(40), 0)[:12]
    robot.write(half)
    await wait_until(lambda: len(conn._decoder._segment) == len(half))  # it arrived
    clock.advance(1.0)
    await wait_until(lambda: conn.status().state is LinkState.LOST)
    hellos = len(robot.of(Hello))
    clock.advance(0.25)  # the first reopen; no HELLO is ever resent (the clock stays put)
    await wait_until(lambda: conn.status().state is LinkState.LIVE)
    assert len(robot.of(Hello)) == hellos + 1


async def test_a_new_boot_id_after_reconnecting_is_flagged(
    robot: ScriptedRobot, conn: SerialConnection, clock: ManualClock
) -> None:
    await connected(conn)
    robot.boot_id = 0xBEEF
    clock.advance(1.0)
    await wait_until(lambda: conn.status().state is LinkState.LOST)
    clock.advance(0.25)
    await wait_until(lambda: conn.status().state is LinkState.LIVE)
    assert conn.boot_changed and conn.status().boot_id == 0xBEEF
    robot.send(sensors(40))
    with pytest.raises(LinkLost):
        await asyncio.wait_for(conn.read_frame(), 3)
    assert (await asyncio.wait_for(conn.read_frame(), 3)).boot_id == 0xBEEF
    conn.clear_boot_changed()
    assert not conn.boot_changed


async def test_close_stops_the_robot_and_ends_reads(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    reader = asyncio.create_task(conn.read_frame())
    await conn.close()
    with pytest.raises(RobotConnectionError, match="closed"):
        await asyncio.wait_for(reader, 3)
    await wait_until(
        lambda: robot.of(Motors) and robot.of(CommandMsg)[-1].command == Command.DISARM
    )
    assert robot.of(Motors)[-1] == Motors(0, 0, 200)
    assert conn.status().state is LinkState.CLOSED
    await conn.close()  # twice is fine
    with pytest.raises(RobotConnectionError):
        await conn.connect()


async def test_a_hello_ack_without_a_hello_is_ignored(
    robot: ScriptedRobot, conn: SerialConnection
) -> None:
    await connected(conn)
    robot.send(HelloAck(1, 9, 0x5555, 20))
    robot.send(sensors(40))
    assert (await asyncio.wait_for(conn.read_frame(), 3)).boot_id == 0x1234ABCD
    assert conn.status().cycle_ms == 40
