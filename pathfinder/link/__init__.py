"""Link protocol v1: the serial line between the runtime and the robot (docs/robot-link-v1.md).

``codec`` is the pure wire format, ``serial_connection`` the runtime's side,
``firmware`` + ``emulator`` a robot side on the simulator, ``relay`` a faulty
cable for tests.
"""

from __future__ import annotations

import importlib
from typing import Any

# Loaded on first use: ``pathfinder.link.config`` alone (every run's timing)
# must not pull in the serial stack, which only a run on a real robot needs.
_HOMES = {
    "Decoder": "codec",
    "crc16": "codec",
    "encode": "codec",
    "FirmwareConfig": "config",
    "LinkConfig": "config",
    "SerialConnection": "serial_connection",
    **{
        name: "wire_messages"
        for name in (
            "CommandAck",
            "CommandMsg",
            "Hello",
            "HelloAck",
            "LinkStats",
            "Message",
            "Motors",
            "Sensors",
        )
    },
}


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{home}"), name)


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
