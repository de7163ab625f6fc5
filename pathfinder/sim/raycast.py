"""Wall geometry of the arena: ray casting and body collision, in pure Python.

Every wall is a rectangle ``wall_thickness_m`` thick centred on its grid
line, and a post of thickness x thickness closes each grid corner that any
wall touches.  All those rectangle edges lie on the lines ``k·cell ± t/2``,
so they cut the plane into a coarse non-uniform grid ("sub-cells") whose
pieces are each either wholly solid or wholly free:

    x:  | band 0 | interior 0 | band 1 | interior 1 | ... | band W |
        (t wide)  (cell - t)

A ray is then a DDA walk over at most a handful of sub-cells and a collision
check looks at most at 3 x 3 of them.  That is exact, needs no numpy (whose
per-call overhead dominates on such tiny problems), and costs a few
microseconds per ray.
"""

from __future__ import annotations

import math

from pathfinder.config import ArenaConfig
from pathfinder.maze.model import Maze

Rect = tuple[float, float, float, float]
"""An axis-aligned rectangle ``(x0, y0, x1, y1)`` in arena metres."""

_INF = math.inf


def _bounds(cells: int, cell_m: float, half: float) -> list[float]:
    """Sub-cell boundaries along one axis: bands and interiors alternate."""
    out: list[float] = []
    for k in range(cells + 1):
        out += [k * cell_m - half, k * cell_m + half]
    return out


