"""Turning IR readings into connections of the map: where the robot looks, and when.

Two kinds of look:

* **moving looks** — while the robot drives towards a cell (squarely enough on
  a grid direction), each IR ray that meets one of that cell's unknown sides
  is a look at it.  The pose says where the ray would hit the wall if there is
  one (``wall``) and how far it would at least run on through the neighbour
  cell if there is none (``open``), so each reading votes *wall*, *open* or
  nothing, whatever the robot's offset or heading.  A look decides once enough
  votes agree (three, or two sure ones: a wall read well inside its tolerance,
  an opening read far beyond it).  The side sensors read the side walls, the
  front sensor the far wall; a look that the geometry cannot make clear (the
  two predictions too close, the ray too near a post, outside the sensor's
  range) is not taken.
* **front look** — standing still at a cell centre, facing a grid direction,
  with the buffer refreshed since it stopped: a front wall reads ≈11.5 cm, an
  open side at least 56 cm.  The most certain look; it overrides the others.

Deciding while still a stopping distance from the cell is what lets the robot
drive on through it (ExploreLabyrinth's look-ahead).  A side that stays
undecided is left to a front look (ExploreLabyrinth's discovering state).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from pathfinder.agent.config import ObstacleConfig, SurveyConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.sensor_filters import Perception
from pathfinder.config import ArenaConfig, IRSensorConfig
from pathfinder.types import Cell, EdgeState, Heading, Pose, wrap_angle

_ANGLE = {h: h.angle for h in Heading}

FRONT, APPROACH, SIDE = 3, 2, 1  # confidences: a front look overrides the others
_UNDEFINED = EdgeState.UNDEFINED
_LEFT = {h: h.left for h in Heading}  # per cycle: a dict lookup, not a property and a new enum
_RIGHT = {h: h.right for h in Heading}
_TURNED = {h: (h, h.left, h.left.left, h.right) for h in Heading}  # by quarter turns CCW
_ON_GRID_DEG = 1.0  # a sensor this near a multiple of 90° looks straight at a side


def grid_heading(pose: Pose, tolerance: float) -> Heading | None:
    """The grid direction the robot faces, if it faces one squarely enough."""
    theta = pose.theta
    h = Heading.from_angle(theta)
    return h if abs(wrap_angle(theta - _ANGLE[h])) <= tolerance else None


def stopped_looks(sensors: tuple[IRSensorConfig, ...]) -> tuple[tuple[int, int], ...]:
    """(sensor index, quarter turns CCW from the front) of every sensor along a grid direction.

    These are the sensors whose readings a stop at a cell centre turns into
    front looks: the front one at least; a robot with side and back sensors
    sees its whole cell at once, without turning.
    """
    return tuple(
        (i, round(s.angle_deg / 90.0) % 4)
        for i, s in enumerate(sensors)
        if abs(s.angle_deg - 90.0 * round(s.angle_deg / 90.0)) <= _ON_GRID_DEG
    )


def looking_at(sensors: tuple[IRSensorConfig, ...], facing: Heading, side: Heading) -> int | None:
    """The sensor that a robot facing ``facing`` squarely looks at ``side`` with, if any."""
    for i, quarter in stopped_looks(sensors):
        if _TURNED[facing][quarter] is side:
            return i
    return None


def stopped_wall_cm(geometry: ArenaConfig, sensor: IRSensorConfig) -> float:
    """What a sensor on a grid direction reads of a wall on that side, from the cell centre."""
    return (geometry.cell_m / 2 - geometry.wall_thickness_m / 2 - sensor.radius_m) * 100.0


def stopped_obstacle(
    cm: float,
    wall_cm: float,
    survey: SurveyConfig,
    obstacles: ObstacleConfig,
    near_wall_cm: float | None = None,
    company: bool = False,
) -> bool:
    """A look from a centre too far for the wall it faces, too near for an opening, or,
    once the run has ``company``, clearly nearer than that wall: an obstacle (another
    robot, a foot) stands in the way, and the look decides nothing.

    Nearer means under ``obstacles.near_share`` of what that wall reads from the centre
    (``wall_cm``) or from where the robot stands (``near_wall_cm``), whichever is
    nearer: another robot pressed against this one, or standing across the line, read
    2-6 cm where the wall would read 9-10 (the real simulator, five robots: phantom walls
    written that way, most shutting a robot off until its time ran out).  Not from
    where the robot stands alone: the pose is often some centimetres off along the
    way it faces, and on our emulator true walls read 9 cm from a robot placed 4 cm
    short of the centre.  Alone nothing stands there: a reading that near is the wall
    read from a pose gone wrong, and stays the wall.
    """
    if not obstacles.enabled:
        return False
    nearest = wall_cm if near_wall_cm is None else min(wall_cm, near_wall_cm)
    if company and cm < obstacles.near_share * nearest:
        return True
    return wall_cm + obstacles.stopped_margin_cm < cm < survey.front_free_cm


@dataclass(frozen=True, slots=True)
class Prediction:
    """What one ray should read (cm) if ``side`` of ``cell`` is a wall, and at least if open."""

    wall_cm: float
    open_cm: float


@dataclass
class _Votes:
    wall: int = 0
    open: int = 0
    sure_wall: int = 0  # wall votes well inside the tolerance (``survey.sure_wall_share``)
    sure_open: int = 0  # open votes far beyond it (``survey.sure_open_tolerances``)

    @property
    def total(self) -> int:
        return self.wall + self.open


class Surveyor:
    """Collects looks while the robot moves and writes verdicts into the map."""

    def __init__(
        self,
        config: SurveyConfig,
        geometry: ArenaConfig,
        sensors: tuple[IRSensorConfig, ...],
        range_cm: tuple[float, float],
        obstacles: ObstacleConfig | None = None,
    ) -> None:
        self.config = config
        self.obstacles = obstacles or ObstacleConfig()
        self.geometry = geometry
        self.cell_m = geometry.cell_m
        self.half_t = geometry.wall_thickness_m / 2
        self.sensors = {s.name: s for s in sensors}
        self._radians = {s.name: (s, math.radians(s.angle_deg)) for s in sensors}
        index = {s.name: i for i, s in enumerate(sensors)}
        self._index = index
        self._by_index = sensors
        # A wide beam reads the nearest thing in its cone: its looks are predicted over
        # the cone (half-width in radians), a narrow one's along its axis.
        self._cone = {
            s.name: math.radians(s.beam_half_angle_deg)
            for s in sensors
            if s.beam_half_angle_deg > config.max_beam_deg
        }
        # Moving looks: the side sensors read the side walls, the front one the far wall.
        self._moving = tuple(
            (name, turn, kind, index[name])
            for name, turn, kind in (("left", 1, SIDE), ("right", -1, SIDE), ("front", 0, APPROACH))
        )
        # Stopped looks: every sensor mounted along a grid direction (the front one at
        # least; a robot with side and back sensors sees its whole cell at once).
        self._stopped = stopped_looks(sensors)
        # Where a wall facing each stopped look's sensor stands, seen from a centre (cm).
        self._stopped_wall_cm = {
            i: stopped_wall_cm(geometry, sensors[i]) for i, _q in self._stopped
        }
        self.obstacle_looks = 0  # readings kept out of the votes: something that is no wall
        self.closing_looks = 0  # …of them, ranges closing faster than the robot moves
        # The last cycles' poses and latest ranges: a range closing faster than the robot's
        # own motion explains is something coming towards it (``_closing``).
        self._history: deque[tuple[float, float, float, tuple[float, ...]]] = deque(
            maxlen=self.obstacles.closing_cycles + 1
        )
        self.suspect_walls = 0  # wall verdicts dropped: an obstacle was there at the time
        self.now = 0.0  # agent seconds, set by the agent each cycle
        self._sighted: list[tuple[float, float, float]] = []  # recent obstacles: t, x, y
        self._walls: list[tuple[float, Cell, Heading, int]] = []  # recent wall verdicts
        # wall verdicts of the last ``obstacles.doubt_after_s`` (``_doubt_read``)
        self._read: list[tuple[float, Cell, Heading, int]] = []
        self._seen_open: dict[tuple[Cell, Heading], float] = {}  # beams through a side: when
        self._company: list[tuple[float, float, float]] = []  # sightings kept for doubt_s
        # Set once an obstacle is seen: from then on walls only glanced at are looked at
        # again in passing, and a beam through a side is remembered, so that a wall read
        # there a moment later is something that moved in.  (Alone, both only cost time: a
        # beam past a post at high noise would now and then keep a true wall out.)
        self.company = False
        self.range_cm = range_cm
        self._votes: dict[tuple[Cell, Heading], _Votes] = {}
        self._approaching: tuple[Cell, Heading] | None = None
        self._doubt = (0.0, 0.0, 0.0)  # observe's: the pose's σ x, y, heading
        self.looks = 0

    def observe(
        self,
        gmap: GridMap,
        p: Perception,
        pose: Pose,
        still_cycles: int,
        doubt: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> bool:
        """Take whatever looks this perception allows; True if the map changed.

        ``doubt`` is the localiser's σ of x, y (metres) and heading (radians): a ray
        is not used where that much error could move its hit onto a post.
        """
        self._doubt = doubt
        self._history.append((pose.x, pose.y, pose.theta, p.ir_latest_cm))
        cfg = self.config
        changed = self._beams_through(gmap, p, pose) if self.company else False
        facing = grid_heading(pose, cfg.on_axis_rad)
        if facing is None:
            return changed
        here = self.geometry.cell_of(pose.x, pose.y)
        if not gmap.contains(here):
            return False
        cx, cy = self.geometry.centre(here)
        along_to_centre = (cx - pose.x) * facing.dx + (cy - pose.y) * facing.dy
        lateral = abs((cx - pose.x) * facing.dy - (cy - pose.y) * facing.dx)
        # The cell being approached is this one if its centre is ahead, else the next one.
        target = here if along_to_centre > 0 else facing.step(here)
        ahead = along_to_centre if along_to_centre > 0 else along_to_centre + self.cell_m
        if (target, facing) != self._approaching:
            self._votes.clear()
            self._approaching = (target, facing)
        lo, hi = cfg.look_window_m
        if gmap.contains(target) and lateral <= cfg.on_line_m and lo <= ahead <= hi:
            latest = p.ir_latest_cm
            # The front sensor reads the far wall from afar, where a heading error moves
            # its hit the most: it looks only when the robot faces the grid more squarely.
            askew = abs(wrap_angle(pose.theta - facing.angle)) > cfg.front_on_axis_rad
            for name, turn, kind, i in self._moving:
                if kind == APPROACH and askew:
                    continue
                side = _LEFT[facing] if turn == 1 else _RIGHT[facing] if turn == -1 else facing
                reading = latest[i]
                # A side known as surely already takes no look: skip the prediction too.
                # (Nor does one that two moving looks disagreed on: a front look decides.)
                if gmap.confidence(target, side) >= kind and not self._relook(gmap, target, side):
                    continue
                changed |= self._moving_look(gmap, pose, name, target, side, kind, reading)
        near_centre = math.hypot(cx - pose.x, cy - pose.y) <= cfg.centre_m
        if near_centre and still_cycles >= cfg.settle_cycles:
            ranges = p.ir_cm
            for i, quarter in self._stopped:
                side = _TURNED[facing][quarter]
                # how far the robot stands past the centre towards that side (a wall reads
                # that much nearer)
                past_m = (pose.x - cx) * side.dx + (pose.y - cy) * side.dy
                changed |= self._front_look(
                    gmap,
                    here,
                    side,
                    ranges[i],
                    self._stopped_wall_cm[i],
                    i,
                    self._stopped_wall_cm[i] - past_m * 100.0,
                )
        return changed

    # -- moving looks ---------------------------------------------------------------

    def predict(
        self, pose: Pose, sensor: IRSensorConfig, cell: Cell, side: Heading
    ) -> Prediction | None:
        """Where this sensor's ray meets ``side`` of ``cell``, if it does so clearly."""
        cfg = self.config
        known = self._radians.get(sensor.name)
        angle = pose.theta + (
            known[1] if known is not None and known[0] is sensor else math.radians(sensor.angle_deg)
        )
        cone = self._cone.get(sensor.name)
        if cone is not None:
            return self._predict_cone(pose, sensor, angle, cone, cell, side)
        dx, dy = math.cos(angle), math.sin(angle)
        sx = pose.x + sensor.radius_m * dx
        sy = pose.y + sensor.radius_m * dy
        c = self.cell_m
        x0, y0 = cell[0] * c, cell[1] * c
        # the side's line, the ray's component towards it, and the span along it
        if side in (Heading.E, Heading.W):
            line = x0 + c if side is Heading.E else x0
            towards = dx if side is Heading.E else -dx
            pos, step, span_lo = sx, dx, y0
            other, other_step = sy, dy
        else:
            line = y0 + c if side is Heading.N else y0
            towards = dy if side is Heading.N else -dy
            pos, step, span_lo = sy, dy, x0
            other, other_step = sx, dx
        if towards < cfg.min_incidence:
            return None  # grazing, or pointing away
        face = line - self.half_t if step > 0 else line + self.half_t
        t_wall = (face - pos) / step
        if t_wall <= 0:
            return None
        hit = other + other_step * t_wall - span_lo
        # The hit moves along the side with the pose's error along it, and with the
        # heading's error times the range.
        sx_, sy_, st_ = self._doubt
        along_doubt = (sy_ if side in (Heading.E, Heading.W) else sx_) + st_ * t_wall
        margin = cfg.post_margin_m + cfg.post_sigmas * along_doubt
        if not margin <= hit <= c - margin:
            return None  # too near a post to tell it from a wall
        # open: the ray runs on through the neighbour until it leaves that cell's box
        nx0, ny0 = x0 + side.dx * c, y0 + side.dy * c
        t_exit = _exit_distance(sx, sy, dx, dy, nx0, ny0, c) - self.half_t
        lo_cm, hi_cm = self.range_cm
        wall_cm = t_wall * 100.0
        open_cm = min(t_exit * 100.0, hi_cm)
        if wall_cm < lo_cm + cfg.wall_tolerance_cm or open_cm - wall_cm < cfg.min_separation_cm:
            return None
        return Prediction(wall_cm, open_cm)

    def _predict_cone(
        self,
        pose: Pose,
        sensor: IRSensorConfig,
        axis: float,
        cone: float,
        cell: Cell,
        side: Heading,
    ) -> Prediction | None:
        """``predict`` for a wide beam: what the nearest point in its cone should read.

        The look is taken only when the whole cone meets the side between its
        posts (a post inside the cone would be the nearest thing it sees).  A
        wall then reads as the face's perpendicular distance if that direction
        lies inside the cone, else as the nearer cone edge; an open side at
        least as the nearest point where the cone leaves the neighbour cell.
        """
        cfg = self.config
        c = self.cell_m
        sx = pose.x + sensor.radius_m * math.cos(axis)
        sy = pose.y + sensor.radius_m * math.sin(axis)
        x0, y0 = cell[0] * c, cell[1] * c
        vertical = side in (Heading.E, Heading.W)
        if vertical:
            line = x0 + c if side is Heading.E else x0
            normal = 1.0 if side is Heading.E else -1.0
            pos, span_lo, other = sx, y0, sy
        else:
            line = y0 + c if side is Heading.N else y0
            normal = 1.0 if side is Heading.N else -1.0
            pos, span_lo, other = sy, x0, sx
        face = line - normal * self.half_t
        perpendicular = (face - pos) * normal
        if perpendicular <= 0:
            return None
        nx0, ny0 = x0 + side.dx * c, y0 + side.dy * c
        walls: list[float] = []
        opens: list[float] = []
        centre_towards = 0.0
        for offset in (-cone, 0.0, cone):
            a = axis + offset
            dx, dy = math.cos(a), math.sin(a)
            step, other_step = (dx, dy) if vertical else (dy, dx)
            towards = step * normal
            if offset == 0.0:
                centre_towards = towards
            if towards < cfg.min_incidence:
                return None  # part of the cone misses this side
            t_wall = (face - pos) / step
            hit = other + other_step * t_wall - span_lo
            if not cfg.cone_margin_m <= hit <= c - cfg.cone_margin_m:
                return None  # a post inside the cone: it, not the wall, would be read
            walls.append(t_wall)
            opens.append(_exit_distance(sx, sy, dx, dy, nx0, ny0, c) - self.half_t)
        wall_m = perpendicular if centre_towards >= math.cos(cone) else min(walls)
        lo_cm, hi_cm = self.range_cm
        wall_cm = wall_m * 100.0
        open_cm = min(min(opens) * 100.0, hi_cm)
        if wall_cm < lo_cm + cfg.wall_tolerance_cm or open_cm - wall_cm < cfg.min_separation_cm:
            return None
        return Prediction(wall_cm, open_cm)

    def _moving_look(
        self,
        gmap: GridMap,
        pose: Pose,
        sensor_name: str,
        cell: Cell,
        side: Heading,
        kind: int,
        reading_cm: float,
    ) -> bool:
        if gmap.confidence(cell, side) >= kind and not self._relook(gmap, cell, side):
            return False  # known as surely already, or disputed
        current = gmap.connection(cell, side)
        sensor = self.sensors.get(sensor_name)
        if sensor is None:
            return False
        if self.company:
            self._see_through(pose, sensor, cell, side, reading_cm)
        prediction = self.predict(pose, sensor, cell, side)
        if prediction is None:
            return False
        cfg = self.config
        tolerance = cfg.wall_tolerance_cm + cfg.wall_tolerance_rel * prediction.wall_cm
        votes = self._votes.setdefault((cell, side), _Votes())
        obstacles = self.obstacles
        nearest_cm = prediction.wall_cm * (1.0 - obstacles.margin_rel) - max(
            obstacles.margin_cm, tolerance
        )
        if self.company:
            # Of a wall 9 cm off those margins leave 2 cm, and another robot pressed against
            # this one's side at 3 cm voted wall (the real simulator, five robots).  Not
            # alone: a pose 5 cm off across a corridor reads the side wall at 3.5 cm where
            # 10 were predicted (2 of 30 CiberRato runs took 24-33 s longer).
            nearest_cm = max(nearest_cm, prediction.wall_cm * obstacles.near_share)
        if obstacles.enabled and reading_cm < nearest_cm:
            # Nearer than any wall of that side can be: something stands in between (another
            # robot, a foot).  It says nothing about the wall.
            self.obstacle_looks += 1
            return False
        if reading_cm <= prediction.wall_cm + tolerance and self._closing(
            self._index[sensor_name], reading_cm
        ):
            # Where the wall would read, but nearer each cycle than the robot's own motion
            # explains: another robot met head-on.  Its votes so far were it too.
            self._votes.pop((cell, side), None)
            return self._moved_in(gmap, pose, sensor_name, reading_cm)
        # Open: read well beyond the wall, not only as far as the open prediction.  A ray
        # through an open side meets whatever stands in the cell beyond (a post, a wall
        # there), often nearer than the prediction; waiting for the two to agree decided an
        # open side about 15 cm later, too late to take the corner there on an arc.  And
        # never within twice the tolerance of the wall: with the two predictions close, a
        # wall read 6 cm long (the pose that far off) voted open.
        open_from = max(
            min(
                prediction.open_cm - tolerance,
                prediction.wall_cm + tolerance + cfg.min_separation_cm,
            ),
            prediction.wall_cm + 2 * tolerance,
        )
        if reading_cm <= prediction.wall_cm + tolerance:
            votes.wall += 1
            if abs(reading_cm - prediction.wall_cm) <= cfg.sure_wall_share * tolerance:
                votes.sure_wall += 1
        elif reading_cm >= open_from:
            votes.open += 1
            if reading_cm >= prediction.wall_cm + cfg.sure_open_tolerances * tolerance:
                votes.sure_open += 1
        else:
            return False  # between the two: this reading says nothing
        # Sure votes decide a cycle sooner.  At high noise the false wall votes read near
        # the tolerance's edge (an open side seen past a post into the next cell, 0.5-1
        # tolerance long) or short of it (a post across the beam, 0.8-2 short), the false
        # open ones 2-2.6 tolerances beyond the wall (a pose 8 cm off, a far reading's
        # noise); on 448 runs no two sure votes agreed on a false verdict.  Not once the
        # run has met company: another robot standing on a side's line reads exactly like
        # its wall, and the third vote gives the obstacle watch its cycle to see it move.
        sure = not self.company and (
            (votes.open == 0 and votes.sure_wall >= cfg.sure_samples)
            or (votes.wall == 0 and votes.sure_open >= cfg.sure_samples)
        )
        if votes.total < cfg.min_samples and not sure:
            return False
        share = max(votes.wall, votes.open) / votes.total
        if share < cfg.agreement:
            return False
        state = EdgeState.OCCUPIED if votes.wall > votes.open else EdgeState.FREE
        del self._votes[(cell, side)]
        self.looks += 1
        if current is not _UNDEFINED and current is not state:
            # Two moving looks disagree (a glance from the side, then the front sensor
            # from afar, say): neither is sure enough.  The side is disputed, unknown
            # again, and only a front look decides it now.
            return gmap.set_connection(
                cell, side, _UNDEFINED, max(kind, gmap.confidence(cell, side))
            )
        if current is state and state is EdgeState.OCCUPIED:
            return self._confirm(gmap, cell, side)  # looked at again: still a wall
        if state is EdgeState.OCCUPIED:
            return self._wall(gmap, cell, side, kind)
        return gmap.set_connection(cell, side, state, kind)

    # -- the front look -------------------------------------------------------------

    def _front_look(
        self,
        gmap: GridMap,
        cell: Cell,
        side: Heading,
        cm: float,
        wall_cm: float,
        index: int | None = None,
        near_wall_cm: float | None = None,
    ) -> bool:
        cfg = self.config
        known = gmap.connection(cell, side)
        if (
            known is EdgeState.OCCUPIED
            and self.company
            and gmap.doubtful(cell, side, FRONT)
            and stopped_obstacle(cm, wall_cm, cfg, self.obstacles, near_wall_cm, company=True)
        ):
            # A wall glanced at, or read with company near, and now a careful look sees
            # something standing beyond where it would be: that was the thing, not a wall.
            self.obstacle_looks += 1
            self.suspect_walls += 1
            return gmap.set_connection(
                cell, side, EdgeState.UNDEFINED, max(FRONT, gmap.confidence(cell, side))
            )
        if gmap.confidence(cell, side) >= FRONT and known is not EdgeState.UNDEFINED:
            if (
                known is EdgeState.OCCUPIED
                and self.obstacles.enabled
                and gmap.confidence(cell, side) <= FRONT
                and cm >= cfg.front_free_cm + self.obstacles.stopped_margin_cm
            ):
                # A wall read squarely open from the centre: what stood there has moved (a
                # robot taken for a wall).  The latest evidence is that it is open.
                self.looks += 1
                return gmap.set_connection(cell, side, EdgeState.FREE, FRONT + 1)
            if known is EdgeState.OCCUPIED and cm <= cfg.front_wall_cm:
                return self._confirm(gmap, cell, side, square=True)
            return False
        if stopped_obstacle(cm, wall_cm, cfg, self.obstacles, near_wall_cm, self.company):
            self.obstacle_looks += 1
            return False
        if cm <= cfg.front_wall_cm:
            if index is not None and self._closing(index, cm):
                # Stood still, and the range still closes: something is coming (another
                # robot driving into the beam), not a wall.
                sensor = self._by_index[index]
                return self._moved_in(gmap, None, sensor.name, cm)
            state = EdgeState.OCCUPIED
        elif cm >= cfg.front_free_cm:
            state = EdgeState.FREE
        else:
            return False
        self.looks += 1
        if state is EdgeState.OCCUPIED:
            return self._wall(gmap, cell, side, FRONT)
        return gmap.set_connection(cell, side, state, FRONT)

    # -- walls and what moves ---------------------------------------------------------

    def _closing(self, index: int, reading_cm: float) -> bool:
        """Whether this sensor's range closed, over the last ``obstacles.closing_cycles``,
        faster than the robot's own motion along the beam explains.

        A wall stands still: as the robot drives at it, the range shortens by the
        distance driven along the beam.  A robot met head-on closes at both robots'
        speeds, and one driving into the beam of a robot standing still closes the range
        with no motion at all.  The range must close by ``obstacles.closing_cm`` more
        than 1 + ``closing_share`` times the distance driven (far CiberRato readings are
        coarse: alone, ranges from 45 cm closed up to 1.6 times as fast as the robot
        drove), and by half of that in each half of the window (a ramp, not a step: a
        beam that swaps one surface for a nearer one steps once).  Samples after a
        turn, at the sensor's far limit (it saw nothing), or from where the beam ran
        more than ``survey.post_margin_m`` to the side of where it runs now (a side
        sensor driven past an opening onto a wall closes in a ramp, its cone's edge
        meeting the wall first) are not compared.
        """
        obstacles = self.obstacles
        history = self._history
        n = obstacles.closing_cycles
        if not obstacles.enabled or n < 2 or len(history) <= n:
            return False
        x, y, theta, _now = history[-1]
        _sensor, mount = self._radians[self._by_index[index].name]
        angle = theta + mount
        dx, dy = math.cos(angle), math.sin(angle)
        far = self.range_cm[1] - self.config.wall_tolerance_cm

        share = 1.0 + obstacles.closing_share

        def excess(k: int) -> float | None:
            """How much more the range closed since sample k than the robot's own motion
            along the beam (times 1 + ``closing_share``) explains (cm)."""
            hx, hy, htheta, ranges = history[k]
            if abs(wrap_angle(htheta - theta)) > self.config.on_axis_rad or ranges[index] >= far:
                return None
            if abs((x - hx) * dy - (y - hy) * dx) > self.config.post_margin_m:
                return None  # the beam swept sideways: it may have passed an edge
            driven = max(0.0, ((x - hx) * dx + (y - hy) * dy) * 100.0)
            return ranges[index] - reading_cm - share * driven

        oldest, middle = excess(0), excess(n // 2)
        if oldest is None or middle is None:
            return False
        half = obstacles.closing_cm / 2
        return oldest >= obstacles.closing_cm and middle >= half and oldest - middle >= half

    def _moved_in(
        self, gmap: GridMap, pose: Pose | None, sensor_name: str, reading_cm: float
    ) -> bool:
        """A reading that was something moving, not a wall: the run has company from now
        on, walls read near it lately are unknown again, and walls read near it from now
        on are doubted (looked at again before they decide a route).

        It is not a sighting that keeps walls out for ``suspect_s`` (``_sighted``): made
        one, it kept the true walls round two robots facing each other unknown."""
        self.obstacle_looks += 1
        self.closing_looks += 1
        if pose is None:
            hx, hy, htheta, _r = self._history[-1]
            pose = Pose(hx, hy, htheta)
        sensor, mount = self._radians[sensor_name]
        angle = pose.theta + mount
        # the thing's middle, a quarter cell beyond its face: not this cell's other sides
        reach = sensor.radius_m + reading_cm / 100.0 + self.cell_m / 4
        x, y = pose.x + reach * math.cos(angle), pose.y + reach * math.sin(angle)
        self.company = True
        keep = self.now - self.obstacles.doubt_s
        self._company = [s for s in self._company if s[0] >= keep]
        self._company.append((self.now, x, y))
        taken = self._take_back(gmap, [(self.now, x, y)])
        self._doubt_read(gmap, [(self.now, x, y)])
        return taken

    def _relook(self, gmap: GridMap, cell: Cell, side: Heading) -> bool:
        """Once the run has met something that is no wall, walls only glanced at on the move
        are looked at again in passing: one may have been that thing, and seen open now, it
        is disputed (unknown) again."""
        return (
            self.company
            and gmap.connection(cell, side) is EdgeState.OCCUPIED
            and (gmap.confidence(cell, side) < FRONT or gmap.doubted(cell, side))
        )

    def _near_sighting(self, cell: Cell, side: Heading) -> bool:
        """Whether an obstacle was seen lately within a cell of this side's middle."""
        if not self._sighted:
            return False
        return self._seen_near(self._sighted, cell, side, self.obstacles.suspect_s, self.cell_m)

    def _seen_near(
        self,
        seen: list[tuple[float, float, float]],
        cell: Cell,
        side: Heading,
        within_s: float,
        reach_m: float,
    ) -> bool:
        """Whether any of ``seen`` (t, x, y) lies within ``reach_m`` of the side's middle,
        in the last ``within_s``."""
        c = self.cell_m
        mx = (cell[0] + 0.5 + side.dx * 0.5) * c
        my = (cell[1] + 0.5 + side.dy * 0.5) * c
        horizon = self.now - within_s
        return any(t >= horizon and math.hypot(x - mx, y - my) <= reach_m for t, x, y in seen)

    def _see_through(
        self, pose: Pose, sensor: IRSensorConfig, cell: Cell, side: Heading, reading_cm: float
    ) -> None:
        """Remember a beam that ran clearly past this side's line between its posts.

        A wall spans its whole side, so a beam through the side's middle part
        shows there is none; one read there a moment later is something that
        moved in (another robot in a doorway).
        """
        angle = pose.theta + math.radians(sensor.angle_deg)
        dx, dy = math.cos(angle), math.sin(angle)
        sx, sy = pose.x + sensor.radius_m * dx, pose.y + sensor.radius_m * dy
        c = self.cell_m
        if side in (Heading.E, Heading.W):
            line = (cell[0] + (1 if side is Heading.E else 0)) * c
            step, pos, other, other_step, lo = dx, sx, sy, dy, cell[1] * c
        else:
            line = (cell[1] + (1 if side is Heading.N else 0)) * c
            step, pos, other, other_step, lo = dy, sy, sx, dx, cell[0] * c
        if abs(step) < self.config.min_incidence:
            return
        t = (line - pos) / step
        if t <= 0 or reading_cm / 100.0 < t + self.obstacles.margin_cm / 100.0 + self.half_t:
            return
        along = other + other_step * t - lo
        # as far from the posts as a moving look must be, with the pose's doubt
        sx_, sy_, st_ = self._doubt
        along_doubt = (sy_ if side in (Heading.E, Heading.W) else sx_) + st_ * t
        margin = self.config.post_margin_m + self.config.post_sigmas * along_doubt + self.half_t
        if margin <= along <= c - margin:
            self._seen_open[_line_key(cell, side)] = self.now

    def _beams_through(self, gmap: GridMap, p: Perception, pose: Pose) -> bool:
        """With company, a glanced or doubted wall that a beam now runs clearly through is
        unknown again, at any heading (turning on the spot, on an arc round a corner).

        A wall spans its whole side: a beam that crosses the side's middle part and reads
        well beyond it shows there is none there now.  What a glance took for a wall was
        then something standing just beyond the line (another robot waiting in the next
        cell reads exactly like the wall), and a robot that turns there on arcs never
        takes a square look again.  The side is made unknown, not open: a look decides.
        """
        changed = False
        c = self.cell_m
        sx_, sy_, st_ = self._doubt
        for sensor, mount in self._radians.values():
            i = self._index[sensor.name]
            reading = min(p.ir_cm[i], p.ir_latest_cm[i])  # both long: no spike
            angle = pose.theta + mount
            dx, dy = math.cos(angle), math.sin(angle)
            sx, sy = pose.x + sensor.radius_m * dx, pose.y + sensor.radius_m * dy
            cell = self.geometry.cell_of(sx, sy)
            if not gmap.contains(cell):
                continue
            x0, y0 = cell[0] * c, cell[1] * c
            tx = (x0 + c - sx) / dx if dx > 1e-12 else (x0 - sx) / dx if dx < -1e-12 else math.inf
            ty = (y0 + c - sy) / dy if dy > 1e-12 else (y0 - sy) / dy if dy < -1e-12 else math.inf
            if tx < ty:
                t, side, towards = tx, Heading.E if dx > 0 else Heading.W, abs(dx)
                along, along_doubt = sy + t * dy - y0, sy_ + st_ * tx
            else:
                t, side, towards = ty, Heading.N if dy > 0 else Heading.S, abs(dy)
                along, along_doubt = sx + t * dx - x0, sx_ + st_ * ty
            if not gmap.doubtful(cell, side, FRONT) or towards < self.config.min_incidence:
                continue
            margin = self.config.post_margin_m + self.config.post_sigmas * along_doubt
            if not margin + self.half_t <= along <= c - margin - self.half_t:
                continue  # near a post: the beam may have passed the wall's end
            wall_cm = (t - self.half_t / towards) * 100.0
            tolerance = self.config.wall_tolerance_cm + self.config.wall_tolerance_rel * wall_cm
            if reading < wall_cm + 2 * tolerance + self.obstacles.margin_cm:
                continue
            self.suspect_walls += 1
            self._seen_open[_line_key(cell, side)] = self.now
            changed |= gmap.set_connection(cell, side, _UNDEFINED, gmap.confidence(cell, side))
        return changed

    # The fleet channel (``agent/fleet.py``, set by the agent each cycle): the grid lines
    # another Pathfinder robot, placed in this frame, stands on now.  A wall there is it.
    fleet_lines: frozenset[tuple[Cell, Heading]] = frozenset()

    def suspect(self, cell: Cell, side: Heading) -> bool:
        """Whether a wall read on this side now may be something that moved there: a beam
        ran through the side a moment ago, or an obstacle was seen next to it."""
        key = _line_key(cell, side)
        seen_open = self._seen_open.get(key)
        if seen_open is not None and self.now - seen_open <= self.obstacles.suspect_s:
            return True
        if key in self.fleet_lines:
            return True
        return self._near_sighting(cell, side)

    def _wall(self, gmap: GridMap, cell: Cell, side: Heading, kind: int) -> bool:
        """Write a wall verdict, unless an obstacle seen there just now may have been it."""
        if self.suspect(cell, side):
            self.suspect_walls += 1
            return False
        if self.obstacles.enabled:
            self._walls.append((self.now, cell, side, kind))
        was = gmap.connection(cell, side)
        changed = gmap.set_connection(cell, side, EdgeState.OCCUPIED, kind)
        if was is EdgeState.OCCUPIED:
            return self._confirm(gmap, cell, side) or changed  # looked at again
        if changed and self.company_near(cell, side):
            gmap.doubt(cell, side, self.now)
        elif changed and self.obstacles.doubt_after_s > 0:
            self._read.append((self.now, cell, side, kind))
        return changed

    def _doubt_read(self, gmap: GridMap, seen: list[tuple[float, float, float]]) -> bool:
        """Walls read in the last ``doubt_after_s`` within a cell of ``seen`` (t, x, y),
        still walls, are doubted from now on.

        A robot standing just across a line, its face where the wall's would be, reads
        exactly like the wall and is no obstacle to the map's rays: nothing is seen until
        it moves, and then often later than ``suspect_s`` (our emulator's five robots on
        the default lab, seed 1: robot 4 glanced at (6, 5) E with robot 2 standing 0.16
        units across it and saw it 2.5 s later, following it through that line).
        """
        if not self._read:
            return False
        keep = self.now - self.obstacles.doubt_after_s
        self._read = [w for w in self._read if w[0] >= keep]
        changed = False
        for t, cell, side, kind in list(self._read):
            if not self._seen_near(seen, cell, side, self.obstacles.doubt_after_s, self.cell_m):
                continue
            self._read.remove((t, cell, side, kind))
            # a look since, however sure, was made with the thing still there, or it
            # would not be seen near now: it proves nothing
            changed |= gmap.doubt_later(cell, side, self.now)
        return changed

    def company_near(self, cell: Cell, side: Heading) -> bool:
        """Whether a wall read on this side now may be company: an obstacle was seen within
        ``obstacles.doubt_cells`` of it in the last ``obstacles.doubt_s``.

        (Also doubting a side a beam ran through lately, or one two looks disagreed on,
        took the last phantom walls out of our three-robot labs but cost 3 of 24 robots
        their way home in time: every proof then looked at many more walls again.)"""
        if not self.company:
            return False
        reach = self.obstacles.doubt_cells * self.cell_m
        return self._seen_near(self._company, cell, side, self.obstacles.doubt_s, reach)

    def _confirm(self, gmap: GridMap, cell: Cell, side: Heading, square: bool = False) -> bool:
        """A doubted wall read as a wall again: confirmed once the look is ``doubt_s`` later
        and nothing has been seen near it since (a robot waiting there moves on by then).

        A look from the centre (``square``) at a doubt read at least ``suspect_s`` ago,
        with nothing seen near the side just now, confirms it at once: the explorer,
        looking on, would settle it as the wall after ``survey.max_front_looks``
        undecided looks all the same, a second later each time (seven times in one proof
        on our 14 x 7 lab).
        """
        since = gmap.doubted_since(cell, side)
        if since is None:
            return False
        if square and self.now - since >= self.obstacles.suspect_s and not self.suspect(cell, side):
            return gmap.confirm(cell, side)
        if self.now - since < self.obstacles.doubt_s:
            return False
        if self._sighted_since(cell, side, since):
            return False
        return gmap.confirm(cell, side)

    def _sighted_since(self, cell: Cell, side: Heading, since: float) -> bool:
        c = self.cell_m
        mx = (cell[0] + 0.5 + side.dx * 0.5) * c
        my = (cell[1] + 0.5 + side.dy * 0.5) * c
        reach = self.obstacles.doubt_cells * c
        return any(t > since and math.hypot(x - mx, y - my) <= reach for t, x, y in self._company)

    def company_seen_within(self, x: float, y: float, reach_m: float, within_s: float) -> bool:
        """Whether something lasting (company) was seen within ``reach_m`` of (x, y) in the
        last ``within_s`` (sightings are kept ``doubt_s``)."""
        since = self.now - within_s
        return any(
            t >= since and math.hypot(sx - x, sy - y) <= reach_m for t, sx, sy in self._company
        )

    def obstacle_seen(
        self, gmap: GridMap, points: list[tuple[float, float]], lasting: bool = True
    ) -> bool:
        """Obstacles seen now at ``points``: walls read near them just before are unknown again.

        Another robot driving towards this one passes through where the far wall
        of a cell would stand, and for a cycle or two reads like it; a moment
        later it reads nearer than any wall.  A wall verdict that an obstacle
        could have made is taken back (the side becomes unknown and is looked at
        again), unless a careful look at a centre made it and nothing was near.  Only an
        obstacle seen ``company_cycles`` in a row counts (``lasting``).
        """
        horizon = self.now - self.obstacles.suspect_s
        self._sighted = [s for s in self._sighted if s[0] >= horizon]
        if not lasting:
            return False  # a glimpse: noise, or something that will stay in view if it is real
        self._sighted += [(self.now, x, y) for x, y in points]
        keep = self.now - self.obstacles.doubt_s
        self._company = [s for s in self._company if s[0] >= keep]
        self._company += [(self.now, x, y) for x, y in points]
        self.company = self.company or bool(points)
        taken = self._take_back(gmap, self._sighted)
        self._doubt_read(gmap, [(self.now, x, y) for x, y in points])
        return taken

    def _take_back(self, gmap: GridMap, seen: list[tuple[float, float, float]]) -> bool:
        """Wall verdicts of the last ``suspect_s`` within a cell of ``seen`` (t, x, y)
        are unknown again, unless a surer look has been made since."""
        self._walls = [w for w in self._walls if w[0] >= self.now - self.obstacles.suspect_s]
        changed = False
        for _t, cell, side, kind in list(self._walls):
            if not self._seen_near(seen, cell, side, self.obstacles.suspect_s, self.cell_m):
                continue
            self._walls.remove((_t, cell, side, kind))
            if (
                gmap.connection(cell, side) is EdgeState.OCCUPIED
                and gmap.confidence(cell, side) == kind
            ):
                self.suspect_walls += 1
                changed |= gmap.set_connection(cell, side, _UNDEFINED, kind)
        return changed


def _line_key(cell: Cell, side: Heading) -> tuple[Cell, Heading]:
    """One key per grid line segment, whichever cell it is named from."""
    if side is Heading.S or side is Heading.W:
        return side.step(cell), side.opposite
    return cell, side


def _exit_distance(
    x: float, y: float, dx: float, dy: float, x0: float, y0: float, size: float
) -> float:
    """How far a ray from (x, y) runs until it leaves the square [x0, x0+size]×[y0, y0+size]."""
    ts = []
    if dx > 1e-12:
        ts.append((x0 + size - x) / dx)
    elif dx < -1e-12:
        ts.append((x0 - x) / dx)
    if dy > 1e-12:
        ts.append((y0 + size - y) / dy)
    elif dy < -1e-12:
        ts.append((y0 - y) / dy)
    return min(ts) if ts else math.inf
