"""Obstacles that are not walls: what the IR sees where the map says no wall can be.

Walls stand only on grid lines.  Along each sensor's beam the map says how far
the ray runs at least before it can meet one: to the first line whose
connection is not known open (a wall, or a side not yet seen), or the first
grid corner it passes close by (a post may stand there).  A reading clearly
shorter than that is something else — another robot, a foot, a cable — and
this module says where it is.  It never writes the map: the survey keeps such
readings out of its votes, the agent slows for what is ahead, and a robot held
up by it long enough routes around it or gives way (``behaviours.give_way``).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from pathfinder.agent.config import ObstacleConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.config import ArenaConfig, IRSensorConfig
from pathfinder.types import Cell, EdgeState, Heading, Pose

_FREE = EdgeState.FREE
_EPS = 1e-12


@dataclass(frozen=True, slots=True)
class Sighting:
    """One obstacle reading: which sensor, how far (cm) and the cell the thing is in."""

    sensor: str
    cm: float
    cell: Cell
    x: float
    y: float


class ObstacleWatch:
    """Per cycle: which IR readings see something that cannot be a wall, and where."""

    def __init__(
        self,
        config: ObstacleConfig,
        geometry: ArenaConfig,
        sensors: tuple[IRSensorConfig, ...],
        post_margin_m: float = 0.04,
        wide_beam_deg: float = 10.0,
    ) -> None:
        self.config = config
        self.geometry = geometry
        self.cell_m = geometry.cell_m
        self.half_t = geometry.wall_thickness_m / 2
        self.sensors = sensors
        self.post_m = post_margin_m
        # Rays each beam is checked along: its axis and edges (a wide cone also halfway).
        self._offsets: list[tuple[float, tuple[float, ...]]] = []
        wide = math.radians(wide_beam_deg)  # a beam wider than this is checked halfway too
        for s in sensors:
            b = math.radians(s.beam_half_angle_deg)
            offsets = (0.0, -b, b, -b / 2, b / 2) if b > wide else (0.0, -b, b)
            self._offsets.append((math.radians(s.angle_deg), offsets))
        self._front = next((i for i, s in enumerate(sensors) if s.name == "front"), None)
        self._back = next(
            (i for i, s in enumerate(sensors) if abs(abs(s.angle_deg) - 180.0) < 1.0), None
        )
        # Sensors mounted along a grid direction (quarter turns CCW from the front): each
        # looks squarely into the next cell that way when the robot faces the grid.
        self._squares = tuple(
            (i, round(s.angle_deg / 90.0) % 4)
            for i, s in enumerate(sensors)
            if abs(s.angle_deg - 90.0 * round(s.angle_deg / 90.0)) <= 1.0
        )
        self._clear: dict[Cell, int] = {}  # blocked cells seen empty: cycles in a row
        self._previous: tuple[float, ...] | None = None
        self.sightings: list[Sighting] = []
        self.ahead_cm: float | None = None  # the front sensor's obstacle, if any
        self.behind_cm: float | None = None  # a back sensor's, if the robot has one
        # the front reading and the pose of the last cycles: what comes the other way
        self._fronts: deque[tuple[float, Pose]] = deque()
        self.coming_cm: float | None = None  # something ahead coming the other way, if any
        self.coming = 0  # cycles something ahead was seen coming the other way
        # the front reading and the pose of the last cycles, whatever they read: a head-on
        # meeting (obstacles.head_on_cm)
        self._recent: deque[tuple[float, Pose]] = deque()
        self.closing = False  # the front range fell faster than the robot drove: head-on
        self.head_on = 0  # cycles the front range was seen closing that way (for traces)
        self.count = 0  # cycles with any sighting (the summary's figure)
        self.streak = 0  # consecutive cycles with one: a robot stays in view, noise does not

    def free_range_m(self, gmap: GridMap, pose: Pose, index: int) -> float:
        """The least a sensor reads where only walls can stand (metres from the sensor)."""
        sensor = self.sensors[index]
        mount, offsets = self._offsets[index]
        axis = pose.theta + mount
        sx = pose.x + sensor.radius_m * math.cos(axis)
        sy = pose.y + sensor.radius_m * math.sin(axis)
        limit = self.config.watch_cm / 100.0 * 2.0
        return min(self._ray(gmap, sx, sy, axis + off, limit) for off in offsets)

    def _ray(self, gmap: GridMap, x: float, y: float, angle: float, limit: float) -> float:
        """How far a ray runs before it may meet a wall face or a post (at most ``limit``)."""
        c, ht = self.cell_m, self.half_t
        # A crossing this near a grid corner may meet its post (or, the pose a little
        # off, the wall beyond it): the survey's post margin, plus the post itself.
        post = ht + self.post_m
        dx, dy = math.cos(angle), math.sin(angle)
        cx, cy = math.floor(x / c), math.floor(y / c)
        cell = (cx, cy)
        if not gmap.contains(cell):
            return 0.0
        while True:
            tx = ((cx + 1) * c - x) / dx if dx > _EPS else (cx * c - x) / dx if dx < -_EPS else 1e9
            ty = ((cy + 1) * c - y) / dy if dy > _EPS else (cy * c - y) / dy if dy < -_EPS else 1e9
            if tx < ty:
                t, side, comp = tx, Heading.E if dx > 0 else Heading.W, abs(dx)
                along = y + t * dy - cy * c
            else:
                t, side, comp = ty, Heading.N if dy > 0 else Heading.S, abs(dy)
                along = x + t * dx - cx * c
            face = max(0.0, t - ht / comp if comp > _EPS else t)
            if face >= limit:
                return limit
            nxt = side.step(cell)
            if (
                gmap.connection(cell, side) is not _FREE
                or not gmap.contains(nxt)
                or along < post
                or along > c - post
            ):
                return face
            cell = nxt
            cx, cy = nxt

    def update(self, gmap: GridMap, pose: Pose, latest_cm: tuple[float, ...]) -> None:
        """Look at this cycle's newest readings; two cycles in a row make a sighting."""
        cfg = self.config
        self.sightings = []
        self.ahead_cm = self.behind_cm = self.coming_cm = None
        previous, self._previous = self._previous, latest_cm
        if not cfg.enabled or previous is None or len(previous) != len(latest_cm):
            return
        here = self.geometry.cell_of(pose.x, pose.y)
        for i, sensor in enumerate(self.sensors):
            cm = max(latest_cm[i], previous[i])  # both cycles must see it: no noise spike
            if cm >= cfg.watch_cm:
                continue
            free_cm = self.free_range_m(gmap, pose, i) * 100.0
            if cm >= free_cm * (1.0 - cfg.margin_rel) - cfg.margin_cm:
                continue
            axis = pose.theta + self._offsets[i][0]
            reach = sensor.radius_m + cm / 100.0 + 0.02  # a little into the thing seen
            ox, oy = pose.x + reach * math.cos(axis), pose.y + reach * math.sin(axis)
            cell = self.geometry.cell_of(ox, oy)
            if cell == here and cfg.pressed_next_door:
                # Read inside the robot's own cell: what stands there, pressed against the
                # robot, is mostly in the next cell along the beam (its middle a quarter
                # cell beyond its face).  Counted here, a robot home with another pressed
                # against its front in the pocket behind saw nothing next door, finished,
                # and shut that one in for good (the real simulator, three robots).
                deeper = reach + self.geometry.cell_m / 4
                cell = self.geometry.cell_of(
                    pose.x + deeper * math.cos(axis), pose.y + deeper * math.sin(axis)
                )
            self.sightings.append(Sighting(sensor.name, cm, cell, ox, oy))
            if i == self._front:
                self.ahead_cm = cm
            elif i == self._back:
                self.behind_cm = cm
        self._coming(pose, latest_cm)
        self._closing(pose, latest_cm)
        if self.sightings:
            self.count += 1
            self.streak += 1
        else:
            self.streak = 0

    def _coming(self, pose: Pose, latest_cm: tuple[float, ...]) -> None:
        """Something ahead coming the other way is ahead, wherever the map allows a wall.

        A robot beyond the next line not yet seen reads like the wall that may stand
        there, and once it has crossed the line, for a while like that wall read a
        little short (the margins above): two robots head-on in a corridor each took
        the other for a wall until 10-15 cm apart, too late to brake.  A front reading
        that fell, cycle after cycle, ``coming_cm`` more than 1 + ``closing_share``
        times what the robot drove towards it (far readings are coarse) over
        ``coming_cycles``, the heading steady, is something coming (``coming_cm``): the
        approach limit brakes for it, though it holds nobody up (no block, no giving way:
        what turns off is gone) and no sighting is made (the survey's votes stay).
        """
        cfg, i = self.config, self._front
        if cfg.coming_cm <= 0 or i is None:
            return
        cm = latest_cm[i]
        fronts = self._fronts
        if cm >= cfg.watch_cm or (fronts and cm > fronts[-1][0]):
            fronts.clear()  # nothing near, or not closing all along: start again
        if cm >= cfg.watch_cm:
            return
        fronts.append((cm, pose))
        if len(fronts) <= cfg.coming_cycles:
            return
        old_cm, old = fronts.popleft()
        drove = self._drove_towards(i, old, pose)
        if drove is None:
            return
        excess = old_cm - cm - (1.0 + cfg.closing_share) * max(0.0, drove) * 100.0
        if excess >= cfg.coming_cm:
            self.coming_cm = cm
            self.coming += 1

    def _drove_towards(self, i: int, old: Pose, pose: Pose) -> float | None:
        """Metres driven along ``old``'s heading since ``old``, towards what sensor ``i``
        sees ahead; None once the robot has turned by more than a quarter of its beam's
        half-angle (the range then reads something else, not something nearer)."""
        turned = abs(math.remainder(pose.theta - old.theta, math.tau))
        if turned > math.radians(self.sensors[i].beam_half_angle_deg) / 4:
            return None
        return (pose.x - old.x) * math.cos(old.theta) + (pose.y - old.y) * math.sin(old.theta)

    def _closing(self, pose: Pose, latest_cm: tuple[float, ...]) -> None:
        """Whether the front range fell faster than the robot drove: something coming.

        Two robots head-on in a one-cell corridor see each other only 17-20 cm apart: the
        cone's edges read the corridor's sides about 37 cm ahead, and the obstacle margins
        hide anything beyond that (docs/agent.md, tenth and thirteenth rounds).  A wall
        comes nearer only by what the robot drives; another robot coming the other way,
        by both.  Over the last ``coming_cycles``, the heading steady, a front range that
        fell more than 1 + ``head_on_share`` times what the robot drove towards it, plus
        ``head_on_fall_cm``, is closing (``closing``).  Only the agent's head-on halt reads
        it, and only together with an obstacle sighting ahead.
        """
        cfg, i = self.config, self._front
        self.closing = False
        if cfg.head_on_cm <= 0 or i is None:
            return
        recent = self._recent
        recent.append((latest_cm[i], pose))
        if len(recent) <= cfg.coming_cycles:
            return
        old_cm, old = recent.popleft()
        drove = self._drove_towards(i, old, pose)
        if drove is None:
            return
        fell = old_cm - latest_cm[i]
        if fell > (1.0 + cfg.head_on_share) * max(0.0, drove) * 100.0 + cfg.head_on_fall_cm:
            self.closing = True
            self.head_on += 1

    def seen_clear(
        self,
        gmap: GridMap,
        pose: Pose,
        ranges_cm: tuple[float, ...],
        latest_cm: tuple[float, ...],
        on_axis_rad: float,
        standing: bool = True,
    ) -> list[Cell]:
        """Blocked cells next to the robot that the beam looking into them now sees empty.

        A block stands for something seen there; a robot waiting for it to lift
        (for up to ``block_max_s``) while the thing has gone shuts the way for
        nothing — and two robots each waiting for the other's cell in a dead end
        waited for minutes.  A sensor looking squarely through an open side into
        a blocked cell that reads nothing nearer than a third of the way across
        it (and never nearer than ``stop_cm`` + ``margin_cm``: the robot stopped for
        it there), and the map lets it see that far, ``clear_cycles`` in a row,
        from near its own cell's centre, shows the cell empty: the block lifts.  A
        robot standing in the cell, at its centre or nearer, reads shorter and keeps
        it.  Only a robot ``standing`` (waiting) looks: one on the move re-plans anyway.
        """
        cfg = self.config
        if not cfg.enabled or not gmap.blocked or not standing:
            self._clear.clear()
            return []
        facing = Heading.from_angle(pose.theta)
        if abs(math.remainder(pose.theta - facing.angle, math.tau)) > on_axis_rad:
            self._clear.clear()
            return []
        here = self.geometry.cell_of(pose.x, pose.y)
        c = self.cell_m
        cx, cy = self.geometry.centre(here)
        if math.hypot(pose.x - cx, pose.y - cy) > c / 6.0:
            self._clear.clear()  # held up mid-cell: the thing may stand just past the third
            return []
        seen: dict[Cell, int] = {}
        done: list[Cell] = []
        for i, quarter in self._squares:
            side = facing
            for _ in range(quarter):
                side = side.left
            cell = side.step(here)
            if not gmap.is_blocked(cell) or gmap.connection(here, side) is not _FREE:
                continue
            sensor = self.sensors[i]
            axis = pose.theta + math.radians(sensor.angle_deg)
            sx = pose.x + sensor.radius_m * math.cos(axis)
            sy = pose.y + sensor.radius_m * math.sin(axis)
            # the near line of the cell, along the side's direction from the sensor
            if side in (Heading.E, Heading.W):
                line = (here[0] + (1 if side is Heading.E else 0)) * c
                to_line = (line - sx) * side.dx
            else:
                line = (here[1] + (1 if side is Heading.N else 0)) * c
                to_line = (line - sy) * side.dy
            # never nearer than what holds a robot up: a thing it stopped for is not gone
            reach_cm = max((to_line + c / 3.0) * 100.0, cfg.stop_cm + cfg.margin_cm)
            if (
                min(ranges_cm[i], latest_cm[i]) < reach_cm
                or self.free_range_m(gmap, pose, i) * 100.0 < reach_cm
            ):
                continue
            seen[cell] = self._clear.get(cell, 0) + 1
            if seen[cell] >= cfg.clear_cycles:
                done.append(cell)
                del seen[cell]
        self._clear = seen
        return done
