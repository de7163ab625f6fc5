"""The paper's sensor module: circular buffers, filters and position offsets.

Obstacle distances are median-filtered (the IR sensors' outliers are spikes);
everything else gets a weighted average with weights 1…N, newest heaviest, and
the heading is averaged through sin/cos so that 355° and 5° average to 0°.
Odometry arrives in the robot's boot frame; the filter maps it into the arena
through a transform that starts at the start cell and absorbs every position
offset the behaviours report, so all later readings include it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from operator import mul

from pathfinder.agent.config import FilterConfig
from pathfinder.config import IRModelConfig
from pathfinder.connection import SensorFrame
from pathfinder.types import Pose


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
_ADC_VALUES = 1024  # the IR sensors' 10-bit ADC
_GROUND_BITS = 5  # line sensors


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


def adc_to_cm(adc: float, ir: IRModelConfig, hi: float) -> float:
    """The paper's law ``d = 6200 / (ADC − 80)``, clamped to the sensor's minimum…``hi`` cm."""
    excess = adc - ir.offset
    if excess <= 0:
        return hi
    return min(hi, max(ir.min_range_cm, ir.gain / excess))


@dataclass(frozen=True, slots=True)
class Perception:
    """One filtered view of the robot, what behaviours decide on."""

    t: float  # robot time, s
    received_s: float  # local clock time the frame arrived
    pose: Pose  # arena pose from the newest odometry, offsets included
    pose_avg: Pose  # the paper's weighted average of the buffered poses (what the traces plot)
    ir_cm: tuple[float, float, float]  # median, left / front / right
    ir_latest_cm: tuple[float, float, float]  # newest reading only, for moving looks
    ground: tuple[float, ...]  # weighted share of black per line sensor
    black: bool
    status: int
    offset_seq: int  # how many reported offsets this perception includes
    frame: SensorFrame


class SensorFilter:
    """Turns SENSORS frames into Perceptions; one instance per run.

    Each frame does only the work its own values need: an IR reading is
    converted once (through a table of every ADC value), a heading's sin/cos
    once, and the ground shares are kept as running integer sums.  The
    averages and medians then combine the buffered per-frame results in the
    same order as recomputing them from scratch would, so a Perception is the
    same, bit for bit, as the plain recomputation (see tests/test_filters.py).
    """

    def __init__(self, config: FilterConfig, ir: IRModelConfig, origin: Pose) -> None:
        self.config = config
        self.ir = ir
        self.transform = origin  # odometry frame → arena frame
        self.offset_seq = 0
        size = self._size = config.buffer_size
        self._ir = [CircularBuffer(size) for _ in range(3)]
        self._ir_values = [buf.values() for buf in self._ir]
        self._ground: deque[int] = deque(maxlen=size)
        # Per line sensor: plain and 1…N-weighted counts of black over the buffer.
        self._ground_count = [0] * _GROUND_BITS
        self._ground_weighted = [0] * _GROUND_BITS
        # Poses are buffered in the odometry frame: the transform is rigid, so
        # averaging then transforming equals transforming then averaging, and
        # an offset never has to rewrite the buffer.
        self._x: deque[float] = deque(maxlen=size)
        self._y: deque[float] = deque(maxlen=size)
        self._sin: deque[float] = deque(maxlen=size)  # of the buffered headings
        self._cos: deque[float] = deque(maxlen=size)
        hi = config.ir_max_cm
        self._cm_of_adc = tuple(adc_to_cm(adc, ir, hi) for adc in range(_ADC_VALUES))

    def report_offset(self, correction: Pose) -> None:
        """Apply a pose correction reported by a behaviour to every later reading.

        ``correction`` is a world-frame rigid motion: the corrected pose is
        ``correction ⊕ pose``.
        """
        self.transform = correction.compose(self.transform)
        self.offset_seq += 1

    def rebase(self, origin: Pose) -> None:
        """The robot's odometry started over (reboot, RESET_ODOMETRY): map it to ``origin``."""
        self.transform = origin
        for buf in (self._x, self._y, self._sin, self._cos):
            buf.clear()

    def _cm(self, adc: int) -> float:
        table = self._cm_of_adc
        if adc.__class__ is int and 0 <= adc < _ADC_VALUES:
            return table[adc]
        return adc_to_cm(adc, self.ir, self.config.ir_max_cm)

    def _push_ground(self, bits: int) -> tuple[float, ...]:
        """Add one frame's line-sensor bits; the weighted share of black per sensor."""
        buf, count, weighted = self._ground, self._ground_count, self._ground_weighted
        full = len(buf) == self._size
        oldest = buf[0] if full else 0
        buf.append(bits)
        n = len(buf)
        if bits or oldest or any(count):
            for bit in range(_GROUND_BITS):
                new = bits >> bit & 1
                if full:  # every weight drops by one; the oldest's (1) drops to nothing
                    weighted[bit] += n * new - count[bit]
                    count[bit] += new - (oldest >> bit & 1)
                else:
                    weighted[bit] += n * new
                    count[bit] += new
        total = n * (n + 1) / 2
        return tuple(share / total for share in weighted)

    def update(self, frame: SensorFrame) -> Perception:
        cfg = self.config
        ox, oy, oth = frame.x_mm / 1000.0, frame.y_mm / 1000.0, frame.theta_mrad / 1000.0
        transform = self.transform
        pose = transform.compose(Pose(ox, oy, oth))
        xs, ys, sins, coss = self._x, self._y, self._sin, self._cos
        xs.append(ox)
        ys.append(oy)
        sins.append(math.sin(oth))
        coss.append(math.cos(oth))
        cm = self._cm
        latest = (cm(frame.ir_left), cm(frame.ir_front), cm(frame.ir_right))
        ir_values = self._ir_values
        ir_cm = []
        for values, value in zip(ir_values, latest, strict=True):
            values.append(value)
            ordered = sorted(values)
            mid = len(ordered) // 2
            ir_cm.append(
                ordered[mid] if len(ordered) % 2 else (ordered[mid - 1] + ordered[mid]) / 2
            )
        ground = self._push_ground(frame.ground)
        n = len(xs)
        weights = _WEIGHTS[:n] if n <= len(_WEIGHTS) else range(1, n + 1)
        total = n * (n + 1) / 2
        pose_avg = transform.compose(
            Pose(
                sum(map(mul, weights, xs)) / total,
                sum(map(mul, weights, ys)) / total,
                math.atan2(sum(map(mul, weights, sins)), sum(map(mul, weights, coss))),
            )
        )
        return Perception(
            t=frame.t_ms / 1000.0,
            received_s=frame.received_s,
            pose=pose,
            pose_avg=pose_avg,
            ir_cm=(ir_cm[0], ir_cm[1], ir_cm[2]),
            ir_latest_cm=latest,
            ground=ground,
            black=sum(ground) / len(ground) >= cfg.ground_black_fraction,
            status=frame.status,
            offset_seq=self.offset_seq,
            frame=frame,
        )
