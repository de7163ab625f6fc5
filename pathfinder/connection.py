"""The one interface every robot source implements: simulator, serial link, mocks.

Like httpx's transports, the caller picks the implementation; the runtime only
ever sees ``RobotConnection``.  What it reads is an ``Observation``: SI units, one range
per profile sensor, whatever the robot (each connection converts its own raw
record).  The command types mirror the ``COMMAND`` message of link protocol v1
(docs/robot-link-v1.md); ``SensorFrame`` is that protocol's ``SENSORS`` record,
which our simulator and the serial link deliver.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from enum import IntEnum, IntFlag, StrEnum
from typing import Protocol

from pathfinder.clock import Clock
from pathfinder.config import IRModelConfig, RobotConfig
from pathfinder.records import quick_init
from pathfinder.results import SourceKind
from pathfinder.types import Pose


class Command(IntEnum):
    """``COMMAND.command`` of the link protocol."""

    ARM = 1
    DISARM = 2
    ESTOP = 3
    CLEAR_ESTOP = 4
    RESET_ODOMETRY = 5


class CommandResult(IntEnum):
    """``COMMAND_ACK.result`` of the link protocol."""

    DONE = 0
    REFUSED = 1
    UNKNOWN = 2


class RobotStatus(IntFlag):
    """``SENSORS.status`` bits."""

    ARMED = 1
    ESTOP = 2
    WATCHDOG = 4
    START_BUTTON = 8
    STOP_BUTTON = 16


@quick_init
@dataclass(frozen=True, slots=True)
class Observation:
    """One cycle of what the robot sensed, robot-agnostic, in SI units.

    Every connection converts its own raw record at its boundary (the MR32's
    ADC counts and millimetres, CiberRato's 1/distance in robot diameters), so
    the agent never learns which robot it drives.  ``ranges_m`` and ``ground``
    follow the order of the profile's sensors (``RobotConfig.ir_sensors``).
    """

    t: float  # robot clock, s
    ranges_m: tuple[float, ...]  # from each range sensor to the obstacle; inf: nothing in range
    ground: tuple[bool, ...]  # per ground sensor: True on black floor (the target area)
    odometry: Pose | None  # the robot's own pose estimate (its boot frame); None: dead-reckon
    compass: float | None  # absolute heading, rad CCW from east; None: the robot has none
    status: int  # RobotStatus bits
    received_s: float = 0.0  # local clock time it arrived
    boot_id: int = 0
    collision: bool = False  # the robot says it hit something this cycle
    raw: object = None  # the source's own record, for the dashboard's raw view and recordings
    # Robot time from which the last wheel command sent drives the robot (CiberRato: the
    # cycle after it reached the simulator, later than the next when the answer was late);
    # None: from the cycle after the observation it answered.
    command_from_t: float | None = None
    # What nearby robots said this cycle, (speaker's id, text), own words included
    # (CiberRato's Say/Message); () where the robot has no such channel.
    heard: tuple[tuple[int, str], ...] = ()
    # The arena has already accepted the robot's return (CiberRato: the ReturningLed taken on
    # the target): from now on only reaching home counts, from wherever the robot is.  False
    # where the arena does not say (our simulator, the serial link).
    return_credited: bool = False

    def stamped(self, received_s: float) -> Observation:
        """This observation as received at ``received_s`` (cheaper than dataclasses.replace)."""
        return Observation(
            self.t,
            self.ranges_m,
            self.ground,
            self.odometry,
            self.compass,
            self.status,
            received_s,
            self.boot_id,
            self.collision,
            self.raw,
            self.command_from_t,
            self.heard,
            self.return_credited,
        )


@dataclass(frozen=True, slots=True)
class Indicators:
    """What the robot shows the judges: the competition's three signals."""

    visiting: bool = False  # the target was reached
    returning: bool = False  # the return started (on the target)
    end: bool = False  # home, run over
    say: str = ""  # what the robot tells robots near it (the fleet channel); "": nothing


@dataclass(frozen=True, slots=True)
class CompetitionStatus:
    """What a scoring simulator said about the run; None where it did not say."""

    time: int  # cycles simulated
    sim_time: int | None  # cycles the run may take
    score: float | None
    collisions: int | None
    arrival_time: int | None
    returning_time: int | None
    indicators: Indicators = Indicators()
    state: str | None = None  # the simulator's robot state (Running, Returning, Finished)

    @property
    def cycles_left(self) -> int | None:
        return None if self.sim_time is None else max(0, self.sim_time - self.time)

    def to_json(self) -> dict[str, object]:
        return {
            "time": self.time,
            "sim_time": self.sim_time,
            "cycles_left": self.cycles_left,
            "score": self.score,
            "collisions": self.collisions,
            "arrival_time": self.arrival_time,
            "returning_time": self.returning_time,
            "leds": {
                "visiting": self.indicators.visiting,
                "returning": self.indicators.returning,
                "end": self.indicators.end,
            },
            "state": self.state,
        }


class LinkState(StrEnum):
    """Where a connection is in its life; the dashboard's connection pill shows it."""

    DISCONNECTED = "disconnected"
    CONNECTING = "connecting"
    LIVE = "live"
    STALE = "stale"
    LOST = "lost"
    CLOSED = "closed"


@dataclass(slots=True)
class LinkStatus:
    """A snapshot of a connection's health, for ``GET /api/state`` and the stream."""

    kind: SourceKind
    state: LinkState = LinkState.DISCONNECTED
    boot_id: int | None = None
    firmware: int | None = None
    cycle_ms: int | None = None
    reconnects: int = 0
    counters: dict[str, int] = field(default_factory=dict)
    detail: str = ""
    # A simulator played on the wall clock: {"asked": ×, "reached": × (None until measured),
    # "kept": whether it keeps the speed asked}; None for any other robot.
    speed: dict[str, float | bool | None] | None = None

    def to_json(self) -> dict[str, object]:
        return {
            "kind": self.kind.value,
            "state": self.state.value,
            "boot_id": self.boot_id,
            "firmware": self.firmware,
            "cycle_ms": self.cycle_ms,
            "reconnects": self.reconnects,
            "counters": dict(self.counters),
            "detail": self.detail,
            "speed": None if self.speed is None else dict(self.speed),
        }


class RobotConnectionError(RuntimeError):
    """The robot cannot be reached or refused the session (message says why)."""


class LinkLost(RobotConnectionError):
    """The link went down while in use; the run must pause with motors at zero."""


class GroundTruth(Protocol):
    """What only a simulator knows: where the robot really is, and how often it hit a wall."""

    @property
    def true_pose(self) -> Pose: ...

    @property
    def collisions(self) -> int: ...


class RobotConnection(abc.ABC):
    """A robot the runtime can drive.

    ``read_observation`` yields observations in order.  ``send_motors`` is called
    from the control cycle once per frame (the link protocol's rule), so a
    lockstep simulator may use it as the signal that the runtime has answered.

    The non-abstract methods are the parts of the contract that only some
    robots have (a reboot, a loss noticed while idle, a simulator's truth);
    their defaults say "never happens", so the runtime calls them on any
    connection without asking what it is.
    """

    @abc.abstractmethod
    async def connect(self) -> None:
        """Open the link and complete the handshake; raise RobotConnectionError if impossible."""

    @abc.abstractmethod
    async def close(self) -> None:
        """Stop the motors where possible and release the link; safe to call twice."""

    @abc.abstractmethod
    async def read_observation(self) -> Observation:
        """The next observation, in the profile's units; raises LinkLost if the link went down."""

    def use_profile(self, robot: RobotConfig, ir: IRModelConfig) -> None:  # noqa: B027
        """The agent's robot profile, before ``connect``: its sensors, their order, their law.

        A connection converts its raw readings into ``Observation``s through it
        (and CiberRato registers the profile's sensor angles).
        """

    @abc.abstractmethod
    async def send_motors(self, left: int, right: int, ttl_ms: int = 200) -> None:
        """Wheel speed targets −100…100, valid for ``ttl_ms`` on the robot."""

    @abc.abstractmethod
    async def command(self, command: Command) -> CommandResult:
        """Send a COMMAND and wait for its acknowledgement."""

    @abc.abstractmethod
    def status(self) -> LinkStatus:
        """Current link health; cheap, never blocks."""

    @property
    def boot_changed(self) -> bool:
        """True once the robot rebooted since connect: its odometry started over at 0."""
        return False

    def clear_boot_changed(self) -> None:  # noqa: B027 - nothing to clear by default
        """The runtime re-based its odometry after a reboot."""

    def discard_pending_loss(self) -> bool:
        """Forget a link loss queued while nobody was driving; True if there was one."""
        return False

    def ground_truth(self) -> GroundTruth | None:
        """The simulated world behind this connection; None for a real robot."""
        return None

    def robot_clock(self) -> Clock | None:
        """The clock robot time runs on when this connection moves it (a simulator that
        steps only when answered); None: robot time is the runtime's own clock.

        The arbiter judges staleness on it: a simulator that waited for the runtime
        delivered nothing late, however long the wall clock took.
        """
        return None

    def indicate(self, indicators: Indicators) -> None:  # noqa: B027 - no lights by default
        """Show the run's progress signals (CiberRato's LEDs); sent with the next motors."""

    def competition(self) -> CompetitionStatus | None:
        """What a scoring simulator reports (score, LEDs, cycles); None for other robots."""
        return None

    def time_limit_s(self) -> float | None:
        """Robot seconds the run may take, when the robot's world sets it (CiberRato's SimTime)."""
        return None
