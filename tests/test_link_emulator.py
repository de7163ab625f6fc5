"""The emulated firmware: its protocol rules alone, then driven by SerialConnection over a pty."""

from __future__ import annotations

import asyncio
import itertools
import re
import signal
import sys
from collections.abc import AsyncIterator

import pytest
from link_support import ROBOT_SIDES, emulator_for, wait_until
from process_support import interruptible

from pathfinder.clock import ManualClock
from pathfinder.config import NoiseConfig, SimConfig
from pathfinder.connection import Command, CommandResult, LinkLost, LinkState, RobotStatus
from pathfinder.link.codec import Decoder, encode
from pathfinder.link.emulator import Emulator
from pathfinder.link.firmware import Firmware
from pathfinder.link.firmware_bridge import FirmwareEmulator
from pathfinder.link.serial_connection import SerialConnection
from pathfinder.link.wire_messages import (
    CommandAck,
    CommandMsg,
    Hello,
    HelloAck,
    LinkStats,
    Message,
    Motors,
    Sensors,
)
from pathfinder.maze.files import resolve_maze
from pathfinder.robots.mr32 import SensorFrame
from pathfinder.sim.robot import SimRobot

MAZE = resolve_maze("8x8-loops-a")
QUIET = SimConfig(noise=NoiseConfig.preset("none"))
CYCLE = QUIET.robot.cycle_ms / 1000


class Bench:
    """A firmware with its output decoded into a list, and a PC that numbers its frames."""

    def __init__(self) -> None:
        self.clock = ManualClock()
        self.robot = SimRobot(MAZE, QUIET, seed=1)
        self._out = Decoder()
        self.sent: list[Message] = []
        self.fw = Firmware(self.robot, self.clock, lambda b: self.sent.extend(self._out.feed(b)))
        self._seq = 0

    def pc(self, *msgs: Message, check: bool = True) -> None:
        for m in msgs:
            self.fw.feed(encode(m, self._seq, check=check))
            self._seq = (self._seq + 1) & 0xFF

    def ticks(self, n: int) -> None:
        for _ in range(n):
            self.clock.advance(CYCLE)
            self.fw.tick()

    def of(self, cls: type) -> list:  # type: ignore[type-arg]
        return [m for m in self.sent if isinstance(m, cls)]


def test_sensors_every_cycle_even_disarmed_and_link_stats_once_a_second() -> None:
    b = Bench()
    b.ticks(50)  # two seconds
    frames = b.of(Sensors)
    assert [f.t_ms for f in frames] == [40 * (i + 1) for i in range(50)]
    assert all(f.status & RobotStatus.ARMED == 0 for f in frames)
    assert len(b.of(LinkStats)) == 2


def test_hello_is_answered_even_for_another_version() -> None:
    b = Bench()
    b.pc(Hello(1), Hello(9))
    assert b.of(HelloAck) == [HelloAck(1, 1, b.robot.boot_id, 40)] * 2


def test_a_resent_command_is_acknowledged_again_but_applied_once() -> None:
    b = Bench()
    applied: list[int] = []
    real = b.robot.command
    b.robot.command = lambda c: applied.append(c) or real(c)  # type: ignore[method-assign]
    b.pc(CommandMsg(5, Command.ARM), CommandMsg(5, Command.ARM), CommandMsg(6, Command.DISARM))
    b.pc(CommandMsg(5, Command.ARM))  # not "right after" any more: a new command
    assert b.of(CommandAck) == [CommandAck(i, 0) for i in (5, 5, 6, 5)]
    assert applied == [Command.ARM, Command.DISARM, Command.ARM]
    b.pc(CommandMsg(7, 42))
    assert b.of(CommandAck)[-1] == CommandAck(7, CommandResult.UNKNOWN)


def test_link_loss_disarms_after_one_silent_second() -> None:
    b = Bench()
    b.pc(CommandMsg(1, Command.ARM))
    b.ticks(24)
    assert b.robot.armed  # 0.96 s without a frame
    b.ticks(1)
    assert not b.robot.armed and b.fw.link_losses == 1


