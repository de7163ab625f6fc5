"""Where a run's robot comes from: the built-in simulator, a serial port or a CiberRato simulator.

A source is what the controller re-creates a connection from on every reset,
and what tells the agent the arena (size, start cell and heading; or, in the
start frame, only size and heading).  Only the simulator knows the true maze;
the dashboard's "show the truth" toggle and the end-of-run map check use it,
through ``truth_shift`` when the agent's grid is not the maze's.

A source brings its robot (``pathfinder/robots/``): ``agent_config`` sets a
run's configuration up for it, so no caller asks which robot it is.  These are
typed constructors; reading them from command-line options is
``commands/sources.py``'s.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar, Literal

from pathfinder.arena import Arena, Frame
from pathfinder.clock import Clock
from pathfinder.config import NoiseConfig, NoisePreset, SimConfig
from pathfinder.connection import RobotConnection
from pathfinder.link.config import LinkConfig
from pathfinder.maze.model import Maze
from pathfinder.results import SourceKind
from pathfinder.robots import ciberrato, mr32
from pathfinder.robots.robot import Config, Robot
from pathfinder.types import Cell, Heading, Pose

if TYPE_CHECKING:
    from pathfinder.ciberrato.config import ClientConfig


def _client_config() -> ClientConfig:
    from pathfinder.ciberrato.config import ClientConfig  # only a CiberRato run needs it

    return ClientConfig()


class RobotSource(abc.ABC):
    kind: ClassVar[SourceKind]
    robot: ClassVar[Robot]
    arena: Arena

    def agent_config(self, config: Config) -> Config:
        """``config`` (an AgentConfig or a RunConfig) set up for this source's robot."""
        return self.robot.agent_config(config)

    @abc.abstractmethod
    def connect(self, clock: Clock) -> RobotConnection:
        """A fresh, not yet connected, connection for a new run."""

    @property
    def truth(self) -> Maze | None:
        """The true maze, when this source knows it (simulation only)."""
        return None

    @property
    def truth_shift(self) -> Cell:
        """The agent's grid cell minus the true maze's cell: (0, 0) unless the agent runs in
        the start frame on a maze that this source knows."""
        return (0, 0)

    def true_pose_on_grid(self, pose: Pose) -> Pose:
        """A true (maze) pose on the agent's grid, so it compares with the agent's estimate."""
        dx, dy = self.truth_shift
        if not (dx or dy):
            return pose
        cell_m = self.arena.geometry.cell_m
        return Pose(pose.x + dx * cell_m, pose.y + dy * cell_m, pose.theta)

    @property
    def link_config(self) -> LinkConfig:
        """The link's timing (MOTORS ttl, staleness), which the runtime keeps to as well."""
        return LinkConfig()

    def describe(self) -> dict[str, object]:
        return {"kind": self.kind.value, "arena": self.arena.to_json()}

    @property
    def recording_tag(self) -> str | None:
        """What a recording's name says besides its time, when one arena has several robots."""
        return None

    def recording_header(self) -> dict[str, object]:
        """What a recording of a run from this source opens with, so a replay or an export
        can draw it without the source (``serve`` and ``run --record`` write the same)."""
        truth = self.truth
        return {
            "source": self.describe(),
            "cell_m": self.arena.geometry.cell_m,
            "truth": truth.to_json() if truth is not None else None,
        }


