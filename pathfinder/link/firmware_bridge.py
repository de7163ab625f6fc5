"""The C firmware (``firmware/``) on our simulated world: an emulator whose robot side is real C.

``FirmwareEmulator`` has the interface of ``Emulator`` (open a pty or a port, start,
lockstep, reboot, unplug, ``robot`` and ``firmware`` views), but the robot side is the
host build of the C firmware, ``pathfinder-fw-host --world FD``, running in its own
process: it owns the pty and speaks link v1 on it with its own code, while this
module is its hardware.  Over a socket pair (records described in
``firmware/src/host_world.c``) the world sends its clock, one STEP per physics step,
answers the firmware's sensor reads from ``World.sensor_values`` and applies the
motor speeds and odometry resets the firmware reports.

The world is the one the Python robot side uses (``SimRobot``'s, same seed, same
draws), the firmware's cycle runs on the world's clock, and sensors are read only when
the firmware reads them, so for the same maze, seed and commands the C firmware and
``Firmware`` produce the same SENSORS.  Time comes from the injected clock, so tests
step it on a ``ManualClock`` exactly as they step the Python emulator.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import select
import socket
import struct
import subprocess
from collections import Counter
from collections.abc import Callable
from pathlib import Path

from pathfinder.clock import Clock, ManualClock, MonotonicClock
from pathfinder.config import SimConfig
from pathfinder.errors import UsageError
from pathfinder.link.codec import Decoder
from pathfinder.link.config import FirmwareConfig
from pathfinder.link.emulator import booted_robot
from pathfinder.link.wire_messages import Message
from pathfinder.maze.model import Maze
from pathfinder.sim.robot import SimRobot
from pathfinder.sim.world import World

FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"
"""The C sources in a checkout (the package's source tree sits beside them)."""
HOST_BINARY = FIRMWARE_DIR / "build" / "pathfinder-fw-host"

_REPORT = struct.Struct("<IbbB4III8II")
_VALUES = struct.Struct("<HHHBiihiiBB")
_STEP = struct.Struct("<II")
_RX_KEYS = ("Hello", "Motors", "CommandMsg", "other")
_COUNTER_KEYS = ("rx_ok", "oversize", "framing", "crc", "length", "unknown", "lost", "duplicate")
_REPLY_TIMEOUT_S = 5.0
"""Wall time the firmware process may take to answer one record (it takes microseconds)."""


class FirmwareError(RuntimeError):
    """The firmware process is missing, exited, or broke the world channel's protocol."""


def build_host_firmware(firmware_dir: Path = FIRMWARE_DIR) -> Path:
    """``make -C firmware host`` (a no-op when up to date); returns the binary's path."""
    try:
        done = subprocess.run(
            ["make", "-s", "-C", str(firmware_dir), "host"], capture_output=True, text=True
        )
    except FileNotFoundError as exc:
        raise FirmwareError("building the firmware needs make and a C compiler") from exc
    if done.returncode != 0:
        raise FirmwareError(f"make -C {firmware_dir} host failed:\n{done.stderr.strip()}")
    return firmware_dir / "build" / "pathfinder-fw-host"


class BridgedRobot:
    """What ``Emulator.robot`` offers, as the C firmware last reported it."""

    def __init__(self, robot: SimRobot) -> None:
        self.world: World = robot.world
        self.boot_id = robot.boot_id
        self.cycle_ms = robot.cycle_ms
        self.motors: tuple[int, int] = (0, 0)
        self.armed = False
        self.estopped = False
        self.watchdog_tripped = False
        self.watchdog_trips = 0


class BridgedFirmware:
    """What ``Emulator.firmware`` offers: the C firmware's counters, from its reports."""

    def __init__(self) -> None:
        self.received: Counter[str] = Counter()
        self.link_losses = 0
        self.boots = 0
        self.tx_dropped = 0
        self.on_send: Callable[[Message], None] | None = None
        """Called with every message the C firmware sends (its frames are tapped)."""
        self.decoder = Decoder()  # only its counters are used: the firmware's own


class _Line:
    """``Emulator.endpoint``'s part a test uses: the line's path, and raw bytes onto it."""

    def __init__(self, emulator: FirmwareEmulator, path: str) -> None:
        self._emulator = emulator
        self.path = path

    def write(self, data: bytes) -> None:
        self._emulator.write_line(data)

    @property
    def tx_dropped(self) -> int:
        """Frames the firmware dropped because the line would not take them."""
        return self._emulator.firmware.tx_dropped


class FirmwareEmulator:
    """The C firmware on a simulated robot, behind a pty or serial device it opens itself."""

    def __init__(
        self,
        maze: Maze,
        sim_config: SimConfig | None = None,
        seed: int = 1,
        *,
        binary: Path | str = HOST_BINARY,
        clock: Clock | None = None,
        config: FirmwareConfig | None = None,
        random_boot_id: bool = False,
    ) -> None:
        self.maze = maze
        self.sim_config = sim_config or SimConfig()
        self.seed = seed
        self.clock = clock or MonotonicClock()
        self.config = config or FirmwareConfig()
        self.random_boot_id = random_boot_id
        self.binary = Path(binary)
        self.firmware = BridgedFirmware()
        self.robot = BridgedRobot(self._new_robot(0))
        self.path: str | None = None
        self._physics_ms = self.sim_config.robot.physics_ms
        self._battery_dv = self.sim_config.battery_dv
        self._tap = Decoder()
        self._buf = bytearray()
        self._step_no = 0
        self._acked = 0
        self._plugged: tuple[bool, str] | None = None
        self._task: asyncio.Task[None] | None = None
        self._answered = asyncio.Event()
        self._reading: asyncio.AbstractEventLoop | None = None
        self._proc, self._sock = self._spawn()
        self._boot()

    # -- the process ------------------------------------------------------------

    def _spawn(self) -> tuple[subprocess.Popen[bytes], socket.socket]:
        if not os.access(self.binary, os.X_OK):
            raise FirmwareError(
                f"{self.binary}: no firmware binary there (build it: make -C firmware host)"
            )
        ours, theirs = socket.socketpair()
        cfg = self.config
        args = [
            str(self.binary),
            "--world", str(theirs.fileno()),
            "--cycle-ms", str(self.sim_config.robot.cycle_ms),
            "--link-loss-ms", str(round(cfg.link_loss_s * 1000)),
            "--link-stats-ms", str(round(cfg.link_stats_s * 1000)),
            "--tx-buffer", str(min(cfg.tx_buffer_bytes, 4096)),
            "--fw-version", str(cfg.firmware),
        ]  # fmt: skip
        try:
            proc = subprocess.Popen(args, pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL)
        except OSError as exc:
            ours.close()
            raise FirmwareError(f"{self.binary}: cannot run it: {exc}") from exc
        finally:
            theirs.close()
        ours.setblocking(False)
        return proc, ours

    def _new_robot(self, boots: int) -> SimRobot:
        # The same world and draws as the Python emulator's robot for this boot.
        return booted_robot(self.maze, self.sim_config, self.seed, boots, self.random_boot_id)

    def _boot(self) -> None:
        self.firmware.boots += 1
        self._tap.reset_sequence()
        self._send(b"B", struct.pack("<II", self.robot.world.t_ms, self.robot.boot_id))
        self._step()

    # -- the world channel ------------------------------------------------------

    def _send(self, kind: bytes, payload: bytes = b"") -> None:
        record = kind + bytes((len(payload),)) + payload
        view = memoryview(record)
        while view:
            try:
                sent = self._sock.send(view)
            except BlockingIOError:
                select.select([], [self._sock], [], _REPLY_TIMEOUT_S)
                continue
            except OSError as exc:
                raise self._gone() from exc
            view = view[sent:]

    def _gone(self) -> FirmwareError:
        try:  # an EOF can come a moment before the process is reaped
            code: int | None = self._proc.wait(timeout=0.5)
        except subprocess.TimeoutExpired:
            code = None
        what = f"exited with status {code}" if code is not None else "stopped answering"
        return FirmwareError(f"the firmware process ({self.binary.name}) {what}")

    def _receive(self, *, wait: bool) -> bool:
        """Read what the firmware sent; False when nothing came (only when not waiting)."""
        if wait:
            ready, _, _ = select.select([self._sock], [], [], _REPLY_TIMEOUT_S)
            if not ready:
                raise self._gone()
        try:
            data = self._sock.recv(65536)
        except BlockingIOError:
            return False
        except OSError as exc:
            raise self._gone() from exc
        if not data:
            raise self._gone()
        self._buf += data
        return True

    def _records(self) -> None:
        """Handle every complete record received so far."""
        buf = self._buf
        while len(buf) >= 2 and len(buf) >= 2 + buf[1]:
            kind, payload = buf[0], bytes(buf[2 : 2 + buf[1]])
            del buf[: 2 + len(payload)]
            self._dispatch(kind, payload)

    def _dispatch(self, kind: int, payload: bytes) -> None:
        if kind == ord("O"):
            self._report(payload)
        elif kind == ord("T"):
            tap = self.firmware.on_send
            for msg in self._tap.feed(payload):
                if tap is not None:
                    tap(msg)
        elif kind == ord("R"):
            values = self.robot.world.sensor_values()
            self._send(
                b"V", _VALUES.pack(*values[1:4], values[4], *values[5:10], 0, self._battery_dv)
            )
        elif kind == ord("Z"):
            self.robot.world.reset_odometry()
        elif kind == ord("P"):
            self._plugged = (payload[:1] == b"\x01", payload[1:].decode(errors="replace"))
        else:
            raise FirmwareError(f"unknown record {kind:#04x} from the firmware")

    def _report(self, payload: bytes) -> None:
        ack, left, right, status, *rest = _REPORT.unpack(payload)
        received, (losses, trips), counters, (dropped,) = rest[:4], rest[4:6], rest[6:14], rest[14:]
        robot, fw = self.robot, self.firmware
        robot.motors = (left, right)
        robot.armed, robot.estopped = bool(status & 1), bool(status & 2)
        robot.watchdog_tripped, robot.watchdog_trips = bool(status & 4), trips
        motors_before = fw.received["Motors"]
        fw.received = Counter({k: v for k, v in zip(_RX_KEYS, received, strict=True) if v})
        fw.link_losses, fw.tx_dropped = losses, dropped
        for name, value in zip(_COUNTER_KEYS, counters, strict=True):
            setattr(fw.decoder.counters, name, value)
        if fw.received["Motors"] > motors_before:
            self._answered.set()
        if ack:
            self._acked = ack

    def _until(self, done: Callable[[], bool]) -> None:
        self._records()
        while not done():
            self._receive(wait=True)
            self._records()

    def _readable(self) -> None:
        try:
            while self._receive(wait=False):
                pass
            self._records()
        except FirmwareError:
            # The process is gone: stop watching (an EOF stays readable); the physics
            # task's next step raises the error where someone awaits it.
            if self._reading is not None:
                self._reading.remove_reader(self._sock.fileno())
                self._reading = None

    def _watch(self) -> None:
        """Handle the firmware's reports as they come (needs the running loop)."""
        if self._reading is None:
            self._reading = asyncio.get_running_loop()
            self._reading.add_reader(self._sock.fileno(), self._readable)

    def _step(self) -> None:
        """One instant of the world's clock: the firmware polls at it and reports."""
        self._step_no += 1
        self._send(b"S", _STEP.pack(self._step_no, self.robot.world.t_ms))
        n = self._step_no
        self._until(lambda: self._acked == n)

    def _physics_step(self) -> None:
        self.robot.world.advance(*self.robot.motors, 1)
        self._step()

    # -- endpoints --------------------------------------------------------------

    def _plug(self, payload: bytes) -> str:
        self._plugged = None
        self._send(b"P", payload)
        self._until(lambda: self._plugged is not None)
        assert self._plugged is not None
        ok, text = self._plugged
        if not ok:
            raise OSError(text)
        self.path = text
        return text

    def write_line(self, data: bytes) -> None:
        """Put these bytes on the line from the robot's end, framed or not (for tests)."""
        for i in range(0, len(data), 255):
            self._send(b"W", data[i : i + 255])

    @property
    def endpoint(self) -> _Line | None:
        return _Line(self, self.path) if self.path is not None else None

    def open_pty(self) -> str:
        """The firmware creates a pseudo-terminal; returns the path a client opens."""
        with contextlib.suppress(RuntimeError):
            self._watch()
        return self._plug(struct.pack("<I", 0))

    async def open_port(self, path: str, baud: int) -> None:
        """The firmware speaks on an existing serial device instead of a pty."""
        self._watch()
        self._plug(struct.pack("<I", baud) + os.fsencode(path))

    def unplug(self) -> None:
        """Pull the cable: the firmware closes its line, the robot keeps running."""
        if self._proc.poll() is None:
            self._send(b"U")
        self.path = None

    # -- life -------------------------------------------------------------------

    def start(self, *, lockstep: bool = False) -> None:
        """Run the world's physics in a task this emulator owns (``stop`` ends it)."""
        if self._task is not None:
            return
        if lockstep and not isinstance(self.clock, ManualClock):
            raise ValueError("lockstep moves the clock itself: give the emulator a ManualClock")
        self._watch()
        body = self._lockstep() if lockstep else self._run()
        self._task = asyncio.create_task(body, name="C firmware's world")

    async def _run(self) -> None:
        """Physics steps on deadlines ``start + k·physics_ms`` of the clock.

        All the steps that are due run back to back, without yielding between them,
        so a clock that jumped (a test's ``advance``, a stalled machine) finds the
        robot caught up as soon as anything else runs; after a stall longer than
        ``max_catch_up_cycles`` the schedule starts afresh instead.
        """
        period = self._physics_ms / 1000.0
        limit = self.config.max_catch_up_cycles * self.robot.cycle_ms // self._physics_ms
        start, k = self.clock.now(), 0
        while True:
            # A nanosecond early: a ManualClock's sums of cycles must not miss a step.
            await self.clock.sleep(start + (k + 1) * period - self.clock.now() - 1e-9)
            due = int((self.clock.now() - start) / period + 1e-6)
            if due - k > limit:
                start, k, due = self.clock.now() - period, 0, 1
            for _ in range(due - k):
                self._physics_step()
            k = max(k, due)

    async def _lockstep(self) -> None:
        assert isinstance(self.clock, ManualClock)
        substeps = self.robot.cycle_ms // self._physics_ms
        while True:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._answered.wait(), self.config.lockstep_idle_s)
            self._answered.clear()
            self.clock.advance(self.robot.cycle_ms / 1000.0)
            for _ in range(substeps):
                self._physics_step()

    async def stop(self) -> None:
        """End the physics, pull the cable and end the firmware process."""
        task, self._task = self._task, None
        if task is not None:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError, FirmwareError):
                await task
        self.close()

    def close(self) -> None:
        if self._reading is not None:
            self._reading.remove_reader(self._sock.fileno())
            self._reading = None
        self._sock.close()  # the firmware ends when its world goes away
        try:
            self._proc.wait(timeout=_REPLY_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self.path = None

    async def serve(self) -> None:
        """Run until cancelled (Ctrl-C), then stop the firmware."""
        self.start()
        assert self._task is not None
        try:
            await self._task
        finally:
            await self.stop()

    def reboot(self) -> None:
        """Power-cycle in place: new boot id, clock and odometry at 0, disarmed."""
        pose = self.robot.world.true_pose
        robot = self._new_robot(self.firmware.boots)
        robot.world.teleport(pose)
        self.robot = BridgedRobot(robot)
        self._boot()


def firmware_emulator(
    maze: Maze, sim_config: SimConfig, seed: int, binary: str | Path
) -> FirmwareEmulator:
    """``pathfinder emulate --firmware PATH``: the user's build, a random boot id per start.

    A path that is no runnable file is a usage error naming it (exit status 2).
    """
    path = Path(binary)
    if not path.is_file() or not os.access(path, os.X_OK):
        raise UsageError(
            f"--firmware {binary}: not an executable file "
            "(build the host firmware with: make -C firmware host)"
        )
    try:
        return FirmwareEmulator(maze, sim_config, seed, binary=path, random_boot_id=True)
    except FirmwareError as exc:
        raise UsageError(f"--firmware {binary}: {exc}; is it pathfinder-fw-host?") from None