def test_motors_are_clamped_and_a_long_ttl_is_capped_at_one_second() -> None:
    b = Bench()
    b.pc(CommandMsg(1, Command.ARM), Motors(120, -128, 5000), check=False)
    b.ticks(1)
    assert b.robot.motors == (100, -100)
    for _ in range(5):  # keep the link (not the motors) alive with HELLOs
        b.pc(Hello())
        b.ticks(6)
    assert b.robot.motors == (0, 0) and b.robot.watchdog_tripped  # 1.2 s > capped ttl of 1 s
    assert b.robot.armed


async def test_run_ticks_on_deadlines_without_drift() -> None:
    b = Bench()
    task = asyncio.create_task(b.fw.run())
    try:
        await asyncio.sleep(0)
        for step in (0.013, 0.05, 0.3, 0.001, 0.636):  # 1.0 s in uneven steps
            b.clock.advance(step)
            for _ in range(30):
                await asyncio.sleep(0)
        assert len(b.of(Sensors)) == 25
    finally:
        task.cancel()


# -- over a pty, with the real SerialConnection --------------------------------------


@pytest.fixture(params=ROBOT_SIDES)
async def rig(
    request: pytest.FixtureRequest,
) -> AsyncIterator[tuple[Emulator | FirmwareEmulator, SerialConnection, ManualClock]]:
    clock = ManualClock()
    emulator = emulator_for(request.param, MAZE, QUIET, seed=3, clock=clock)
    path = emulator.open_pty()
    emulator.start()
    conn = SerialConnection(path, clock=clock)
    await asyncio.wait_for(conn.connect(), 3)
    yield emulator, conn, clock
    await conn.close()
    await emulator.stop()


async def cycle(clock: ManualClock, conn: SerialConnection) -> SensorFrame:
    clock.advance(CYCLE)
    return await asyncio.wait_for(conn.read_frame(), 3)


async def drive(
    emulator: Emulator | FirmwareEmulator, conn: SerialConnection, left: int, right: int
) -> None:
    """Send MOTORS and wait until the robot has them, so the next tick applies them."""
    before = emulator.firmware.received["Motors"]
    await conn.send_motors(left, right)
    await wait_until(lambda: emulator.firmware.received["Motors"] > before)


async def test_estop_latches_until_clear_and_arm_is_refused_meanwhile(rig) -> None:  # type: ignore[no-untyped-def]
    emulator, conn, clock = rig
    assert await conn.command(Command.ARM) is CommandResult.DONE
    assert (await cycle(clock, conn)).status & RobotStatus.ARMED
    assert await conn.command(Command.ESTOP) is CommandResult.DONE
    assert await conn.command(Command.ARM) is CommandResult.REFUSED
    await drive(emulator, conn, 50, 50)
    frame = await cycle(clock, conn)
    assert frame.status & RobotStatus.ESTOP and not frame.status & RobotStatus.ARMED
    assert emulator.robot.motors == (0, 0) and frame.ticks_left == 0
    assert await conn.command(Command.CLEAR_ESTOP) is CommandResult.DONE
    frame = await cycle(clock, conn)
    assert not frame.status & (RobotStatus.ESTOP | RobotStatus.ARMED)  # cleared, still disarmed
    assert await conn.command(Command.ARM) is CommandResult.DONE


async def test_starved_motors_stop_within_ttl(rig) -> None:  # type: ignore[no-untyped-def]
    emulator, conn, clock = rig
    await conn.command(Command.ARM)
    for _ in range(5):
        await drive(emulator, conn, 60, 60)
        await cycle(clock, conn)
    assert emulator.robot.motors == (60, 60)
    # The runtime stalls: no more MOTORS. 200 ms is five cycles.
    frames = [await cycle(clock, conn) for _ in range(5)]
    assert emulator.robot.motors == (0, 0)
    assert frames[-1].status & RobotStatus.WATCHDOG and frames[-1].status & RobotStatus.ARMED
    assert not frames[0].status & RobotStatus.WATCHDOG
    for _ in range(20):
        await cycle(clock, conn)
    assert not emulator.robot.armed  # a second without any frame: the robot disarmed itself
    await wait_until(lambda: conn.status().counters.get("robot_watchdog_trips") == 1)


