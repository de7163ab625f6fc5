"""The C firmware (firmware/): its C tests, its robot-side rules over a real pty, its
receive path under hostile bytes, its host binary, and `emulate --firmware`.

The rule and fault tests run against both robot sides (the Python emulator is the
reference) with the PC played byte by byte by the test and robot time on a
``ManualClock``; whole runs are in tests/test_link_run.py.
"""

from __future__ import annotations

import asyncio
import itertools
import re
import signal
import subprocess
import sys
from collections.abc import AsyncIterator
from pathlib import Path
from typing import TypeVar

import pytest
from cobs import cobs
from link_support import ROBOT_SIDES, c_firmware, emulator_for, raw_frame, wait_until
from process_support import interruptible

from pathfinder.clock import ManualClock
from pathfinder.config import NoiseConfig, SimConfig
from pathfinder.connection import Command, CommandResult, RobotStatus
from pathfinder.link.codec import Decoder, encode
from pathfinder.link.emulator import Emulator
from pathfinder.link.firmware_bridge import FIRMWARE_DIR, FirmwareEmulator
from pathfinder.link.port import Port, open_serial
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

MAZE = resolve_maze("8x8-loops-a")
QUIET = SimConfig(noise=NoiseConfig.preset("none"))
CYCLE = QUIET.robot.cycle_ms / 1000
M = TypeVar("M")


