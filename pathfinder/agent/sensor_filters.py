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
    """Turns SENSORS frames into Perceptions; one instance per run."""

    def __init__(self, config: FilterConfig, ir: IRModelConfig, origin: Pose) -> None:
        self.config = config
        self.ir = ir
        self.transform = origin  # odometry frame → arena frame
        self.offset_seq = 0
        size = config.buffer_size
        self._ir = [CircularBuffer(size) for _ in range(3)]
        self._ground: deque[int] = deque(maxlen=size)
        # Poses are buffered in the odometry frame: the transform is rigid, so
        # averaging then transforming equals transforming then averaging, and
        # an offset never has to rewrite the buffer.
        self._x = CircularBuffer(size)
        self._y = CircularBuffer(size)
        self._theta = CircularBuffer(size)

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
        for buf in (self._x, self._y, self._theta):
            buf.clear()

    def update(self, frame: SensorFrame) -> Perception:
        cfg = self.config
        ox, oy, oth = frame.x_mm / 1000.0, frame.y_mm / 1000.0, frame.theta_mrad / 1000.0
        pose = self.transform.compose(Pose(ox, oy, oth))
        self._x.push(ox)
        self._y.push(oy)
        self._theta.push(oth)
        latest = []
        for buf, adc in zip(self._ir, (frame.ir_left, frame.ir_front, frame.ir_right), strict=True):
            cm = adc_to_cm(adc, self.ir, cfg.ir_max_cm)
            buf.push(cm)
            latest.append(cm)
        self._ground.append(frame.ground)
        shares = [0, 0, 0, 0, 0]
        for weight, bits in enumerate(self._ground, 1):
            if bits:
                for bit in range(5):
                    if bits >> bit & 1:
                        shares[bit] += weight
        total = len(self._ground) * (len(self._ground) + 1) / 2
        ground = tuple(share / total for share in shares)
        pose_avg = self.transform.compose(
            Pose(
                weighted_average(self._x.values()),
                weighted_average(self._y.values()),
                angle_average(self._theta.values()),
            )
        )
        ir_cm = (
            median(self._ir[0].values()),
            median(self._ir[1].values()),
            median(self._ir[2].values()),
        )
        return Perception(
            t=frame.t_ms / 1000.0,
            received_s=frame.received_s,
            pose=pose,
            pose_avg=pose_avg,
            ir_cm=ir_cm,
            ir_latest_cm=(latest[0], latest[1], latest[2]),
            ground=ground,
            black=sum(ground) / len(ground) >= cfg.ground_black_fraction,
            status=frame.status,
            offset_seq=self.offset_seq,
            frame=frame,
        )
