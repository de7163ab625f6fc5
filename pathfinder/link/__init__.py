"""Link protocol v1: the serial line between the runtime and the robot (docs/robot-link-v1.md).

``codec`` is the pure wire format, ``serial_connection`` the runtime's side,
``firmware`` + ``emulator`` a robot side on the simulator, ``relay`` a faulty
cable for tests.
"""

from pathfinder.link.codec import Decoder, crc16, encode
from pathfinder.link.config import FirmwareConfig, LinkConfig
from pathfinder.link.serial_connection import SerialConnection
from pathfinder.link.wire_messages import (
    CommandAck,
    CommandMsg,
    Hello,
    HelloAck,
    LinkStats,
    Message,
    Motors,
    Sensors,
)

__all__ = [
    "CommandAck",
    "CommandMsg",
    "Decoder",
    "FirmwareConfig",
    "Hello",
    "HelloAck",
    "LinkConfig",
    "LinkStats",
    "Message",
    "Motors",
    "Sensors",
    "SerialConnection",
    "crc16",
    "encode",
]
