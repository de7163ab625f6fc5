"""Turning IR readings into connections of the map: where the robot looks, and when.

Three kinds of look, each only taken when the geometry makes it unambiguous:

* **front look** — standing still at a cell centre, facing a grid direction,
  with the buffer refreshed since it stopped: a front wall reads ≈11.5 cm, an
  open side at least 56 cm.  The most certain look; it overrides the others.
* **approach look** — driving towards a centre, the front reading minus the
  distance left tells the wall at the far side of the cell.
* **side look** — driving towards a centre, the ±45° sensors hit the side
  walls of that cell from 6 to 16 cm before it; a wall reads ≈20 cm, an
  opening 32 cm or more.

Readings in between the two thresholds decide nothing: the robot turns and
takes a front look instead (ExploreLabyrinth's discovering state).
"""

from __future__ import annotations

import math
from collections import defaultdict

from pathfinder.agent.config import SurveyConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.sensor_filters import Perception, median
from pathfinder.config import ArenaConfig
from pathfinder.types import Cell, EdgeState, Heading, Pose, wrap_angle

FRONT, APPROACH, SIDE = 3, 2, 1  # confidences: a front look overrides the others


def grid_heading(pose: Pose, tolerance: float) -> Heading | None:
    """The grid direction the robot faces, if it faces one squarely enough."""
    h = Heading.from_angle(pose.theta)
    return h if abs(wrap_angle(pose.theta - h.angle)) <= tolerance else None


class Surveyor:
    """Collects looks while the robot moves and writes verdicts into the map."""

    def __init__(self, config: SurveyConfig, geometry: ArenaConfig) -> None:
        self.config = config
        self.geometry = geometry
        self.cell_m = geometry.cell_m
        self._samples: dict[tuple[Cell, Heading, int], list[float]] = defaultdict(list)
        self._approaching: tuple[Cell, Heading] | None = None
        self._decided: set[tuple[Cell, Heading, int]] = set()
        self.looks = 0

    def observe(self, gmap: GridMap, p: Perception, pose: Pose, still_cycles: int) -> bool:
        """Take whatever looks this perception allows; True if the map changed."""
        cfg = self.config
        facing = grid_heading(pose, cfg.on_axis_rad)
        changed = False
        if facing is None:
            return self._flush(gmap)
        here = self.geometry.cell_of(pose.x, pose.y)
        if not gmap.contains(here):
            return False
        cx, cy = self.geometry.centre(here)
        along_to_centre = (cx - pose.x) * facing.dx + (cy - pose.y) * facing.dy
        lateral = abs((cx - pose.x) * facing.dy - (cy - pose.y) * facing.dx)
        left, front, right = p.ir_latest_cm
        # The cell being approached is this one if its centre is ahead, else the next one.
        target = here if along_to_centre > 0 else facing.step(here)
        ahead = along_to_centre if along_to_centre > 0 else along_to_centre + self.cell_m
        if (target, facing) != self._approaching:
            changed |= self._flush(gmap)
            self._approaching = (target, facing)
        if gmap.contains(target) and lateral <= cfg.on_line_m:
            lo, hi = cfg.side_window_m
            if lo <= ahead <= hi:
                changed |= self._sample(gmap, (target, facing.left, SIDE), left)
                changed |= self._sample(gmap, (target, facing.right, SIDE), right)
            lo, hi = cfg.approach_window_m
            if lo <= ahead <= hi:
                changed |= self._sample(gmap, (target, facing, APPROACH), front - ahead * 100.0)
        if ahead < min(cfg.side_window_m[0], cfg.approach_window_m[0]):
            changed |= self._flush(gmap)  # past the windows: decide before the robot stops
        near_centre = math.hypot(cx - pose.x, cy - pose.y) <= cfg.centre_m
        if near_centre and still_cycles >= cfg.settle_cycles:
            changed |= self._verdict(gmap, here, facing, p.ir_cm[1], FRONT)
        return changed

    def _sample(self, gmap: GridMap, key: tuple[Cell, Heading, int], cm: float) -> bool:
        """Add one reading; decide as soon as enough of them agree.

        Deciding early (rather than when the windows are passed) is what lets
        the robot know a cell's walls while it is still a stopping distance
        away from its centre, so it can drive on without stopping there.
        """
        if key in self._decided:
            return False
        values = self._samples[key]
        values.append(cm)
        if len(values) < self.config.min_samples:
            return False
        cell, side, kind = key
        before = self.looks
        changed = self._verdict(gmap, cell, side, median(values), kind)
        if self.looks != before or gmap.confidence(cell, side) >= kind:
            self._decided.add(key)
            del self._samples[key]
        return changed

    def _flush(self, gmap: GridMap) -> bool:
        """Decide every look collected for the cell just reached or passed."""
        changed = False
        for (cell, side, kind), values in self._samples.items():
            if len(values) >= self.config.min_samples:
                changed |= self._verdict(gmap, cell, side, median(values), kind)
        self._samples.clear()
        self._decided.clear()
        self._approaching = None
        return changed

    def _verdict(self, gmap: GridMap, cell: Cell, side: Heading, cm: float, kind: int) -> bool:
        cfg = self.config
        wall, free = {
            FRONT: (cfg.front_wall_cm, cfg.front_free_cm),
            APPROACH: (cfg.approach_wall_cm, cfg.approach_free_cm),
            SIDE: (cfg.side_wall_cm, cfg.side_free_cm),
        }[kind]
        if (
            gmap.confidence(cell, side) >= kind
            and gmap.connection(cell, side) is not EdgeState.UNDEFINED
        ):
            return False
        if cm <= wall:
            state = EdgeState.OCCUPIED
        elif cm >= free:
            state = EdgeState.FREE
        else:
            return False
        self.looks += 1
        return gmap.set_connection(cell, side, state, kind)
