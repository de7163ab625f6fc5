"""What the agent is told about the arena before it starts: the grid and its geometry.

A robot source hands the run one ``Arena``: the simulator fills it from the
maze and its own ``ArenaConfig``, a real robot from what the user says.  The
agent builds its map and its cell arithmetic from it, so the agent and the
world it drives in share one cell pitch and one wall thickness by construction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pathfinder.config import ArenaConfig
from pathfinder.types import Cell, Heading


@dataclass(frozen=True)
class Arena:
    """The grid, the start and the geometry; not the walls (those are for the robot to find)."""

    width: int
    height: int
    start: Cell
    heading: Heading
    geometry: ArenaConfig = field(default_factory=ArenaConfig)

    def to_json(self) -> dict[str, object]:
        return {
            "width": self.width,
            "height": self.height,
            "start": list(self.start),
            "heading": self.heading.name,
        }