@dataclass
class SimSource(RobotSource):
    """The built-in physics simulator, lockstep (headless) or paced at real time × speed.

    Both step the world only when the runtime has answered the cycle, so a run is
    the same at any speed (``SimConnection``).

    ``frame="start"`` tells the agent only the maze's size and the start heading,
    as a robot placed anywhere knows it; the world keeps the true maze.
    """

    maze: Maze
    seed: int = 1
    noise: NoisePreset = NoisePreset.default
    mode: Literal["lockstep", "realtime"] = "lockstep"
    speed: float = 1.0
    sim_config: SimConfig | None = None
    frame: Frame = "arena"
    kind: ClassVar[SourceKind] = SourceKind.SIM
    robot: ClassVar[Robot] = mr32.ROBOT

    def __post_init__(self) -> None:
        self.noise = NoisePreset(self.noise)
        m = self.maze
        geometry = self.config().arena
        if self.frame == "start":
            self.arena = Arena.start_frame(m.width, m.height, m.heading, geometry)
        elif self.frame == "arena":
            self.arena = Arena(m.width, m.height, m.start, m.heading, geometry)
        else:
            raise ValueError(f"frame must be 'arena' or 'start', not {self.frame!r}")

    @property
    def truth(self) -> Maze:
        return self.maze

    @property
    def truth_shift(self) -> Cell:
        (ax, ay), (mx, my) = self.arena.start, self.maze.start
        return (ax - mx, ay - my)

    def config(self) -> SimConfig:
        base = self.sim_config or SimConfig()
        return base.model_copy(update={"noise": NoiseConfig.preset(self.noise)})

    def connect(self, clock: Clock) -> RobotConnection:
        from pathfinder.sim.connection import SimConnection
        from pathfinder.sim.robot import SimRobot

        config = self.config()
        robot = SimRobot(self.maze, config, self.seed)
        return SimConnection(robot, clock, mode=self.mode, speed=self.speed, pacing=config.pacing)

    def describe(self) -> dict[str, object]:
        return {
            **super().describe(),
            "maze": self.maze.name,
            "seed": self.seed,
            "noise": self.noise.value,
            "mode": self.mode,
            "speed": self.speed,
        }


@dataclass
class SerialSource(RobotSource):
    """The real robot over a serial port (link protocol v1).

    The arena is what the user says it is (size, start cell, heading); the
    walls are for the robot to find.
    """

    port: str
    arena: Arena = field(default_factory=lambda: Arena(8, 8, (0, 0), Heading.N))
    baud: int = 115200
    kind: ClassVar[SourceKind] = SourceKind.SERIAL
    robot: ClassVar[Robot] = mr32.ROBOT

    @property
    def link_config(self) -> LinkConfig:
        return LinkConfig(baud=self.baud)

    def connect(self, clock: Clock) -> RobotConnection:
        from pathfinder.link.serial_connection import SerialConnection

        return SerialConnection(self.port, self.link_config, clock)

    def describe(self) -> dict[str, object]:
        return {**super().describe(), "port": self.port, "baud": self.baud}


@dataclass
class CiberRatoSource(RobotSource):
    """A robot in a CiberRato simulator (its UDP protocol).

    The arena is what the user says it is (the PathFinder labs are 14 × 7
    cells); the simulator sets the competition's time (its SimTime) when the
    robot registers.
    """

    client: ClientConfig = field(default_factory=lambda: _client_config())
    arena: Arena = field(
        default_factory=lambda: Arena(14, 7, (0, 0), Heading.E, ciberrato.ROBOT.arena)
    )
    kind: ClassVar[SourceKind] = SourceKind.CIBERRATO
    robot: ClassVar[Robot] = ciberrato.ROBOT

    def agent_config(self, config: Config) -> Config:
        """The robot's settings, and its rank among the robots of its arena (its id)."""
        return ciberrato.ranked(super().agent_config(config), self.client.robot_id)

    @property
    def recording_tag(self) -> str | None:
        """``robot<id>``: several robots' runs of one second, in one folder, tell apart."""
        return f"robot{self.client.robot_id}"

    def connect(self, clock: Clock) -> RobotConnection:
        from pathfinder.ciberrato.connection import CiberRatoConnection

        return CiberRatoConnection(self.client, clock)

    def describe(self) -> dict[str, object]:
        c = self.client
        return {
            **super().describe(),
            "host": c.host,
            "port": c.port,
            "robot_id": c.robot_id,
            "robot_name": c.robot_name,
            "start_sim": c.start_sim,
        }
