"""What the agent is told about the arena before it starts: the grid and its geometry.

A robot source hands the run one ``Arena``: the simulator fills it from the
maze and its own ``ArenaConfig``, a real robot from what the user says.  The
agent builds its map and its cell arithmetic from it, so the agent and the
world it drives in share one cell pitch and one wall thickness by construction.

Two frames.  In the *arena* frame the robot is told where it starts, and cells
are the arena's own, (0, 0) south-west.  In the *start* frame it is told only
the arena's size: a robot placed anywhere (a CiberRato robot never learns where
it is) can be in any cell of a W x H arena, so the agent works on a
(2W-1) x (2H-1) grid with the start in the middle, which holds every placement
of the arena around it, and reports cells relative to the start: (0, 0) is the
start, x east, y north, negatives allowed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from pathfinder.config import ArenaConfig
from pathfinder.types import Cell, Heading, Pose

Frame = Literal["arena", "start"]


@dataclass(frozen=True)
class Arena:
    """The grid, the start and the geometry; not the walls (those are for the robot to find).

    ``width``, ``height`` and ``start`` are the agent's internal grid; in the
    start frame ``extent`` is the real arena's W x H.
    """

    width: int
    height: int
    start: Cell
    heading: Heading
    geometry: ArenaConfig = field(default_factory=ArenaConfig)
    frame: Frame = "arena"
    extent: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        if self.frame == "start":
            if self.extent is None:
                raise ValueError("a start-frame arena needs its extent (W, H)")
            w, h = self.extent
            if (self.width, self.height) != (2 * w - 1, 2 * h - 1) or self.start != (w - 1, h - 1):
                raise ValueError("a start-frame arena is the (2W-1) x (2H-1) grid around its start")
        elif self.extent is not None:
            raise ValueError("only a start-frame arena has an extent apart from its grid")

    @classmethod
    def start_frame(
        cls, width: int, height: int, heading: Heading, geometry: ArenaConfig | None = None
    ) -> Arena:
        """A ``width`` x ``height`` arena whose start cell is not known."""
        if width < 1 or height < 1:
            raise ValueError("an arena needs at least one cell")
        return cls(
            2 * width - 1,
            2 * height - 1,
            (width - 1, height - 1),
            heading,
            geometry or ArenaConfig(),
            frame="start",
            extent=(width, height),
        )

    @property
    def size(self) -> tuple[int, int]:
        """The real arena's W x H, whichever the frame."""
        return self.extent if self.extent is not None else (self.width, self.height)

    @property
    def area_cells(self) -> int:
        """How many cells the real arena has (what time limits scale with)."""
        w, h = self.size
        return w * h

    @property
    def offset(self) -> Cell:
        """Internal cell minus reported cell: the start in the start frame, else (0, 0)."""
        return self.start if self.frame == "start" else (0, 0)

    def report(self, cell: Cell) -> Cell:
        """An internal cell in the frame's coordinates."""
        if self.frame == "arena":
            return cell
        return (cell[0] - self.start[0], cell[1] - self.start[1])

    def internal(self, cell: Cell) -> Cell:
        """A cell in the frame's coordinates on the internal grid (``report``'s inverse)."""
        if self.frame == "arena":
            return cell
        return (cell[0] + self.start[0], cell[1] + self.start[1])

    def report_pose(self, pose: Pose) -> Pose:
        """An internal pose in the frame's metres (start frame: origin at the start cell's
        south-west corner, as the arena frame's is at cell (0, 0)'s)."""
        if self.frame == "arena":
            return pose
        cell_m = self.geometry.cell_m
        return Pose(pose.x - self.start[0] * cell_m, pose.y - self.start[1] * cell_m, pose.theta)

    def to_json(self) -> dict[str, object]:
        if self.frame == "arena":
            return {
                "width": self.width,
                "height": self.height,
                "start": list(self.start),
                "heading": self.heading.name,
                "frame": "arena",
            }
        w, h = self.size
        return {
            "width": w,
            "height": h,
            "start": [0, 0],
            "heading": self.heading.name,
            "frame": "start",
            "extent": [w, h],
        }
