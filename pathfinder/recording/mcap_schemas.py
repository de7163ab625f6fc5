"""JSON Schemas of the telemetry message types, for MCAP channels.

Foxglove and Lichtblick use a channel's schema to offer fields for plots and
the raw-message panel, so the numeric fields of the per-cycle messages are
spelled out; rarer messages get a permissive object schema.
"""

from __future__ import annotations

from typing import Any

_NUM = {"type": "number"}
_INT = {"type": "integer"}
_STR = {"type": "string"}
_BOOL = {"type": "boolean"}


def _obj(props: dict[str, Any], **extra: Any) -> dict[str, Any]:
    return {"type": "object", "properties": props, **extra}


_POSE = _obj({"x": _NUM, "y": _NUM, "theta": _NUM})
_PAIR = {"type": "array", "items": _NUM, "minItems": 2, "maxItems": 2}
_CELLS = {"type": "array", "items": {"type": "array", "items": _INT}}

SCHEMAS: dict[str, dict[str, Any]] = {
    "sensors": _obj(
        {
            "run_id": _INT,
            "t": _NUM,
            "raw": _obj(
                {
                    k: _INT
                    for k in (
                        "ir_left",
                        "ir_front",
                        "ir_right",
                        "ground",
                        "x_mm",
                        "y_mm",
                        "theta_mrad",
                        "ticks_left",
                        "ticks_right",
                        "status",
                    )
                }
            ),
            "filtered": _obj(
                {
                    "ir_cm": _obj({"left": _NUM, "front": _NUM, "right": _NUM}),
                    "ground": {"type": "array", "items": _BOOL},
                    "odometry": _POSE,
                }
            ),
        }
    ),
    "arbiter": _obj(
        {
            "run_id": _INT,
            "t": _NUM,
            "phase": _STR,
            "list": {"type": "array", "items": _STR},
            "tests": {"type": "object", "additionalProperties": _BOOL},
            "active": {"type": ["string", "null"]},
            "behaviour_state": _STR,
            "pose": _POSE,
            "cell": _CELLS["items"],
            "true_pose": {"anyOf": [_POSE, {"type": "null"}]},
        }
    ),
    "motors": _obj({"run_id": _INT, "t": _NUM, "target": _PAIR, "command": _PAIR}),
    "map": _obj(
        {
            "run_id": _INT,
            "t": _NUM,
            "version": _INT,
            "map": {"type": "object"},
            "path": _CELLS,
            "visited": _CELLS,
        }
    ),
    "state": _obj({"state": _STR, "run_id": _INT, "reason": _STR}),
    "link": _obj({"status": {"type": "object"}}),
    "skipped": _obj({"count": _INT}),
    "recording": _obj({"format": _INT, "recording_id": _STR, "run_id": _INT}),
}

GENERIC: dict[str, Any] = {"type": "object"}

# Foxglove's own log schema, so the Log panel shows the run's log lines.
FOXGLOVE_LOG: dict[str, Any] = _obj(
    {
        "timestamp": _obj({"sec": _INT, "nsec": _INT}),
        "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
        "message": _STR,
        "name": _STR,
        "file": _STR,
        "line": _INT,
    }
)

LOG_LEVELS = {"debug": 1, "info": 2, "warning": 3, "warn": 3, "error": 4, "critical": 5, "fatal": 5}
