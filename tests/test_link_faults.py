"""The serial path under a bad cable: noise, a pulled plug, a one-way break (real ptys)."""

from __future__ import annotations

import asyncio
import errno
import random

import pytest
from link_support import ROBOT_SIDES, emulator_for, settle, wait_until

from pathfinder.clock import ManualClock, MonotonicClock
from pathfinder.config import NoiseConfig, SimConfig
from pathfinder.connection import Command, CommandResult, LinkLost, LinkState
from pathfinder.link.config import FirmwareConfig, LinkConfig
from pathfinder.link.port import open_serial
from pathfinder.link.relay import Direction, FaultConfig, Relay
from pathfinder.link.serial_connection import SerialConnection
from pathfinder.link.timing import Backoff
from pathfinder.link.wire_messages import Message, Sensors
from pathfinder.maze.files import resolve_maze

MAZE = resolve_maze("8x8-loops-a")
QUIET = SimConfig(noise=NoiseConfig.preset("none"))
CYCLE = QUIET.robot.cycle_ms / 1000


@pytest.mark.parametrize("side", ROBOT_SIDES)
async def test_a_noisy_cable_loses_frames_but_never_delivers_a_corrupt_one(side: str) -> None:
    relay = Relay(
        to_pc=FaultConfig(drop=0.002, insert=0.001, duplicate=0.001, flip=0.002),
        to_robot=FaultConfig(drop=0.004, insert=0.002, duplicate=0.002, flip=0.004),
        seed=11,
    )
    # This test is about corruption, not link loss: on a loaded CI machine a
    # one-second scheduling stall must not count as a lost link on either side.
    patient = 10.0
    emulator = emulator_for(
        side,
        MAZE,
        QUIET,
        seed=2,
        clock=MonotonicClock(),
        config=FirmwareConfig(link_loss_s=patient),
    )
    sent: dict[int, Sensors] = {}

    def tap(msg: Message) -> None:
        if isinstance(msg, Sensors):
            sent[msg.t_ms] = msg

    emulator.firmware.on_send = tap
    await emulator.open_port(relay.robot_path, 115200)
    emulator.start()
    conn = SerialConnection(relay.pc_path, LinkConfig(link_loss_s=patient))
    try:
        await asyncio.wait_for(conn.connect(), 5)
        assert await conn.command(Command.ARM) is CommandResult.DONE
        delivered = []
        for _ in range(60):  # about 2.4 s of robot time
            frame = await asyncio.wait_for(conn.read_frame(), 2)
            delivered.append(frame)
            assert Sensors.from_frame(frame) == sent[frame.t_ms]  # bit for bit what was sent
            await conn.send_motors(20, 20)
        span = (delivered[-1].t_ms - delivered[0].t_ms) // 40 + 1
        assert len(delivered) >= 0.7 * span
        c = conn.status().counters
        assert sum(relay.faults[Direction.TO_PC].counts.values()) > 0
        assert c["crc"] + c["framing"] + c["length"] + c["unknown"] + c["oversize"] > 0
        assert c["lost"] > 0
        assert emulator.robot.armed and conn.status().state in (LinkState.LIVE, LinkState.STALE)
    finally:
        await conn.close()
        await emulator.stop()
        relay.close()