async def test_a_reboot_mid_run_is_detected_and_odometry_starts_over(rig) -> None:  # type: ignore[no-untyped-def]
    emulator, conn, clock = rig
    old_boot = conn.status().boot_id
    await conn.command(Command.ARM)
    for _ in range(15):
        await drive(emulator, conn, 60, 60)
        frame = await cycle(clock, conn)
    assert frame.x_mm > 100
    pose = emulator.robot.world.true_pose
    emulator.reboot()
    clock.advance(CYCLE)
    with pytest.raises(LinkLost, match="reboot"):
        await asyncio.wait_for(conn.read_frame(), 3)
    await wait_until(lambda: conn.status().state is LinkState.LIVE)
    assert conn.boot_changed
    assert conn.status().boot_id == emulator.robot.boot_id != old_boot
    after = await cycle(clock, conn)
    assert after.boot_id == emulator.robot.boot_id
    assert after.t_ms < 200 and (after.x_mm, after.y_mm, after.ticks_left) == (0, 0, 0)
    assert not after.status & RobotStatus.ARMED
    assert emulator.robot.world.true_pose == pose  # it rebooted where it stood


async def test_the_cli_emulator_serves_a_pty_until_ctrl_c() -> None:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "pathfinder", "emulate", "--pty", "--seed", "4", "--noise", "none",
        preexec_fn=interruptible, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
    )  # fmt: skip
    try:
        line = (await asyncio.wait_for(proc.stdout.readline(), 20)).decode()  # type: ignore[union-attr]
        match = re.search(r"emulated robot on (\S+) — run: pathfinder serve --serial (\S+)", line)
        assert match and match[1] == match[2], line
        conn = SerialConnection(match[1])
        await asyncio.wait_for(conn.connect(), 5)
        frames = [await asyncio.wait_for(conn.read_frame(), 2) for _ in range(4)]
        assert [b.t_ms - a.t_ms for a, b in itertools.pairwise(frames)] == [40] * 3
        await conn.close()
        proc.send_signal(signal.SIGINT)
        assert await asyncio.wait_for(proc.wait(), 10) == 0
        rest = (await proc.stdout.read()).decode()  # type: ignore[union-attr]
        assert "emulator stopped after 1 boot(s)" in rest and "'Hello': 1" in rest
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()


async def test_the_cli_emulator_reports_a_bad_port_and_a_bad_maze() -> None:
    for args, words in (
        (["--port", "/dev/no-such-tty"], "cannot open /dev/no-such-tty"),
        (["--maze", "no-such-maze"], "no-such-maze: no such file"),
    ):
        proc = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "pathfinder", "emulate", *args,
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
        )  # fmt: skip
        _, err = await asyncio.wait_for(proc.communicate(), 20)
        assert proc.returncode == 2 and words in err.decode(), err


@pytest.mark.parametrize("side", ROBOT_SIDES)
async def test_lockstep_mode_runs_as_fast_as_the_runtime_answers(side: str) -> None:
    clock = ManualClock()
    emulator = emulator_for(side, MAZE, QUIET, seed=3, clock=clock)
    conn = SerialConnection(emulator.open_pty(), clock=clock)
    emulator.start(lockstep=True)
    try:
        await asyncio.wait_for(conn.connect(), 5)
        await conn.command(Command.ARM)
        loop = asyncio.get_running_loop()
        started = loop.time()
        frames = []
        for _ in range(250):  # ten simulated seconds
            frames.append(await asyncio.wait_for(conn.read_frame(), 3))
            await conn.send_motors(40, 40)
        assert loop.time() - started < 5
        steps = {b.t_ms - a.t_ms for a, b in itertools.pairwise(frames)}
        assert steps == {40} and frames[-1].received_s == pytest.approx(frames[-1].t_ms / 1000)
        assert frames[-1].x_mm > 1000  # it drove, on the commands it was sent
    finally:
        await conn.close()
        await emulator.stop()
