"""The configuration of a whole run: the agent's, plus what the runtime around it needs.

``pathfinder config`` writes this model and ``--config`` reads it.  The agent
itself sees only its ``AgentConfig`` part; the actor queues, the time limit and
a real robot's arena belong to the runtime, which is why they are added here
and not in ``pathfinder.agent``.  The link's timing (MOTORS ttl, staleness)
is the link's own (``pathfinder.link.config``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from pathfinder.agent.config import AgentConfig
from pathfinder.config import ArenaConfig, ConfigModel

_MIN_TIME_LIMIT_S = 1800.0  # even a tiny maze gets half an hour


class RuntimeConfig(ConfigModel):
    queue_size: int = Field(
        2, ge=1, le=1000, description="bounded actor queues; the oldest frame is dropped"
    )
    max_sim_time_s: float | None = Field(
        None,
        gt=0,
        le=1e7,
        description="a run gives up after this robot time; unset: time_per_cell_s per cell",
    )
    time_per_cell_s: float = Field(
        8.0,
        gt=0,
        le=3600,
        description="default limit per cell, at least 1800 s (a 32x32 run needs ~1 h)",
    )
    map_full_every_s: float = Field(
        300.0,
        gt=0,
        le=3600,
        description="robot seconds between full map messages (a 64x64 one is ~400 kB); the "
        "ones between carry only changes, and a viewer that lost one fetches the map",
    )

    def time_limit(self, cells: int) -> float:
        """Robot seconds before a run on ``cells`` cells gives up."""
        if self.max_sim_time_s is not None:
            return self.max_sim_time_s
        return max(_MIN_TIME_LIMIT_S, self.time_per_cell_s * cells)


class RobotArenaConfig(ArenaConfig):
    """A real robot's arena: its geometry, the grid and where it starts.

    In simulation the maze gives the grid and the simulator's ``ArenaConfig``
    the geometry, so these values are used only with ``--serial``.
    """

    width: int = Field(8, ge=1, le=64, description="cells west to east (the competition's 8)")
    height: int = Field(8, ge=1, le=64, description="cells south to north")
    start: tuple[int, int] | None = Field(
        None,
        description="start cell, (0, 0) south-west: the map is in arena coordinates; "
        "none (the default): the robot may start anywhere and the map is relative to "
        "its start cell (the start frame)",
    )
    heading: Literal["N", "E", "S", "W"] = Field(
        "N", description="the robot's heading at the start"
    )

    @model_validator(mode="after")
    def _start_inside(self) -> RobotArenaConfig:
        if self.start is None:
            return self
        x, y = self.start
        if not (0 <= x < self.width and 0 <= y < self.height):
            raise ValueError(
                f"start {self.start} lies outside the {self.width}x{self.height} arena"
            )
        return self

    def geometry(self) -> ArenaConfig:
        """Only the geometry, as the agent and the simulator share it."""
        return ArenaConfig(
            cell_m=self.cell_m, wall_thickness_m=self.wall_thickness_m, area_size_m=self.area_size_m
        )


class RunConfig(AgentConfig):
    """Everything ``--config`` may set: the agent's configuration and the runtime's."""

    runtime: RuntimeConfig = RuntimeConfig()
    arena: RobotArenaConfig = RobotArenaConfig()
