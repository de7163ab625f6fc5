"""Shared type aliases and small value types used across the package.

Kept in one module (as starlette does) so that every other module can import
them without import cycles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum, StrEnum

from pathfinder.records import quick_init

Cell = tuple[int, int]
"""A maze cell ``(x, y)``: ``x`` to the east, ``y`` to the north, ``(0, 0)`` south-west."""


class Heading(IntEnum):
    """The four grid directions, clockwise from north.

    The integer value lets turns be computed with modular arithmetic.
    """

    N = 0
    E = 1
    S = 2
    W = 3

    @property
    def dx(self) -> int:
        return _DX[self]

    @property
    def dy(self) -> int:
        return _DY[self]

    @property
    def angle(self) -> float:
        """World angle in radians, counter-clockwise from east (the math convention)."""
        return _ANGLE[self]

    @property
    def opposite(self) -> Heading:
        return _OPPOSITE[self]

    @property
    def left(self) -> Heading:
        return _LEFT[self]

    @property
    def right(self) -> Heading:
        return _RIGHT[self]

    def step(self, cell: Cell) -> Cell:
        return (cell[0] + _DX[self], cell[1] + _DY[self])

    @classmethod
    def parse(cls, text: str) -> Heading:
        try:
            return cls[text.strip().upper()]
        except KeyError:
            raise ValueError(f"heading must be one of N, E, S, W, not {text!r}") from None

    @classmethod
    def from_angle(cls, theta: float) -> Heading:
        """The grid heading nearest to a world angle (radians, CCW from east)."""
        quarter = round(theta / (math.pi / 2)) % 4  # 0 = E, 1 = N, 2 = W, 3 = S
        return _BY_QUARTER[quarter]

    @classmethod
    def between(cls, a: Cell, b: Cell) -> Heading:
        """The heading that leads from cell ``a`` to its neighbour ``b``."""
        try:
            return _BY_DELTA[(b[0] - a[0], b[1] - a[1])]
        except KeyError:
            raise ValueError(f"cells {a} and {b} are not neighbours") from None


_DX = {Heading.N: 0, Heading.E: 1, Heading.S: 0, Heading.W: -1}
_DY = {Heading.N: 1, Heading.E: 0, Heading.S: -1, Heading.W: 0}
# Turns as tables: ``Heading(n)`` is an enum call, and the agent turns headings every cycle.
_OPPOSITE = {h: Heading((h + 2) % 4) for h in Heading}
_LEFT = {h: Heading((h + 3) % 4) for h in Heading}
_RIGHT = {h: Heading((h + 1) % 4) for h in Heading}
_BY_DELTA = {(0, 1): Heading.N, (1, 0): Heading.E, (0, -1): Heading.S, (-1, 0): Heading.W}
_BY_QUARTER = (Heading.E, Heading.N, Heading.W, Heading.S)  # from_angle's, built once
_ANGLE = {
    Heading.N: math.pi / 2,
    Heading.E: 0.0,
    Heading.S: -math.pi / 2,
    Heading.W: math.pi,
}


class EdgeState(StrEnum):
    """What is known about a cell or a connection (the paper's three states)."""

    FREE = "free"
    UNDEFINED = "undefined"
    OCCUPIED = "occupied"


@quick_init  # several poses are made every control cycle
@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose in metres and radians (theta CCW from the +x axis)."""

    x: float
    y: float
    theta: float

    def compose(self, other: Pose) -> Pose:
        """``self ⊕ other``: ``other`` expressed in this pose's frame, moved to the world."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap_angle(self.theta + other.theta),
        )

    def inverse(self) -> Pose:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose(-c * self.x - s * self.y, s * self.x - c * self.y, -self.theta)


def wrap_angle(theta: float) -> float:
    """Wrap an angle to ``(-pi, pi]``."""
    wrapped = math.remainder(theta, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


JSONDict = dict[str, object]
