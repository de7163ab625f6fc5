"""The MR32: its SENSORS record (link protocol v1), its conversion to ``Observation``, its profile.

This is the one place that knows what the MR32 reports: three Sharp IR
sensors as 10-bit ADC counts, five line sensors as bits, odometry in mm and
mrad.  Our simulator and the serial link both deliver that record, so both
hand it through here; the agent only ever sees metres, radians and booleans.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, fields

from pathfinder.config import ArenaConfig, IRModelConfig, RobotConfig
from pathfinder.connection import Observation
from pathfinder.records import quick_init
from pathfinder.robots.robot import Robot
from pathfinder.types import Pose


@quick_init
@dataclass(frozen=True, slots=True)
class SensorFrame:
    """One ``SENSORS`` message plus the local time it arrived (``received_s``).

    Odometry (``x_mm``, ``y_mm``, ``theta_mrad``) is in the robot's own frame:
    its pose at boot or at the last RESET_ODOMETRY, +x ahead, +y to the left.
    """

    t_ms: int
    ir_left: int
    ir_front: int
    ir_right: int
    ground: int
    x_mm: int
    y_mm: int
    theta_mrad: int
    ticks_left: int
    ticks_right: int
    status: int
    battery_dv: int
    received_s: float = 0.0
    boot_id: int = 0

    def stamped(self, received_s: float) -> SensorFrame:
        """This frame as received at ``received_s`` (cheaper than dataclasses.replace)."""
        return SensorFrame(
            self.t_ms,
            self.ir_left,
            self.ir_front,
            self.ir_right,
            self.ground,
            self.x_mm,
            self.y_mm,
            self.theta_mrad,
            self.ticks_left,
            self.ticks_right,
            self.status,
            self.battery_dv,
            received_s,
            self.boot_id,
        )

    @property
    def ground_bits(self) -> tuple[bool, ...]:
        """The five line sensors, left to right; True is black floor."""
        return tuple(bool(self.ground >> i & 1) for i in range(5))


SENSOR_RECORD: tuple[str, ...] = tuple(
    f.name for f in fields(SensorFrame) if f.name not in ("received_s", "boot_id")
)
"""The SENSORS record's fields in wire order: spelled out once, in ``SensorFrame``; the
link's message and the simulator's readings are built from it."""


ADC_VALUES = 1024  # the IR sensors' 10-bit ADC
GROUND_BITS = 5  # line sensors, left to right
_IR_FIELD = {"left": "ir_left", "front": "ir_front", "right": "ir_right"}
_USUAL_ORDER = ("ir_left", "ir_front", "ir_right")


def adc_to_cm(adc: float, ir: IRModelConfig, hi: float) -> float:
    """The paper's law ``d = 6200 / (ADC − 80)``, clamped to the sensor's minimum…``hi`` cm."""
    excess = adc - ir.offset
    if excess <= 0:
        return hi
    return min(hi, max(ir.min_range_cm, ir.gain / excess))


def adc_to_m(adc: float, ir: IRModelConfig) -> float:
    """The paper's law in metres: ``inf`` past the sensor's range, its minimum when closer."""
    excess = adc - ir.offset
    if excess <= 0:
        return math.inf
    cm = ir.gain / excess
    if cm > ir.max_range_cm:
        return math.inf
    return max(ir.min_range_cm, cm) / 100.0


def _m_table(ir: IRModelConfig) -> tuple[float, ...]:
    """``adc_to_m`` of every ADC count: its expressions on the model's values, read once
    (the table is built for every run, and a model's field costs more than a local)."""
    offset, gain, lo, hi, inf = ir.offset, ir.gain, ir.min_range_cm, ir.max_range_cm, math.inf
    table = []
    for adc in range(ADC_VALUES):
        excess = adc - offset
        cm = inf if excess <= 0 else gain / excess
        table.append(inf if cm > hi else max(lo, cm) / 100.0)
    return tuple(table)


class MR32Observer:
    """Converts SENSORS frames for one profile (its sensor order, its IR law)."""

    def __init__(self, robot: RobotConfig, ir: IRModelConfig) -> None:
        unknown = [s.name for s in robot.ir_sensors if s.name not in _IR_FIELD]
        if unknown:
            raise ValueError(
                f"the MR32 has left, front and right IR sensors; profile {robot.name!r} "
                f"also names {unknown}"
            )
        self.ir = ir
        self._fields = tuple(_IR_FIELD[s.name] for s in robot.ir_sensors)
        self._usual = self._fields == _USUAL_ORDER
        self._m_of_adc = _m_table(ir)
        self._ground = tuple(
            tuple(bool(bits >> i & 1) for i in range(GROUND_BITS)) for bits in range(32)
        )

    def _m(self, adc: int) -> float:
        if adc.__class__ is int and 0 <= adc < ADC_VALUES:
            return self._m_of_adc[adc]
        return adc_to_m(adc, self.ir)

    def __call__(self, frame: SensorFrame) -> Observation:
        m = self._m
        if self._usual:  # no getattr per cycle, and the table inlined
            table = self._m_of_adc
            a, b, c = frame.ir_left, frame.ir_front, frame.ir_right
            ranges = (
                table[a] if a.__class__ is int and 0 <= a < ADC_VALUES else m(a),
                table[b] if b.__class__ is int and 0 <= b < ADC_VALUES else m(b),
                table[c] if c.__class__ is int and 0 <= c < ADC_VALUES else m(c),
            )
        else:
            ranges = tuple(m(getattr(frame, name)) for name in self._fields)
        bits = frame.ground
        ground = (
            self._ground[bits]
            if 0 <= bits < 32
            else tuple(bool(bits >> i & 1) for i in range(GROUND_BITS))
        )
        return Observation(
            frame.t_ms / 1000.0,
            ranges,
            ground,
            Pose(frame.x_mm / 1000.0, frame.y_mm / 1000.0, frame.theta_mrad / 1000.0),
            None,
            frame.status,
            frame.received_s,
            frame.boot_id,
            False,
            frame,
        )


class MR32Readings(abc.ABC):
    """The ``read_observation`` of a connection that delivers the MR32's SENSORS frames."""

    _observer: MR32Observer | None = None

    @abc.abstractmethod
    async def read_frame(self) -> SensorFrame:
        """The next SENSORS frame; raises LinkLost if the link went down."""

    def use_profile(self, robot: RobotConfig, ir: IRModelConfig) -> None:
        self._observer = MR32Observer(robot, ir)

    async def read_observation(self) -> Observation:
        observer = self._observer
        if observer is None:
            observer = self._observer = MR32Observer(RobotConfig(), IRModelConfig())
        return observer(await self.read_frame())


ROBOT = Robot(name="mr32", config=RobotConfig(), arena=ArenaConfig())
"""The MR32 is the models' defaults (``RobotConfig``, ``ArenaConfig``): its agent needs no
settings of its own, and a user's ``[robot]`` section is kept as it is."""
