"""The firmware's rules on top of the simulated world, minus the wire framing.

Both the in-process ``SimConnection`` and the serial emulator drive this class,
so arming, the e-stop latch and the motor watchdog behave identically over
either path (link protocol v1, "Robot side").
"""

from __future__ import annotations

from pathfinder.config import FULL_SPEED, SimConfig
from pathfinder.connection import Command, CommandResult, RobotStatus
from pathfinder.maze.model import Maze
from pathfinder.robots.mr32 import SensorFrame
from pathfinder.sim.world import World

_FULL = int(FULL_SPEED)  # MOTORS carries whole numbers

# The status bits as plain ints: IntFlag arithmetic costs a microsecond per frame.
_ARMED = int(RobotStatus.ARMED)
_ESTOP = int(RobotStatus.ESTOP)
_WATCHDOG = int(RobotStatus.WATCHDOG)


class SimRobot:
    """A simulated MR32 board: boots disarmed with its motors at 0."""

    def __init__(self, maze: Maze, config: SimConfig, seed: int) -> None:
        self.config = config
        self.world = World(maze, config, seed)
        self.boot_id = self.world.rng.integers(1, 2**32)
        self.cycle_ms = config.robot.cycle_ms
        self._physics_ms = config.robot.physics_ms  # read every cycle: the config is frozen
        self._battery_dv = config.battery_dv
        self.armed = False
        self.estopped = False
        self.watchdog_tripped = False
        self.watchdog_trips = 0
        self.motors: tuple[int, int] = (0, 0)
        self._deadline_ms: int | None = None  # watchdog expiry, robot time

    def status_bits(self) -> int:
        bits = 0
        if self.armed:
            bits |= _ARMED
        if self.estopped:
            bits |= _ESTOP
        if self.watchdog_tripped:
            bits |= _WATCHDOG
        return bits

    # -- what the link delivers -------------------------------------------------

    def command(self, cmd: Command | int) -> CommandResult:
        """Apply one COMMAND at once; unknown numbers are answered, not raised."""
        try:
            cmd = Command(cmd)
        except ValueError:
            return CommandResult.UNKNOWN
        if cmd is Command.ARM:
            if self.estopped:
                return CommandResult.REFUSED
            self.armed = True
        elif cmd is Command.DISARM:
            self.disarm()
        elif cmd is Command.ESTOP:
            # Also disarms, so clearing the latch never lets motion resume by itself.
            self.estopped = True
            self.disarm()
        elif cmd is Command.CLEAR_ESTOP:
            self.estopped = False
        else:
            self.world.reset_odometry()
        return CommandResult.DONE

    def set_motors(self, left: int, right: int, ttl_ms: int) -> None:
        """A valid MOTORS message: restarts the watchdog, moves the wheels only when armed."""
        self._deadline_ms = self.world.t_ms + (ttl_ms if ttl_ms > 0 else 0)
        self.watchdog_tripped = False
        if self.armed and not self.estopped:
            # Clamped to ±FULL_SPEED with comparisons: once per cycle, cheaper than min/max calls.
            left, right, full = int(left), int(right), _FULL
            self.motors = (
                full if left > full else -full if left < -full else left,
                full if right > full else -full if right < -full else right,
            )

    def disarm(self) -> None:
        """Motors to 0 and disarmed (DISARM, ESTOP, or the link-loss rule)."""
        self.armed = False
        self.motors = (0, 0)

    # -- time ---------------------------------------------------------------------

    def step(self, received_s: float = 0.0) -> SensorFrame:
        """One cycle: the watchdog (checked every physics step), physics, then SENSORS."""
        self.step_motion()
        return self.frame(received_s)

    def step_motion(self) -> None:
        """One cycle of the watchdog and physics, without reading the sensors."""
        world = self.world
        physics_ms = self._physics_ms
        remaining = self.cycle_ms // physics_ms
        deadline = self._deadline_ms
        if deadline is not None:
            # Run the sub-steps that start before the deadline with the motors on.
            before = max(0, min(remaining, -((world.t_ms - deadline) // physics_ms)))
            if before:
                world.advance(*self.motors, before)
                remaining -= before
        if deadline is not None and world.t_ms >= deadline:
            self._trip()
        if remaining:
            world.advance(*self.motors, remaining)

    def _trip(self) -> None:
        self._deadline_ms = None
        self.motors = (0, 0)
        self.watchdog_tripped = True
        self.watchdog_trips += 1

    def frame(self, received_s: float = 0.0) -> SensorFrame:
        """The SENSORS message for the current instant (no time passes).

        ``received_s`` stamps it as it will arrive, so a connection need not
        build a second frame to stamp it (this runs once per cycle).
        """
        return SensorFrame(  # positional: the field order of SensorFrame
            *self.world.sensor_values(),
            self.status_bits(),
            self._battery_dv,
            received_s,
            self.boot_id,
        )
