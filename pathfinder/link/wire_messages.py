"""The seven messages of link protocol v1 as frozen dataclasses with fixed ``struct`` layouts.

Each class knows its type byte, its little-endian payload layout and, for the
fields the protocol restricts further than the integer width, the allowed
range.  Ranges are checked when *we* encode (so the runtime never puts a bad
value on the wire) but never when decoding: the robot must clamp what it
receives (MOTORS beyond ±100), so decoding keeps the raw numbers.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, make_dataclass
from typing import ClassVar

from pathfinder.robots.mr32 import SENSOR_RECORD, SensorFrame

PROTOCOL_VERSION = 1
"""The ``HELLO.version`` / ``HELLO_ACK.version`` this code speaks."""

_WIDTH = {
    "B": (0, 0xFF),
    "b": (-0x80, 0x7F),
    "H": (0, 0xFFFF),
    "h": (-0x8000, 0x7FFF),
    "I": (0, 0xFFFF_FFFF),
    "i": (-0x8000_0000, 0x7FFF_FFFF),
}


class _Message:
    """Shared packing logic; subclasses are slotted frozen dataclasses."""

    __slots__ = ()
    TYPE: ClassVar[int]
    FORMAT: ClassVar[str]
    LIMITS: ClassVar[dict[str, tuple[int, int]]] = {}

    @classmethod
    def payload_size(cls) -> int:
        return struct.calcsize(cls.FORMAT)

    def check(self) -> None:
        """Raise ValueError naming the message and field of any out-of-range value."""
        for name, code in zip(self.__slots__, self.FORMAT[1:], strict=True):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool):
                raise ValueError(f"{type(self).__name__}.{name} must be an int, not {value!r}")
            low, high = self.LIMITS.get(name, _WIDTH[code])
            if not low <= value <= high:
                raise ValueError(
                    f"{type(self).__name__}.{name} must be in {low}…{high}, not {value}"
                )

    def values(self) -> tuple[int, ...]:
        """The fields in wire order (cheaper than ``dataclasses.astuple``)."""
        return tuple(getattr(self, name) for name in self.__slots__)

    def pack(self) -> bytes:
        return struct.pack(self.FORMAT, *self.values())

    @classmethod
    def unpack(cls, payload: bytes) -> _Message:
        return cls(*struct.unpack(cls.FORMAT, payload))


@dataclass(frozen=True, slots=True)
class Hello(_Message):
    TYPE: ClassVar[int] = 0x01
    FORMAT: ClassVar[str] = "<B"
    version: int = PROTOCOL_VERSION


@dataclass(frozen=True, slots=True)
class Motors(_Message):
    TYPE: ClassVar[int] = 0x02
    FORMAT: ClassVar[str] = "<bbH"
    LIMITS: ClassVar[dict[str, tuple[int, int]]] = {
        "left": (-100, 100),
        "right": (-100, 100),
        "ttl_ms": (1, 1000),
    }
    left: int
    right: int
    ttl_ms: int


@dataclass(frozen=True, slots=True)
class CommandMsg(_Message):
    TYPE: ClassVar[int] = 0x03
    FORMAT: ClassVar[str] = "<BB"
    cmd_id: int
    command: int


@dataclass(frozen=True, slots=True)
class HelloAck(_Message):
    TYPE: ClassVar[int] = 0x81
    FORMAT: ClassVar[str] = "<BHIB"
    version: int
    firmware: int
    boot_id: int
    cycle_ms: int


def _to_frame(self: Sensors, received_s: float = 0.0, boot_id: int = 0) -> SensorFrame:
    return SensorFrame(*self.values(), received_s=received_s, boot_id=boot_id)


def _from_frame(cls: type[Sensors], frame: SensorFrame) -> Sensors:
    return cls(*(getattr(frame, name) for name in cls.__slots__))


# SENSORS carries exactly the fields of ``SensorFrame``'s record, in its order: the class
# is built from that one list rather than spelling the twelve fields out again.
Sensors = make_dataclass(
    "Sensors",
    [(name, int) for name in SENSOR_RECORD],
    bases=(_Message,),
    frozen=True,
    slots=True,
    namespace={
        "__doc__": "SENSORS: one cycle of the robot's readings, odometry and status.",
        "TYPE": 0x82,
        "FORMAT": "<IHHHBiihiiBB",
        "LIMITS": {
            "ir_left": (0, 1023),
            "ir_front": (0, 1023),
            "ir_right": (0, 1023),
            "ground": (0, 0x1F),
            "theta_mrad": (-3142, 3142),
            "status": (0, 0x1F),
        },
        "to_frame": _to_frame,
        "from_frame": classmethod(_from_frame),
    },
)


@dataclass(frozen=True, slots=True)
class CommandAck(_Message):
    TYPE: ClassVar[int] = 0x83
    FORMAT: ClassVar[str] = "<BB"
    LIMITS: ClassVar[dict[str, tuple[int, int]]] = {"result": (0, 2)}
    cmd_id: int
    result: int


@dataclass(frozen=True, slots=True)
class LinkStats(_Message):
    TYPE: ClassVar[int] = 0x84
    FORMAT: ClassVar[str] = "<HHHHHH"
    rx_ok: int
    crc: int
    framing: int
    length: int
    lost: int
    watchdog_trips: int


Message = Hello | Motors | CommandMsg | HelloAck | Sensors | CommandAck | LinkStats

MESSAGE_TYPES: dict[int, type[_Message]] = {
    cls.TYPE: cls for cls in (Hello, Motors, CommandMsg, HelloAck, Sensors, CommandAck, LinkStats)
}
PC_TO_ROBOT = (Hello, Motors, CommandMsg)
ROBOT_TO_PC = (HelloAck, Sensors, CommandAck, LinkStats)
