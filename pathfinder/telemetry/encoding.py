"""Strict JSON for telemetry: what a browser's ``JSON.parse`` and Foxglove accept.

Python's ``json`` writes ``NaN`` and ``Infinity`` by default, which are not
JSON; a single non-finite filter output would then break every client's parser.
Such values become ``null`` instead, and the fast path stays one ``dumps`` call.
"""

from __future__ import annotations

import json
import math
from collections import OrderedDict
from typing import Any

_COMPACT = (",", ":")


def encode(message: Any) -> str:
    try:
        return json.dumps(message, separators=_COMPACT, allow_nan=False)
    except ValueError:
        return json.dumps(_finite(message), separators=_COMPACT, allow_nan=False)


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


class EncodeCache:
    """Encodes each hub message once however many clients send it.

    The hub hands every subscriber the same dict object, so identity is the key;
    the cache holds a reference to each message so an id cannot be reused while
    its entry is alive.
    """

    def __init__(self, size: int) -> None:
        self._size = size
        self._entries: OrderedDict[int, tuple[Any, str]] = OrderedDict()
        self.hits = 0

    def encode(self, message: Any) -> str:
        key = id(message)
        entry = self._entries.get(key)
        if entry is not None and entry[0] is message:
            self.hits += 1
            return entry[1]
        text = encode(message)
        self._entries[key] = (message, text)
        if len(self._entries) > self._size:
            self._entries.popitem(last=False)
        return text