def test_the_c_unit_tests_and_a_short_fuzz_pass_under_asan_and_ubsan() -> None:
    """`make -C firmware test`: CRC and COBS vectors, message lengths, counters, rules,
    then 20 000 fuzzed streams through the decoder, all under the sanitizers."""
    c_firmware()  # skips without a toolchain
    done = subprocess.run(
        ["make", "-s", "-C", str(FIRMWARE_DIR), "test"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert re.search(r"unit tests: \d+ checks, 0 failed", done.stdout), done.stdout
    assert "no invariant broken" in done.stdout, done.stdout


def test_hal_mr32_compiles_against_the_mr32_calls_it_uses() -> None:
    """The robot's HAL cannot be built here; `make mr32-check` catches C mistakes in it."""
    c_firmware()
    done = subprocess.run(
        ["make", "-s", "-C", str(FIRMWARE_DIR), "mr32-check"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr


# -- a PC played by the test, byte by byte -----------------------------------------------


class Bench:
    """A robot side on a pty, a raw PC on its other end, and robot time in the test's hands."""

    def __init__(self, emulator: Emulator | FirmwareEmulator, clock: ManualClock) -> None:
        self.emulator, self.clock = emulator, clock
        self.decoder = Decoder()
        self.got: list[Message] = []
        self.seq = 0
        self.port: Port | None = None

    async def open(self) -> None:
        path = self.emulator.open_pty()
        self.emulator.start()
        self.port = await Port.open(open_serial, path, 115200, self._on_data)

    def _on_data(self, data: bytes) -> None:
        self.got.extend(self.decoder.feed(data))

    def of(self, cls: type[M]) -> list[M]:
        return [m for m in self.got if isinstance(m, cls)]

    def write(self, data: bytes) -> None:
        assert self.port is not None and self.port.write(data)

    async def send(self, msg: Message, *, check: bool = True) -> None:
        """One frame from the PC; returns once the robot has handled it."""
        kind = type(msg).__name__
        before = self.emulator.firmware.received[kind]
        self.write(encode(msg, self.seq, check=check))
        self.seq = (self.seq + 1) & 0xFF
        await wait_until(lambda: self.emulator.firmware.received[kind] > before)

    async def command(self, cmd_id: int, command: int) -> CommandAck:
        acks = len(self.of(CommandAck))
        await self.send(CommandMsg(cmd_id, command))
        await wait_until(lambda: len(self.of(CommandAck)) > acks)
        return self.of(CommandAck)[-1]

    async def cycles(self, n: int = 1) -> Sensors:
        """Let n cycles of robot time pass; returns the last SENSORS."""
        for _ in range(n):
            frames = len(self.of(Sensors))
            self.clock.advance(CYCLE)
            await wait_until(lambda frames=frames: len(self.of(Sensors)) > frames)
        return self.of(Sensors)[-1]

    async def close(self) -> None:
        if self.port is not None:
            await self.port.close(1.0)
        await self.emulator.stop()


@pytest.fixture(params=ROBOT_SIDES)
async def bench(request: pytest.FixtureRequest) -> AsyncIterator[Bench]:
    clock = ManualClock()
    b = Bench(emulator_for(request.param, MAZE, QUIET, seed=3, clock=clock), clock)
    await b.open()
    yield b
    await b.close()


# -- "What the robot must do", bullet by bullet ---------------------------------------------


async def test_boots_disarmed_and_reports_every_cycle_and_link_stats_each_second(
    bench: Bench,
) -> None:
    frames = [await bench.cycles() for _ in range(26)]  # nobody said a word
    assert [f.t_ms for f in frames] == [40 * (i + 1) for i in range(26)]
    assert all(f.status & RobotStatus.ARMED == 0 for f in frames)
    assert len(bench.of(LinkStats)) == 1 and bench.of(LinkStats)[0] == LinkStats(0, 0, 0, 0, 0, 0)
    assert frames[-1].ticks_left == frames[-1].ticks_right == 0 and frames[-1].battery_dv == 112


async def test_hello_is_answered_whatever_its_version(bench: Bench) -> None:
    await bench.send(Hello(1))
    await bench.send(Hello(9))
    await wait_until(lambda: len(bench.of(HelloAck)) == 2)
    boot_id = bench.emulator.robot.boot_id
    assert bench.of(HelloAck) == [HelloAck(1, 1, boot_id, 40)] * 2


async def test_motors_move_only_while_armed_and_are_clamped(bench: Bench) -> None:
    await bench.send(Motors(60, 60, 200))
    frame = await bench.cycles(2)
    assert frame.ticks_left == 0 and bench.emulator.robot.motors == (0, 0)  # disarmed
    assert (await bench.command(1, Command.ARM)) == CommandAck(1, CommandResult.DONE)
    await bench.send(Motors(120, -128, 200), check=False)
    assert bench.emulator.robot.motors == (100, -100)
    frame = await bench.cycles(2)
    assert frame.status & RobotStatus.ARMED and frame.ticks_left > 0 > frame.ticks_right


async def test_the_watchdog_stops_starved_motors_and_the_next_motors_clears_it(
    bench: Bench,
) -> None:
    await bench.command(1, Command.ARM)
    await bench.send(Motors(50, 50, 200))
    frames = [await bench.cycles() for _ in range(5)]  # 200 ms: five cycles
    assert [bool(f.status & RobotStatus.WATCHDOG) for f in frames] == [False] * 4 + [True]
    assert bench.emulator.robot.motors == (0, 0) and frames[-1].status & RobotStatus.ARMED
    stopped = (await bench.cycles(10)).ticks_left  # the wheels coast to a stop...
    assert (await bench.cycles(3)).ticks_left == stopped > frames[-1].ticks_left > 0  # ...and stay
    await bench.send(Motors(50, 50, 5000), check=False)  # a ttl beyond 1000 ms is capped at 1 s
    assert not (await bench.cycles()).status & RobotStatus.WATCHDOG
    for _ in range(4):  # keep the link, not the motors, alive
        await bench.send(Hello())
        await bench.cycles(6)
    assert (await bench.cycles()).status & RobotStatus.WATCHDOG  # 1.0 s < 25 cycles < 5000 ms
    assert bench.emulator.robot.watchdog_trips == 2


async def test_a_silent_second_disarms_the_robot(bench: Bench) -> None:
    await bench.command(1, Command.ARM)
    assert (await bench.cycles(24)).status & RobotStatus.ARMED  # 0.96 s without a frame
    assert not (await bench.cycles()).status & RobotStatus.ARMED
    assert bench.emulator.firmware.link_losses == 1
    # The last command was forgotten with the link: the same cmd_id is a new command.
    assert (await bench.command(1, Command.ARM)) == CommandAck(1, CommandResult.DONE)
    assert (await bench.cycles()).status & RobotStatus.ARMED


async def test_estop_latches_refuses_arm_and_clearing_does_not_rearm(bench: Bench) -> None:
    await bench.command(1, Command.ARM)
    await bench.send(Motors(40, 40, 200))
    assert (await bench.command(2, Command.ESTOP)).result == CommandResult.DONE
    assert bench.emulator.robot.motors == (0, 0)
    assert (await bench.command(3, Command.ARM)).result == CommandResult.REFUSED
    await bench.send(Motors(40, 40, 200))
    frame = await bench.cycles()
    assert frame.status & (RobotStatus.ESTOP | RobotStatus.ARMED) == RobotStatus.ESTOP
    assert bench.emulator.robot.motors == (0, 0)
    assert (await bench.command(4, Command.CLEAR_ESTOP)).result == CommandResult.DONE
    assert not (await bench.cycles()).status & (RobotStatus.ESTOP | RobotStatus.ARMED)
    assert (await bench.command(5, Command.ARM)).result == CommandResult.DONE
    assert (await bench.command(6, 42)) == CommandAck(6, CommandResult.UNKNOWN)


async def test_a_resent_command_is_acknowledged_again_but_applied_once(bench: Bench) -> None:
    await bench.command(1, Command.ARM)
    for _ in range(10):
        await bench.send(Motors(60, 60, 200))
        await bench.cycles()
    ticks = bench.of(Sensors)[-1].ticks_left
    assert (await bench.command(9, Command.RESET_ODOMETRY)).result == CommandResult.DONE
    after = await bench.cycles()
    assert after.x_mm < 30 and after.ticks_left >= ticks > 0  # the encoders keep counting
    for _ in range(10):
        await bench.send(Motors(60, 60, 200))
        far = await bench.cycles()
    assert far.x_mm > 100
    # The PC lost the ack and resends: acknowledged with the same result, not applied.
    assert (await bench.command(9, Command.RESET_ODOMETRY)) == CommandAck(9, 0)
    assert (await bench.cycles()).x_mm >= far.x_mm
    # A HELLO starts a new session: the same cmd_id is applied again.
    await bench.send(Hello())
    await bench.command(9, Command.RESET_ODOMETRY)
    assert (await bench.cycles()).x_mm < 30


@pytest.mark.parametrize("side", ROBOT_SIDES)
async def test_nobody_reading_the_port_drops_output_and_never_blocks_the_robot(side: str) -> None:
    cycles = 2500
    clock = ManualClock()
    emulator = emulator_for(side, MAZE, QUIET, seed=3, clock=clock)
    path = emulator.open_pty()
    emulator.start()
    await asyncio.sleep(0)  # its schedule starts at 0
    try:
        # 100 s of SENSORS (92 kB: more than the kernel's pty buffer) that nobody reads.
        for k in range(1, cycles + 1):
            clock.set(k * CYCLE)  # (not cycles additions of 0.04: their float error adds up)
            await asyncio.sleep(0)
        assert emulator.endpoint is not None and emulator.endpoint.tx_dropped > 100
        conn = SerialConnection(path, clock=clock)
        await asyncio.wait_for(conn.connect(), 5)  # the robot still answers at once
        clock.set((cycles + 1) * CYCLE)
        await wait_until(lambda: conn.status().counters["rx_ok"] > 2)
        frames = []
        while not frames or frames[-1].t_ms < (cycles + 1) * 40:
            frames.append(await asyncio.wait_for(conn.read_frame(), 3))
        assert frames[-1].t_ms == (cycles + 1) * 40  # its clock never stalled behind the line
        await conn.close()
    finally:
        await emulator.stop()


# -- the receive path under hostile bytes (the same counts on both robot sides) -----------

HOSTILE = [
    ("garbage", bytes(range(1, 40)) + b"\x00"),
    ("partial frame", encode(Hello(), 0)[:3] + encode(Hello(), 1)),
    ("oversize", b"\x55" * 300 + b"\x00"),
    ("duplicates", encode(Hello(), 2) * 3),
    ("unknown type", raw_frame(0x42, 3, b"\x01")),
    ("wrong length", raw_frame(0x02, 4, b"\x01\x02\x03")),
    ("bad crc", cobs.encode(b"\x01\x05\x01\x12\x34") + b"\x00"),
    ("broken cobs", b"\x09\x01\x02\x00"),
    ("flood", b"".join(encode(Motors(0, 0, 200), s & 0xFF) for s in range(6, 406))),
]


@pytest.mark.parametrize("side", ROBOT_SIDES)
async def test_hostile_bytes_are_dropped_and_counted_and_the_next_frame_gets_through(
    side: str,
) -> None:
    clock = ManualClock()
    b = Bench(emulator_for(side, MAZE, QUIET, seed=3, clock=clock), clock)
    await b.open()
    reference = Decoder()
    try:
        fw = b.emulator.firmware
        for _name, data in HOSTILE:
            for i in range(0, len(data), 512):  # as a PC's writes reach the line
                b.write(data[i : i + 512])
            reference.feed(data)
            expected = reference.counters.as_dict()
            await wait_until(lambda expected=expected: fw.decoder.counters.as_dict() == expected)
        c = reference.counters
        assert c.oversize >= 1 and c.duplicate == 2 and c.unknown == 1 and c.crc >= 1
        assert c.framing >= 1 and c.length >= 1 and c.rx_ok >= 400
        b.seq = 406 & 0xFF
        assert (await b.command(1, Command.ARM)) == CommandAck(1, CommandResult.DONE)
        await b.cycles(25)  # the robot's own report of what it received
        stats = b.of(LinkStats)[-1]
        counters = fw.decoder.counters
        assert (stats.rx_ok, stats.crc, stats.framing, stats.length, stats.lost) == (
            counters.rx_ok, counters.crc, counters.framing, counters.length, counters.lost,
        )  # fmt: skip
    finally:
        await b.close()


@pytest.mark.parametrize("seed", [1, 2])
async def test_the_c_firmware_sends_what_the_python_emulator_sends(seed: int) -> None:
    """One scripted session against both robot sides: every frame back is byte-identical."""
    c_firmware()
    streams = []
    for side in ROBOT_SIDES:
        clock = ManualClock()
        emulator = emulator_for(side, MAZE, SimConfig(), seed=seed, clock=clock)
        b = Bench(emulator, clock)
        await b.open()
        try:
            await b.command(1, Command.ARM)
            for i in range(60):
                await b.send(Motors(70, 70 - i, 200))
                await b.cycles()
            await b.command(2, Command.RESET_ODOMETRY)
            await b.cycles(8)  # the watchdog trips; nothing more is sent
            await b.command(3, Command.ESTOP)
            await b.cycles(30)  # a silent second: link loss
        finally:
            await b.close()
        streams.append(b.got)
    python, c = streams
    assert len(python) > 100 and python == c


# -- the host binary on its own: a pty and stand-in hardware --------------------------------


async def _start_host(*args: str) -> tuple[asyncio.subprocess.Process, str]:
    proc = await asyncio.create_subprocess_exec(
        str(c_firmware()), "--pty", *args,
        preexec_fn=interruptible, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
    )  # fmt: skip
    line = (await asyncio.wait_for(proc.stdout.readline(), 10)).decode()  # type: ignore[union-attr]
    match = re.fullmatch(r"firmware on (/dev/pts/\d+)\n", line)
    assert match, line
    return proc, match[1]


async def test_the_host_build_serves_a_pty_with_wheels_that_turn_as_commanded(
    tmp_path: Path,
) -> None:
    script = tmp_path / "walls.txt"
    script.write_text("# t_ms ir_left ir_front ir_right ground\n0 700 120 95 4\n")
    proc, path = await _start_host("--script", str(script))
    try:
        conn = SerialConnection(path)
        await asyncio.wait_for(conn.connect(), 5)
        assert conn.status().firmware == 1 and conn.status().cycle_ms == 40
        assert await conn.command(Command.ARM) is CommandResult.DONE
        frames = []
        for _ in range(15):
            frames.append(await asyncio.wait_for(conn.read_frame(), 2))
            await conn.send_motors(50, 50)
        # Stamped when read: a busy machine may poll a few ms late, but never off the grid.
        assert all(0 < b.t_ms - a.t_ms < 80 for a, b in itertools.pairwise(frames))
        assert abs(frames[-1].t_ms - frames[0].t_ms - 40 * 14) < 40
        last = frames[-1]
        assert (last.ir_left, last.ir_front, last.ir_right, last.ground) == (700, 120, 95, 4)
        assert last.status & RobotStatus.ARMED and last.ticks_left > 50 and last.x_mm > 10
        assert abs(last.y_mm) <= 1 and last.ticks_left == last.ticks_right
        await conn.close()  # it sends MOTORS 0 and DISARM on the way out
        proc.send_signal(signal.SIGINT)
        assert await asyncio.wait_for(proc.wait(), 10) == 0
        rest = (await proc.stdout.read()).decode()  # type: ignore[union-attr]
        assert "firmware stopped" in rest and "'Hello': 1" in rest and "'crc': 0" in rest
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--ir", "1,2"], "--ir: expected three ADC values"),
        (["--ground", "32"], "--ground 32: expected a whole number in 0..31"),
        (["--bogus", "1"], "--bogus: unknown option"),
        (["--port", "/dev/no-such-tty"], "cannot open /dev/no-such-tty"),
    ],
)
def test_the_host_build_refuses_bad_options_clearly(args: list[str], words: str) -> None:
    done = subprocess.run([str(c_firmware()), *args], capture_output=True, text=True, timeout=10)
    assert done.returncode == 2 and words in done.stderr, done.stderr


def test_a_bad_script_line_is_named(tmp_path: Path) -> None:
    script = tmp_path / "bad.txt"
    script.write_text("0 100 100 100 0\n40 100 2000 100 0\n")
    done = subprocess.run(
        [str(c_firmware()), "--script", str(script)], capture_output=True, text=True, timeout=10
    )
    assert done.returncode == 2 and f"{script}:2:" in done.stderr, done.stderr


# -- pathfinder emulate --firmware ------------------------------------------------------------


async def test_emulate_with_the_c_firmware_serves_a_pty_until_ctrl_c() -> None:
    binary = c_firmware()
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "pathfinder", "emulate", "--pty", "--firmware", str(binary),
        "--seed", "4", "--noise", "none",
        preexec_fn=interruptible, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
    )  # fmt: skip
    try:
        line = (await asyncio.wait_for(proc.stdout.readline(), 20)).decode()  # type: ignore[union-attr]
        match = re.search(r"emulated robot on (\S+) — run: pathfinder serve --serial (\S+)", line)
        assert match and match[1] == match[2], line
        conn = SerialConnection(match[1])
        await asyncio.wait_for(conn.connect(), 5)
        assert await conn.command(Command.ARM) is CommandResult.DONE
        frames = []
        for _ in range(10):
            frames.append(await asyncio.wait_for(conn.read_frame(), 2))
            await conn.send_motors(40, 40)
        assert {b.t_ms - a.t_ms for a, b in itertools.pairwise(frames)} <= {40, 80}
        assert frames[-1].ticks_left > 0 and frames[-1].status & RobotStatus.ARMED
        await conn.close()
        proc.send_signal(signal.SIGINT)
        assert await asyncio.wait_for(proc.wait(), 10) == 0
        rest = (await proc.stdout.read()).decode()  # type: ignore[union-attr]
        assert "emulator stopped after 1 boot(s)" in rest and "'Hello': 1" in rest, rest
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()


def _emulate(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pathfinder", "emulate", *args],
        capture_output=True, text=True, timeout=30,
    )  # fmt: skip


def test_emulate_names_a_firmware_path_that_is_not_a_program(tmp_path: Path) -> None:
    plain = tmp_path / "plain.txt"
    plain.write_text("not a program")
    for path in (tmp_path / "missing", plain):
        done = _emulate("--firmware", str(path))
        assert done.returncode == 2, done.stderr
        assert f"--firmware {path}: not an executable file" in done.stderr, done.stderr
    done = _emulate("--firmware", "/bin/false")  # a program, but not a firmware
    assert done.returncode == 2, done.stderr
    assert "the firmware process (false) exited with status 1" in done.stderr, done.stderr
    done = _emulate("--ciberrato", "--maze", "tiny-3x2", "--firmware", str(c_firmware()))
    assert done.returncode == 2 and "do not go with --ciberrato" in done.stderr, done.stderr


async def test_a_clock_moved_a_cycle_at_a_time_gets_a_report_every_cycle_for_a_long_run() -> None:
    """Twenty thousand float additions of 0.04 s fall behind k·0.04 by nanoseconds; the
    robot still reports on every cycle, never one cycle late (the emulator's own lockstep
    and a test's ``advance`` move time exactly this way)."""
    clock = ManualClock()
    emulator = Emulator(MAZE, QUIET, seed=3, clock=clock)
    reports: list[int] = []
    emulator.firmware.on_send = lambda m: reports.append(m.t_ms) if isinstance(m, Sensors) else None
    emulator.start()
    await asyncio.sleep(0)  # its schedule starts at 0
    try:
        late = 0
        for k in range(1, 20_001):
            clock.advance(CYCLE)
            await asyncio.sleep(0)
            late += len(reports) != k
        assert late == 0 and len(reports) == 20_000
        assert reports[-1] == 20_000 * 40
    finally:
        await emulator.stop()
