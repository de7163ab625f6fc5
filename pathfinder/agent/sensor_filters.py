"""The paper's sensor module: circular buffers, filters and position offsets.

Obstacle distances are median-filtered (the IR sensors' outliers are spikes);
everything else gets a weighted average with weights 1…N, newest heaviest, and
the heading is averaged through sin/cos so that 355° and 5° average to 0°.
Observations arrive in SI units, ranges per profile sensor (the connection
converted the robot's raw values); ranges are clamped to the agent's window
and kept in cm.  Odometry arrives in the robot's boot frame; the filter maps it into the arena
through a transform that starts at the start cell and absorbs every position
offset the behaviours report, so all later readings include it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from operator import mul

from pathfinder.agent.config import DeadReckoningConfig, FilterConfig
from pathfinder.agent.dead_reckoning import DeadReckoner
from pathfinder.config import IRModelConfig, PoseSource, RobotConfig
from pathfinder.connection import Observation
from pathfinder.records import quick_init
from pathfinder.types import Pose, wrap_angle


class CircularBuffer:
    """The newest ``size`` values, oldest first."""

    def __init__(self, size: int) -> None:
        self._items: deque[float] = deque(maxlen=size)

    def push(self, value: float) -> None:
        self._items.append(value)

    def clear(self) -> None:
        self._items.clear()

    def values(self) -> deque[float]:
        """The buffered values, oldest first (a live view: do not keep it)."""
        return self._items

    def __len__(self) -> int:
        return len(self._items)


_WEIGHTS = tuple(range(1, 65))


def weighted_average(values: Sequence[float]) -> float:
    """Weights 1…N, the newest (last) value heaviest."""
    n = len(values)
    if not n:
        raise ValueError("no values to average")
    weights = _WEIGHTS[:n] if n <= len(_WEIGHTS) else range(1, n + 1)
    return sum(map(mul, weights, values)) / (n * (n + 1) / 2)


def angle_average(angles: Sequence[float]) -> float:
    """Weighted average of angles through their unit vectors (radians)."""
    n = len(angles)
    if not n:
        raise ValueError("no angles to average")
    weights = _WEIGHTS[:n] if n <= len(_WEIGHTS) else range(1, n + 1)
    s = sum(map(mul, weights, map(math.sin, angles)))
    c = sum(map(mul, weights, map(math.cos, angles)))
    return math.atan2(s, c)


def median(values: Sequence[float]) -> float:
    """Middle value, or the mean of the two middle values for an even count."""
    if not values:
        raise ValueError("no values for a median")
    ordered = sorted(values)
    mid = len(ordered) // 2
    if len(ordered) % 2:
        return ordered[mid]
    return (ordered[mid - 1] + ordered[mid]) / 2


@quick_init
@dataclass(frozen=True, slots=True)
class Perception:
    """One filtered view of the robot, what behaviours decide on.

    Ranges are in cm, one per range sensor in the profile's order; behaviours
    read the three roles by name (``left_cm``, ``front_cm``, ``right_cm``),
    the survey and the localiser iterate over all of them with their mounts.
    """

    t: float  # robot time, s
    received_s: float  # local clock time the observation arrived
    pose: Pose  # arena pose from the newest odometry, offsets included
    pose_avg: Pose  # the paper's weighted average of the buffered poses (what the traces plot)
    ir_cm: tuple[float, ...]  # median per range sensor, profile order
    ir_latest_cm: tuple[float, ...]  # newest reading only, for moving looks
    ground: tuple[float, ...]  # weighted share of black per ground sensor
    black: bool
    status: int
    offset_seq: int  # how many reported offsets this perception includes
    observation: Observation
    left_cm: float = 0.0  # medians of the three roles
    front_cm: float = 0.0
    right_cm: float = 0.0


class SensorFilter:
    """Turns Observations into Perceptions; one instance per run.

    Each observation does only the work its own values need: a heading's
    sin/cos once, and the ground shares are kept as running integer sums.
    The averages and medians then combine the buffered per-frame results in
    the same order as recomputing them from scratch would, so a Perception is
    the same, bit for bit, as the plain recomputation (see tests/test_filters.py).

    A robot without odometry (pose source ``commands_and_compass``) gets its
    odometry from a ``DeadReckoner`` fed with the commands the slewer sent.
    """

    def __init__(
        self,
        config: FilterConfig,
        robot: RobotConfig,
        ir: IRModelConfig,
        origin: Pose,
        dead_reckoning: DeadReckoningConfig | None = None,
    ) -> None:
        self.config = config
        self.robot = robot
        self.transform = origin  # odometry frame → arena frame
        # the transform's heading the compass holds it to (the origin's, plus whatever of
        # the walls' turns was handed to the compass: frame_turn_max_deg)
        self._frame_theta = origin.theta
        self.offset_seq = 0
        size = self._size = config.buffer_size
        names = [s.name for s in robot.ir_sensors]
        self._roles = (names.index("left"), names.index("front"), names.index("right"))
        self._ir = [CircularBuffer(size) for _ in names]
        self._ir_values = [buf.values() for buf in self._ir]
        self._lo_cm, self._hi_cm = ir.min_range_cm, config.ir_max_cm
        self._ground_n = robot.ground_sensors
        self._ground: deque[int] = deque(maxlen=size)
        # Per ground sensor: plain and 1…N-weighted counts of black over the buffer.
        self._ground_count = [0] * self._ground_n
        self._ground_weighted = [0] * self._ground_n
        self._bits: dict[tuple[bool, ...], int] = {}
        self._no_black = (0.0,) * self._ground_n
        self._turned_for: Pose | None = None  # the transform _turned belongs to
        self._turned = (1.0, 0.0)
        # Poses are buffered in the odometry frame: the transform is rigid, so
        # averaging then transforming equals transforming then averaging, and
        # an offset never has to rewrite the buffer.
        self._x: deque[float] = deque(maxlen=size)
        self._y: deque[float] = deque(maxlen=size)
        self._sin: deque[float] = deque(maxlen=size)  # of the buffered headings
        self._cos: deque[float] = deque(maxlen=size)
        self.reckoner: DeadReckoner | None = None
        if robot.pose_source is PoseSource.commands_and_compass:
            self.reckoner = DeadReckoner(
                robot, dead_reckoning or DeadReckoningConfig(), origin.theta
            )

    def commanded(self, left: float, right: float) -> None:
        """The wheel commands sent after the last observation (dead reckoning needs them)."""
        if self.reckoner is not None:
            self.reckoner.commanded(left, right)

    def report_offset(self, correction: Pose) -> None:
        """Apply a pose correction reported by a behaviour to every later reading.

        ``correction`` is a world-frame rigid motion: the corrected pose is
        ``correction ⊕ pose``.
        """
        self.transform = correction.compose(self.transform)
        self.offset_seq += 1
        reckoner = self.reckoner
        limit = None if reckoner is None else reckoner.config.frame_turn_max_deg
        if reckoner is not None and limit is not None:
            # The compass is absolute: how far the frame may turn from it is the compass's
            # to say.  Kept in the transform alone, a turn the walls got wrong was beyond
            # its reach: 2.5° taken at a corner sent a CiberRato robot 9 cm off sideways
            # four cells on, where it read walls as obstacles and stood 50 s against one
            # (our 14 x 7 lab, seed 6, one robot).
            turned = math.remainder(self.transform.theta - self._frame_theta, math.tau)
            bound = math.radians(limit)
            excess = turned - max(-bound, min(bound, turned))
            if excess:
                self._frame_theta += excess
                reckoner.turn_frame(excess)

    def rebase(self, origin: Pose) -> None:
        """The robot's odometry started over (reboot, RESET_ODOMETRY): map it to ``origin``."""
        self.transform = origin
        self._frame_theta = origin.theta
        for buf in (self._x, self._y, self._sin, self._cos):
            buf.clear()

    def _cm(self, m: float) -> float:
        cm = m * 100.0
        return self._hi_cm if cm >= self._hi_cm else (cm if cm > self._lo_cm else self._lo_cm)

    def _ground_bits(self, ground: tuple[bool, ...]) -> int:
        bits = self._bits.get(ground)
        if bits is None:
            if len(ground) != self._ground_n:
                raise ValueError(
                    f"profile {self.robot.name!r} has {self._ground_n} ground sensors, "
                    f"the observation {len(ground)}"
                )
            bits = self._bits[ground] = sum(1 << i for i, black in enumerate(ground) if black)
        return bits

    def _push_ground(self, bits: int) -> tuple[float, ...]:
        """Add one frame's ground bits; the weighted share of black per sensor."""
        buf, count, weighted = self._ground, self._ground_count, self._ground_weighted
        full = len(buf) == self._size
        oldest = buf[0] if full else 0
        buf.append(bits)
        if bits or oldest or any(count):
            n = len(buf)
            for bit in range(self._ground_n):
                new = bits >> bit & 1
                if full:  # every weight drops by one; the oldest's (1) drops to nothing
                    weighted[bit] += n * new - count[bit]
                    count[bit] += new - (oldest >> bit & 1)
                else:
                    weighted[bit] += n * new
                    count[bit] += new
            total = n * (n + 1) / 2
            return tuple([share / total for share in weighted])
        return self._no_black  # nothing black in the buffer: what the division gives (0.0 each)

    def _turn(self) -> tuple[float, float]:
        """cos and sin of the transform's heading, worked out once per transform."""
        transform = self.transform
        if transform is not self._turned_for:
            self._turned_for = transform
            self._turned = (math.cos(transform.theta), math.sin(transform.theta))
        return self._turned

    def update(self, obs: Observation) -> Perception:
        odometry = obs.odometry
        if odometry is None:
            if self.reckoner is None:
                raise ValueError(
                    f"profile {self.robot.name!r} expects odometry from the robot, "
                    "and this observation has none"
                )
            odometry = self.reckoner.advance(obs.compass, obs.collision, obs.t, obs.command_from_t)
        ox, oy, oth = odometry.x, odometry.y, odometry.theta
        # Both poses are ``transform.compose(...)``, spelt out (the same expressions, so
        # the same floats) with the transform's cos/sin worked out once, not per pose.
        transform = self.transform
        tx, ty, tth = transform.x, transform.y, transform.theta
        c, s = self._turn()
        pose = Pose(tx + c * ox - s * oy, ty + s * ox + c * oy, wrap_angle(tth + oth))
        xs, ys, sins, coss = self._x, self._y, self._sin, self._cos
        xs.append(ox)
        ys.append(oy)
        sins.append(math.sin(oth))
        coss.append(math.cos(oth))
        hi, lo = self._hi_cm, self._lo_cm
        latest = tuple(
            [
                hi if cm >= hi else (cm if cm > lo else lo)  # _cm, inlined
                for cm in [m * 100.0 for m in obs.ranges_m]
            ]
        )
        ir_cm = []
        for values, value in zip(self._ir_values, latest, strict=True):
            values.append(value)
            ordered = sorted(values)
            mid = len(ordered) // 2
            ir_cm.append(
                ordered[mid] if len(ordered) % 2 else (ordered[mid - 1] + ordered[mid]) / 2
            )
        g = obs.ground
        bits = self._bits.get(g)
        ground = self._push_ground(self._ground_bits(g) if bits is None else bits)
        n = len(xs)
        weights = _WEIGHTS[:n] if n <= len(_WEIGHTS) else range(1, n + 1)
        total = n * (n + 1) / 2
        ax = sum(map(mul, weights, xs)) / total
        ay = sum(map(mul, weights, ys)) / total
        ath = math.atan2(sum(map(mul, weights, sins)), sum(map(mul, weights, coss)))
        pose_avg = Pose(tx + c * ax - s * ay, ty + s * ax + c * ay, wrap_angle(tth + ath))
        left, front, right = self._roles
        return Perception(
            obs.t,
            obs.received_s,
            pose,
            pose_avg,
            tuple(ir_cm),
            latest,
            ground,
            sum(ground) / len(ground) >= self.config.ground_black_fraction,
            obs.status,
            self.offset_seq,
            obs,
            ir_cm[left],
            ir_cm[front],
            ir_cm[right],
        )
