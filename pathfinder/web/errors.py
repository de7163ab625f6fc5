"""422 bodies that name the field and never repeat a large input.

FastAPI's own handler puts each offending value back into the error (its
``input``); a 300 MB string field came back as a 300 MB error.  Here an entry
keeps its ``loc``, ``msg`` and ``type``, and carries the input only when it is a
short scalar, which is all a user needs to spot a typo.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

MAX_ECHOED_CHARS = 64
"""A string input longer than this is not echoed (its length is, in ``input_length``)."""


def _short_input(value: Any) -> tuple[bool, Any]:
    if value is None or isinstance(value, bool | int):
        return (abs(value) < 10**18 if type(value) is int else True), value
    if isinstance(value, float):
        return True, value if math.isfinite(value) else str(value)
    if isinstance(value, str):
        return len(value) <= MAX_ECHOED_CHARS, value
    return False, None


def validation_errors(errors: Sequence[Any]) -> list[dict[str, Any]]:
    out = []
    for error in errors:
        entry: dict[str, Any] = {
            "loc": [p if isinstance(p, int | str) else str(p) for p in error.get("loc", ())],
            "msg": str(error.get("msg", ""))[:500],
            "type": str(error.get("type", "value_error")),
        }
        if "input" in error:
            short, value = _short_input(error["input"])
            if short:
                entry["input"] = value
            elif isinstance(error["input"], str | bytes | list | dict):
                entry["input_length"] = len(error["input"])
        out.append(entry)
    return out
