"""A simulated robot speaking link protocol v1 on a pty or a serial device.

It is the firmware (``Firmware``) on a ``SimRobot`` behind an endpoint, with
the firmware's cycle scheduled on a clock: ``MonotonicClock`` for a live
emulator (``pathfinder emulate``), a ``ManualClock`` in tests.  ``reboot``
models a power cycle in place, ``unplug`` a pulled cable.

Lockstep mode is for whole runs over a real pty in tests: the emulator itself
moves a ``ManualClock`` (shared with the runtime) one cycle forward as soon as
the runtime has answered the last SENSORS with MOTORS — or after
``lockstep_idle_s`` of wall time without an answer, so handshakes and pauses
still see time pass.  A run then takes as long as its pty round trips, not
its simulated minutes.
"""

from __future__ import annotations

import asyncio
import contextlib
import os

from pathfinder.clock import Clock, ManualClock, MonotonicClock
from pathfinder.config import SimConfig
from pathfinder.link.config import FirmwareConfig
from pathfinder.link.endpoints import PtyEndpoint, SerialEndpoint
from pathfinder.link.firmware import Firmware
from pathfinder.maze.model import Maze
from pathfinder.sim.robot import SimRobot


def booted_robot(
    maze: Maze, sim_config: SimConfig, seed: int, boots: int, random_boot_id: bool
) -> SimRobot:
    """The simulated robot of an emulator's ``boots``-th boot (both robot sides use it).

    Each boot draws from its own seed, so boot ids differ yet stay reproducible; a
    user's emulator takes a truly random one (the protocol: "random per boot"), so
    restarting the program is seen as the reboot it is.
    """
    robot = SimRobot(maze, sim_config, seed + boots)
    if random_boot_id:
        robot.boot_id = int.from_bytes(os.urandom(4), "little") or 1
    return robot


class Emulator:
    def __init__(
        self,
        maze: Maze,
        sim_config: SimConfig | None = None,
        seed: int = 1,
        *,
        clock: Clock | None = None,
        config: FirmwareConfig | None = None,
        random_boot_id: bool = False,
    ) -> None:
        self.maze = maze
        self.random_boot_id = random_boot_id
        self.sim_config = sim_config or SimConfig()
        self.seed = seed
        self.clock = clock or MonotonicClock()
        self.config = config or FirmwareConfig()
        self.firmware = Firmware(self._new_robot(0), self.clock, self._write, self.config)
        self.endpoint: PtyEndpoint | SerialEndpoint | None = None
        self._task: asyncio.Task[None] | None = None
        self._answered = asyncio.Event()

    @property
    def robot(self) -> SimRobot:
        return self.firmware.robot

    def _new_robot(self, boots: int) -> SimRobot:
        return booted_robot(self.maze, self.sim_config, self.seed, boots, self.random_boot_id)

    def _write(self, data: bytes) -> None:
        if self.endpoint is not None:
            self.endpoint.write(data)

    def _on_data(self, data: bytes) -> None:
        motors = self.firmware.received["Motors"]
        self.firmware.feed(data)
        if self.firmware.received["Motors"] > motors:
            self._answered.set()

    # -- endpoints --------------------------------------------------------------

    def open_pty(self) -> str:
        """Create a pseudo-terminal; returns the path a client opens (``/dev/pts/N``)."""
        self.endpoint = PtyEndpoint(self._on_data, self.config.tx_buffer_bytes)
        self.endpoint.write(b"\x00")  # the protocol: one delimiter right after opening
        return self.endpoint.path

    async def open_port(self, path: str, baud: int) -> None:
        """Speak on an existing serial device instead of a pty."""
        self.endpoint = await SerialEndpoint.open(
            path, baud, self._on_data, self.config.tx_buffer_bytes
        )
        self.endpoint.write(b"\x00")  # the protocol: one delimiter right after opening

    def unplug(self) -> None:
        """Pull the cable: the port vanishes (the PC sees a hang-up), the robot keeps running."""
        if self.endpoint is not None:
            self.endpoint.close()
            self.endpoint = None

    # -- life -------------------------------------------------------------------

    def start(self, *, lockstep: bool = False) -> None:
        """Run the firmware's cycle in a task this emulator owns (``stop`` ends it)."""
        if self._task is not None:
            return
        if lockstep and not isinstance(self.clock, ManualClock):
            raise ValueError("lockstep moves the clock itself: give the emulator a ManualClock")
        body = self._lockstep() if lockstep else self.firmware.run()
        self._task = asyncio.create_task(body, name="emulated firmware")

    async def _lockstep(self) -> None:
        assert isinstance(self.clock, ManualClock)
        while True:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._answered.wait(), self.config.lockstep_idle_s)
            self._answered.clear()
            self.clock.advance(self.robot.cycle_ms / 1000.0)
            self.firmware.tick()

    async def stop(self) -> None:
        task, self._task = self._task, None
        if task is not None:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
        self.unplug()

    async def serve(self) -> None:
        """Run until cancelled (Ctrl-C), then release the endpoint."""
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
        self.firmware.reboot(robot)
        self._write(b"\x00")  # a rebooted sender starts its stream with a delimiter too
