"""JSON Schemas of the telemetry message types, for MCAP channels.

Foxglove and Lichtblick use a channel's schema to offer fields for plots and
the raw-message panel.  The schemas are derived from the message declarations
in ``pathfinder.telemetry.messages``, so a field added there reaches the MCAP
files without a second list to keep in step.
"""

from __future__ import annotations

import types
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints, is_typeddict

from pathfinder.telemetry.messages import MESSAGES

_SCALARS: dict[Any, dict[str, Any]] = {
    int: {"type": "integer"},
    float: {"type": "number"},
    str: {"type": "string"},
    bool: {"type": "boolean"},
    type(None): {"type": "null"},
}


def json_schema(tp: Any) -> dict[str, Any]:
    """The JSON Schema of one annotation (TypedDicts, lists, dicts, unions, literals)."""
    if tp in _SCALARS:
        return dict(_SCALARS[tp])
    if tp is Any:
        return {}
    if is_typeddict(tp):
        hints = get_type_hints(tp)
        return {"type": "object", "properties": {k: json_schema(v) for k, v in hints.items()}}
    origin, args = get_origin(tp), get_args(tp)
    if origin is Literal:
        return {"enum": list(args)}
    if origin in (Union, types.UnionType):
        return {"anyOf": [json_schema(a) for a in args]}
    if origin is list:
        return {"type": "array", "items": json_schema(args[0])}
    if origin is dict:
        return {"type": "object", "additionalProperties": json_schema(args[1])}
    raise TypeError(f"no JSON Schema for {tp!r}")


SCHEMAS: dict[str, dict[str, Any]] = {kind: json_schema(tp) for kind, tp in MESSAGES.items()}

GENERIC: dict[str, Any] = {"type": "object"}

_INT, _STR = {"type": "integer"}, {"type": "string"}

# Foxglove's own log schema, so the Log panel shows the run's log lines.
FOXGLOVE_LOG: dict[str, Any] = {
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": _INT, "nsec": _INT}},
        "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
        "message": _STR,
        "name": _STR,
        "file": _STR,
        "line": _INT,
    },
}

LOG_LEVELS = {"debug": 1, "info": 2, "warning": 3, "warn": 3, "error": 4, "critical": 5, "fatal": 5}