class WallGrid:
    """The solid parts of one maze's arena, ready for fast geometric queries."""

    def __init__(self, maze: Maze, arena: ArenaConfig) -> None:
        if arena.wall_thickness_m >= arena.cell_m:
            raise ValueError(
                f"arena: wall_thickness_m {arena.wall_thickness_m} "
                f"must be below cell_m {arena.cell_m}"
            )
        self.cell_m = arena.cell_m
        self.half = arena.wall_thickness_m / 2
        self.nx = 2 * maze.width + 1
        self.ny = 2 * maze.height + 1
        self.bx = _bounds(maze.width, self.cell_m, self.half)
        self.by = _bounds(maze.height, self.cell_m, self.half)
        self.solid = [False] * (self.nx * self.ny)
        for jx in range(self.nx):
            for jy in range(self.ny):
                self.solid[jx * self.ny + jy] = self._is_solid(maze, jx, jy)

    def _is_solid(self, maze: Maze, jx: int, jy: int) -> bool:
        if jx in (0, self.nx - 1) or jy in (0, self.ny - 1):
            return True  # the outer boundary is closed, whatever the grids say
        kx, ox = divmod(jx, 2)
        ky, oy = divmod(jy, 2)
        if ox and oy:
            return False  # a cell's interior
        if not ox and oy:
            return maze.vertical[ky][kx]
        if ox and not oy:
            return maze.horizontal[ky][kx]
        # A post: solid where any wall meets the corner (kx, ky).
        return (
            maze.vertical[ky - 1][kx]
            or maze.vertical[ky][kx]
            or maze.horizontal[ky][kx - 1]
            or maze.horizontal[ky][kx]
        )

    # -- queries -----------------------------------------------------------

    def _index(self, v: float, n: int) -> int:
        """The sub-cell index along one axis, or -1 / n when outside the arena."""
        u = v + self.half
        k = math.floor(u / self.cell_m)
        j = 2 * k + (1 if u - k * self.cell_m >= 2 * self.half else 0)
        return -1 if j < 0 else n if j >= n else j

    def cast(self, x: float, y: float, dx: float, dy: float, limit: float) -> float:
        """Distance along the unit direction ``(dx, dy)`` to the first wall, capped at ``limit``.

        A start inside a wall (or outside the arena) reads 0.  One walk serves
        both: this is a fan of one ray, unturned (``c, s = 1, 0`` leaves it exact).
        """
        return self.cast_fan(x, y, 1.0, 0.0, ((dx, dy),), limit)

    def cast_fan(
        self,
        x: float,
        y: float,
        c: float,
        s: float,
        rays: tuple[tuple[float, float], ...],
        limit: float,
    ) -> float:
        """The nearest wall over a fan of rays from one point, capped at ``limit``.

        Each body-frame ray ``(rx, ry)`` is turned by the heading ``(c, s)``;
        the result equals casting them one by one, each capped at the best so
        far, but the start's sub-cell is found once for the whole fan (an IR
        sensor's cone is three such rays).
        """
        ny, cell, half = self.ny, self.cell_m, self.half
        u, v = x + half, y + half
        kx, ky = math.floor(u / cell), math.floor(v / cell)
        jx0 = 2 * kx + (u - kx * cell >= half + half)
        jy0 = 2 * ky + (v - ky * cell >= half + half)
        if jx0 < 0 or jy0 < 0 or jx0 >= self.nx or jy0 >= ny:
            return 0.0
        solid = self.solid
        start = jx0 * ny + jy0
        if solid[start]:
            return 0.0
        bx, by = self.bx, self.by
        best = limit
        for rx, ry in rays:
            dx = c * rx - s * ry
            dy = s * rx + c * ry
            jx, jy, cur = jx0, jy0, start
            if dx > 0.0:
                sx, ox, idx = 1, 1, 1.0 / dx
                tmx = (bx[jx + 1] - x) * idx
            elif dx < 0.0:
                sx, ox, idx = -1, 0, 1.0 / dx
                tmx = (bx[jx] - x) * idx
            else:
                sx, ox, idx, tmx = 0, 0, 0.0, _INF
            if dy > 0.0:
                sy, oy, idy = 1, 1, 1.0 / dy
                tmy = (by[jy + 1] - y) * idy
            elif dy < 0.0:
                sy, oy, idy = -1, 0, 1.0 / dy
                tmy = (by[jy] - y) * idy
            else:
                sy, oy, idy, tmy = 0, 0, 0.0, _INF
            stepx = sx * ny
            # The walk stops at a wall (there always is one: the outer ring is solid)
            # or once it passes the best distance so far.
            while True:
                if tmx < tmy:
                    if tmx >= best:
                        break
                    jx += sx
                    cur += stepx
                    if solid[cur]:
                        best = tmx
                        break
                    tmx = (bx[jx + ox] - x) * idx
                else:
                    if tmy >= best:
                        break
                    jy += sy
                    cur += sy
                    if solid[cur]:
                        best = tmy
                        break
                    tmy = (by[jy + oy] - y) * idy
        return best

    def overlaps_circle(self, x: float, y: float, r: float) -> bool:
        """True when a disc of radius ``r`` at ``(x, y)`` overlaps a wall (touching is allowed)."""
        cell, t = self.cell_m, 2 * self.half
        # Fast path: the disc's bounding box lies inside one cell's free interior.
        u = x + self.half
        lu = u - math.floor(u / cell) * cell
        if lu - r >= t and lu + r <= cell:
            v = y + self.half
            lv = v - math.floor(v / cell) * cell
            if lv - r >= t and lv + r <= cell:
                return False
        nx, ny, floor = self.nx, self.ny, math.floor
        # Sub-cell index ranges of the bounding box (see _index, inlined for speed).
        u0, u1, v0, v1 = u - r, u + r, y + self.half - r, y + self.half + r
        k = floor(u0 / cell)
        x0 = 2 * k + (u0 - k * cell >= t)
        k = floor(u1 / cell)
        x1 = 2 * k + (u1 - k * cell >= t)
        k = floor(v0 / cell)
        y0 = 2 * k + (v0 - k * cell >= t)
        k = floor(v1 / cell)
        y1 = 2 * k + (v1 - k * cell >= t)
        if x0 < 0 or y0 < 0 or x1 >= nx or y1 >= ny:
            return True
        solid, bx, by = self.solid, self.bx, self.by
        r2 = r * r
        for jx in range(x0, x1 + 1):
            ex = bx[jx] - x if x < bx[jx] else x - bx[jx + 1] if x > bx[jx + 1] else 0.0
            base = jx * ny
            for jy in range(y0, y1 + 1):
                if solid[base + jy]:
                    ey = by[jy] - y if y < by[jy] else y - by[jy + 1] if y > by[jy + 1] else 0.0
                    if ex * ex + ey * ey < r2:
                        return True
        return False

    def rectangles(self) -> list[Rect]:
        """Every solid sub-cell as a rectangle, for drawing and for tests."""
        return [
            (self.bx[jx], self.by[jy], self.bx[jx + 1], self.by[jy + 1])
            for jx in range(self.nx)
            for jy in range(self.ny)
            if self.solid[jx * self.ny + jy]
        ]


def distance_to_rect(x: float, y: float, rect: Rect) -> float:
    """Euclidean distance from a point to a rectangle (0 inside it)."""
    x0, y0, x1, y1 = rect
    ex = max(x0 - x, 0.0, x - x1)
    ey = max(y0 - y, 0.0, y - y1)
    return math.hypot(ex, ey)