@pytest.mark.parametrize("side", ROBOT_SIDES)
async def test_pulled_plug_mid_frame_backs_off_and_never_resumes_motion_by_itself(
    side: str,
) -> None:
    clock = ManualClock()
    emulator = emulator_for(side, MAZE, QUIET, seed=5, clock=clock)
    emulator.open_pty()
    emulator.start()
    plugged = True
    opens: list[float] = []

    async def opener(path, baud, factory):  # type: ignore[no-untyped-def]
        opens.append(clock.now())
        if not plugged:
            raise OSError(errno.ENOENT, "No such file or directory", path)
        assert emulator.endpoint is not None
        return await open_serial(emulator.endpoint.path, baud, factory)

    conn = SerialConnection("/dev/robot", clock=clock, opener=opener, rng=random.Random(8))
    mirror = Backoff(LinkConfig(), random.Random(8))  # the delays the connection will draw
    fw = emulator.firmware
    try:
        await asyncio.wait_for(conn.connect(), 3)
        for reconnect in (1, 2):
            assert await conn.command(Command.ARM) is CommandResult.DONE
            for _ in range(3):
                clock.advance(CYCLE)
                await asyncio.wait_for(conn.read_frame(), 3)
                before = fw.received["Motors"]
                await conn.send_motors(50, 50)
                await wait_until(lambda before=before: fw.received["Motors"] > before)
            clock.advance(CYCLE)
            await asyncio.wait_for(conn.read_frame(), 3)
            assert emulator.robot.motors == (50, 50)

            # The cable comes out in the middle of a frame.
            assert emulator.endpoint is not None
            emulator.endpoint.write(Sensors(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 1, 112).pack()[:12])
            plugged = False
            emulator.unplug()
            try:
                await asyncio.wait_for(conn.read_frame(), 3)
                raise AssertionError("expected LinkLost")
            except LinkLost as exc:
                assert "port closed" in str(exc)
            motors_sent = fw.received["Motors"]

            # Three failed reopen attempts, each after a longer delay.
            t = clock.now()
            delays = []
            for _ in range(3):
                delay = mirror.next_delay()
                delays.append(delay)
                n = len(opens)
                clock.advance(t + delay - 0.005 - clock.now())
                await settle()
                assert len(opens) == n, "reopened before its back-off delay"
                clock.advance(0.005)
                await wait_until(lambda n=n: len(opens) == n + 1)
                t = clock.now()
            assert 0.2 <= delays[0] <= 0.25 and 0.3 <= delays[1] <= 0.5 <= 0.6 <= delays[2] <= 1
            # Meanwhile the robot stopped itself: watchdog, then link loss.
            assert emulator.robot.motors == (0, 0) and not emulator.robot.armed
            assert conn.status().state is LinkState.LOST

            # Plugged back in (a new device node): the next attempt succeeds.
            emulator.open_pty()
            plugged = True
            delay = mirror.next_delay()
            clock.advance(t + delay - clock.now())
            await wait_until(lambda: conn.status().state is LinkState.LIVE)
            mirror.reset()
            assert conn.status().reconnects == reconnect
            for _ in range(5):
                clock.advance(CYCLE)
                frame = await asyncio.wait_for(conn.read_frame(), 3)  # no second LinkLost
            assert not emulator.robot.armed and emulator.robot.motors == (0, 0)
            assert fw.received["Motors"] == motors_sent  # nothing was sent on our behalf
            assert frame.boot_id == emulator.robot.boot_id and not conn.boot_changed
    finally:
        await conn.close()
        await emulator.stop()


@pytest.mark.parametrize("side", ROBOT_SIDES)
async def test_a_one_way_break_still_ends_disarmed_after_reconnecting(side: str) -> None:
    clock = ManualClock()
    relay = Relay()
    emulator = emulator_for(side, MAZE, QUIET, seed=6, clock=clock)
    await emulator.open_port(relay.robot_path, 115200)
    emulator.start()
    conn = SerialConnection(relay.pc_path, clock=clock, rng=random.Random(4))
    mirror = Backoff(LinkConfig(), random.Random(4))
    fw = emulator.firmware
    try:
        await asyncio.wait_for(conn.connect(), 3)
        await conn.command(Command.ARM)
        clock.advance(CYCLE)
        await asyncio.wait_for(conn.read_frame(), 3)
        await conn.send_motors(40, 40)
        await wait_until(lambda: fw.received["Motors"] == 1)
        relay.cut.add(Direction.TO_PC)  # the robot still hears us; we no longer hear it
        reader = asyncio.create_task(conn.read_frame())
        for n in range(25):  # a runtime that commands zero while its frames are stale
            await conn.send_motors(0, 0)
            await wait_until(lambda n=n: fw.received["Motors"] == n + 2)
            clock.advance(CYCLE)
            await settle()
        try:
            await asyncio.wait_for(reader, 3)
            raise AssertionError("expected LinkLost")
        except LinkLost:
            pass
        # The robot kept hearing us, so it is still armed: only the PC knows of the loss.
        assert emulator.robot.motors == (0, 0) and emulator.robot.armed
        await wait_until(lambda: fw.received["Motors"] == 27)  # the stop sent at the loss
        motors = fw.received["Motors"]
        hellos = fw.received["Hello"]
        clock.advance(mirror.next_delay())  # reopen, HELLO — answered into the void
        for n in (1, 2, 3):
            await wait_until(lambda n=n: fw.received["Hello"] == hellos + n)
            clock.advance(0.5)
        await wait_until(lambda: "attempt 2" in conn.status().detail)
        relay.cut.clear()
        clock.advance(mirror.next_delay())
        await wait_until(lambda: conn.status().state is LinkState.LIVE)
        assert fw.link_losses == 0  # the robot never went a second without hearing us …
        assert not emulator.robot.armed  # … so it was the DISARM after the handshake
        assert fw.received["Motors"] == motors
    finally:
        await conn.close()
        await emulator.stop()
        relay.close()
