"""A recording, indexed by robot time: what the run looked like at any moment, fast.

Replay (the dashboard's slider, ``GET /api/runs/{id}/state?t=``) asks for the
state at an arbitrary robot time, over and over while a slider is dragged or
played at ×50.  Reading the file from its start for every answer would take
seconds on a 64 × 64 run, so the file is read once into per-stream lists
sorted by robot time (a bisection finds the last message at or before ``t``)
and the map — sent as deltas — is kept as *keyframes*: every
``KEYFRAME_EVERY``-th map message is stored merged whole, so a seek merges at
most that many deltas on top of one.

The recording of the active run grows while it is replayed: ``refresh`` reads
only what was appended (the gzip stream's decompressor is kept between reads),
so following the live run costs what it appends, not the whole file again.

Messages without a ``t`` (state, link, robot, the header) take the robot time
of the message before them in the file: that is when they happened.
"""

from __future__ import annotations

import bisect
import json
import os
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pathfinder.recording.reader import (
    MAX_LINE_BYTES,
    Record,
    RecordingError,
    _parse,
    open_recording,
)
from pathfinder.recording.robot_time import robot_t
from pathfinder.telemetry.map_merge import merge_map as _merge_map

KEYFRAME_EVERY = 32
"""Map messages between two stored whole maps: a seek merges at most this many deltas."""
TRAIL_POINTS = 4000
"""Most pose-trail points a snapshot carries (longer trails are thinned evenly)."""
LOG_LINES = 200
"""Log lines up to the cursor a snapshot carries (the dashboard's log keeps 600)."""
_CHUNK = 256 * 1024
_GZIP_MAGIC = b"\x1f\x8b"


class TailReader:
    """The records of a file, read in steps: each ``read_new`` returns only what was appended.

    A line not yet ended with a newline is held until it is (the writer may be
    half-way through it); a damaged complete line is an error naming the line.
    """

    def __init__(self, path: Path, max_line_bytes: int = MAX_LINE_BYTES) -> None:
        self.path = path
        self.max_line_bytes = max_line_bytes
        self.offset = 0  # bytes of the file consumed
        self.lines = 0  # lines parsed (for error messages)
        self._inflater: Any = None
        self._compressed: bool | None = None
        self._partial = bytearray()

    def read_new(self) -> list[tuple[bytes, Record]]:
        """The complete records appended since the last call, each as its line and parsed."""
        out: list[tuple[bytes, Record]] = []
        for raw in self.new_lines():
            try:
                out.append((raw, _parse(raw)))
            except ValueError as exc:
                raise RecordingError(f"{self.path}, line {self.lines}: {exc}") from None
        return out

    def new_lines(self) -> Iterator[bytes]:
        """The complete, non-blank lines appended since the last call, decompressed.

        Decompression is bounded per step (``_CHUNK`` out at a time), so a small
        file cannot expand into memory at once.
        """
        with open_recording(self.path) as fh:
            if self._compressed is None:
                head = fh.read(len(_GZIP_MAGIC))
                if len(head) < len(_GZIP_MAGIC):
                    return  # nothing (or too little) written yet
                self._compressed = head == _GZIP_MAGIC
                if self._compressed:
                    self._inflater = zlib.decompressobj(zlib.MAX_WBITS | 16)
            fh.seek(self.offset)
            while data := fh.read(_CHUNK):
                self.offset += len(data)
                if not self._compressed:
                    yield from self._split(data)
                    continue
                inflater = self._inflater
                while data and not inflater.eof:
                    try:
                        out = inflater.decompress(data, _CHUNK)
                    except zlib.error as exc:
                        raise self._error(f"compressed data damaged ({exc})") from None
                    data = inflater.unconsumed_tail
                    yield from self._split(out)
                if inflater.eof:
                    return  # the trailer was written: anything after is not ours

    def _split(self, data: bytes) -> Iterator[bytes]:
        partial = self._partial
        start = 0
        while (cut := data.find(b"\n", start)) >= 0:
            partial += data[start:cut]
            start = cut + 1
            self.lines += 1
            if partial.strip():
                yield bytes(partial)
            partial.clear()
        partial += data[start:]
        if len(partial) > self.max_line_bytes:
            raise self._error(f"longer than {self.max_line_bytes} bytes")

    def _error(self, what: str) -> RecordingError:
        return RecordingError(f"{self.path}, line {self.lines + 1}: {what}")


def merge_map(held: dict[str, Any] | None, message: dict[str, Any]) -> dict[str, Any] | None:
    """``runtime.map_delta.merge_map`` for messages read from a file: a map message that is
    not one (no cell list, a cell without coordinates) gives None, as a lost delta does."""
    try:
        merged = _merge_map(held, message)
    except (KeyError, TypeError, ValueError):
        return None
    if merged is None or not isinstance((merged.get("map") or {}).get("cells"), list):
        return None
    return merged


@dataclass
class _Stream:
    """One message type's messages in robot-time order, with their times for bisection.

    A ``packed`` stream (the per-cycle ones: tens of thousands of messages on a long
    run) keeps each message as its file line, bytes, and parses it when asked: held
    as dicts they would be millions of objects for the garbage collector to walk on
    every full collection, a pause of the whole server (the robot's loop included).
    """

    packed: bool = False
    times: list[float] = field(default_factory=list)
    items: list[Any] = field(default_factory=list)

    def add(self, t: float, msg: dict[str, Any], raw: bytes) -> None:
        if self.times and t < self.times[-1]:
            t = self.times[-1]  # never out of order (a real robot's clock may step back)
        self.times.append(t)
        self.items.append(raw if self.packed else msg)

    def message(self, i: int) -> dict[str, Any]:
        item = self.items[i]
        if self.packed:
            msg: dict[str, Any] = json.loads(item)["msg"]
            return msg
        held: dict[str, Any] = item
        return held

    def upto(self, t: float) -> int:
        """How many messages are at or before ``t``."""
        return bisect.bisect_right(self.times, t)

    def last(self, t: float) -> dict[str, Any] | None:
        i = self.upto(t)
        return self.message(i - 1) if i else None

    def window(self, t0: float, t1: float) -> list[dict[str, Any]]:
        lo, hi = bisect.bisect_left(self.times, t0), bisect.bisect_right(self.times, t1)
        return [self.message(i) for i in range(lo, hi)]


class RunIndex:
    """Everything a replay asks of one recording, answered by bisection and keyframes."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.reader = TailReader(path)
        self.header: dict[str, Any] | None = None
        self.robot: dict[str, Any] | None = None
        self.summary: dict[str, Any] | None = None
        self.summary_t: float | None = None
        self.t_first: float | None = None  # the first per-cycle message's robot time
        self.t_last = 0.0
        self.streams: dict[str, _Stream] = {
            k: _Stream(packed=k in ("arbiter", "sensors", "motors", "log", "link"))
            for k in ("arbiter", "sensors", "motors", "log", "state", "link", "competition")
        }
        self.maps = _Stream()
        self._keyframes: list[dict[str, Any] | None] = []  # one per KEYFRAME_EVERY maps
        self._merged: dict[str, Any] | None = None  # the map with every delta so far
        self.decisions: list[float] = []  # robot times the decision changed
        self._decision: tuple[Any, ...] | None = None
        self.poses: list[tuple[float, float]] = []  # the arbiter's poses, as streams["arbiter"]
        self.size = -1
        self.mtime_ns = -1
        self.refresh()

    # -- reading ---------------------------------------------------------------

    def refresh(self) -> bool:
        """Read what was appended since the last call; False when the file has not changed."""
        try:
            info = os.stat(self.path)
        except OSError as exc:
            raise RecordingError(f"{self.path}: cannot read: {exc.strerror or exc}") from None
        if (info.st_size, info.st_mtime_ns) == (self.size, self.mtime_ns):
            return False
        self.size, self.mtime_ns = info.st_size, info.st_mtime_ns
        for raw, record in self.reader.read_new():
            self._add(record.msg, raw)
        return True

    def _add(self, msg: dict[str, Any], raw: bytes) -> None:
        kind = msg.get("type")
        t = robot_t(msg)
        if t is not None and kind in ("sensors", "arbiter", "motors") and self.t_first is None:
            self.t_first = t
        if t is None or t < self.t_last:
            t = self.t_last  # no time of its own, or the mapper's 0.0 on a robot's boot clock
        self.t_last = t
        if kind == "recording":
            self.header = msg
        elif kind == "robot":
            self.robot = msg
        elif kind == "summary":
            self.summary, self.summary_t = msg, t
        elif kind == "map":
            self._add_map(t, msg)
        elif kind in self.streams:
            self.streams[kind].add(t, msg, raw)
            if kind == "arbiter":
                pose = msg.get("pose") or {}
                self.poses.append((float(pose.get("x", 0.0)), float(pose.get("y", 0.0))))
                key = (msg.get("phase"), msg.get("active"), msg.get("behaviour_state"))
                if key != self._decision:
                    self._decision = key
                    self.decisions.append(self.streams["arbiter"].times[-1])

    def _add_map(self, t: float, msg: dict[str, Any]) -> None:
        merged = merge_map(self._merged, msg)
        self._merged = merged
        if len(self.maps.items) % KEYFRAME_EVERY == 0:
            self._keyframes.append(merged)
        self.maps.add(t, msg, b"")

    # -- answers ---------------------------------------------------------------

    @property
    def span(self) -> tuple[float, float]:
        """The robot times a slider covers: the first control cycle to the last message."""
        start = self.t_first if self.t_first is not None else 0.0
        return start, max(start, self.t_last)

    def map_at(self, t: float) -> dict[str, Any] | None:
        """The whole map message as it stood at ``t`` (None before the first, or after a gap)."""
        n = self.maps.upto(t)
        if n == 0:
            return None
        last = n - 1
        k = last // KEYFRAME_EVERY
        held = self._keyframes[k]
        for i in range(k * KEYFRAME_EVERY + 1, last + 1):
            held = merge_map(held, self.maps.items[i])
        if held is None:  # a delta lost in the file: from the latest whole map before it
            items = self.maps.items
            full = next((i for i in range(last, -1, -1) if items[i].get("full", True)), None)
            if full is None:
                return None
            held = items[full]
            for i in range(full + 1, last + 1):
                merged = merge_map(held, items[i])
                if merged is None:
                    break  # as far as the deltas go
                held = merged
        return held

    def trail(self, t: float) -> list[list[float]]:
        """The believed poses (x, y, metres) up to ``t``, thinned to ``TRAIL_POINTS``."""
        n = self.streams["arbiter"].upto(t)
        step = max(1, -(-n // TRAIL_POINTS))
        points = [list(p) for p in self.poses[0:n:step]]
        if n and (n - 1) % step:
            points.append(list(self.poses[n - 1]))
        return points

    def logs(self, t: float, limit: int = LOG_LINES) -> list[dict[str, Any]]:
        """The last ``limit`` log lines up to ``t``, the state changes among them as lines
        of level ``state`` (as the dashboard's log shows them live)."""
        lines: list[tuple[float, int, dict[str, Any]]] = []
        for order, kind in enumerate(("state", "log")):
            stream = self.streams[kind]
            n = stream.upto(t)
            for i in range(max(0, n - limit), n):
                msg = stream.message(i)
                if kind == "state":
                    reason = msg.get("reason")
                    text = f"{msg.get('state')}{f' — {reason}' if reason else ''}"
                    msg = {"type": "log", "level": "state", "message": text}
                lines.append((stream.times[i], order, {**msg, "t": stream.times[i]}))
        lines.sort(key=lambda line: (line[0], line[1]))
        return [line[2] for line in lines[-limit:]]

    def step(self, t: float, direction: int) -> float:
        """The robot time of the previous (−1) or next (+1) change of decision from ``t``."""
        d = self.decisions
        if direction > 0:
            i = bisect.bisect_right(d, t + 1e-9)
            return d[i] if i < len(d) else self.span[1]
        i = bisect.bisect_left(d, t - 1e-9)
        return d[i - 1] if i > 0 else self.span[0]

    def snapshot(self, t: float, known_map: int | None = None) -> dict[str, Any]:
        """The run at robot time ``t`` in ``GET /api/state``'s shape, plus what a replay draws.

        ``known_map``: the map version the asker already holds; when the map at ``t``
        is that one, ``replay.map`` is left out (``map_unchanged``): a 64 x 64 map is
        about 400 kB of JSON, and a replay played back asks many times a second.
        """
        arbiter = self.streams["arbiter"].last(t)
        state = self.streams["state"].last(t)
        link = self.streams["link"].last(t)
        competition = self.streams["competition"].last(t)
        mapped = self.map_at(t)
        header = self.header or {}
        path = (mapped or {}).get("path") or []
        targets = ((mapped or {}).get("map") or {}).get("targets") or []
        summary = self.summary if self.summary_t is not None and t >= self.summary_t else None
        a = arbiter or {}
        unchanged = (
            mapped is not None and known_map is not None and mapped.get("version") == known_map
        )
        return {
            "state": state.get("state") if state else "running",
            "run_id": header.get("run_id"),
            "error": summary.get("error") if summary else None,
            "source": header.get("source"),
            "phase": a.get("phase", "idle"),
            "t": t,
            "pose": a.get("pose"),
            "cell": a.get("cell"),
            "active_behaviour": a.get("active"),
            "behaviour_state": a.get("behaviour_state", ""),
            "target": targets[0] if targets else None,
            "path": {"purpose": None, "cells": path[1:]},
            "counters": _counters(summary),
            "link": link.get("status") if link else None,
            "robot": self.robot,
            "competition": (
                {k: v for k, v in competition.items() if k != "type"} if competition else None
            ),
            "recording": header.get("recording_id") or _stem(self.path),
            "replay": {
                "span": list(self.span),
                "cell_m": header.get("cell_m"),
                "arbiter": arbiter,
                "sensors": self.streams["sensors"].last(t),
                "motors": self.streams["motors"].last(t),
                "map": None if unchanged else mapped,
                "map_unchanged": unchanged,
                "trail": self.trail(t),
                "log": self.logs(t),
                "summary": summary,
            },
        }

    def traces(self, t0: float, t1: float) -> dict[str, list[dict[str, Any]]]:
        """The sensors and motors messages between two robot times (the plots' window)."""
        return {
            "sensors": self.streams["sensors"].window(t0, t1),
            "motors": self.streams["motors"].window(t0, t1),
        }

    def timeline(self) -> dict[str, Any]:
        """What the slider needs once: the span, the decision times, the run's end."""
        header = self.header or {}
        return {
            "recording": header.get("recording_id") or _stem(self.path),
            "run_id": header.get("run_id"),
            "span": list(self.span),
            "decisions": self.decisions,
            "robot": self.robot,
            "summary": self.summary,
            "source": header.get("source"),
            "cell_m": header.get("cell_m"),
            "truth": header.get("truth"),
        }


def _counters(summary: dict[str, Any] | None) -> dict[str, Any]:
    if summary is None:
        return {}
    keys = ("explore_cells", "prove_cells", "return_cells", "collisions", "cycles")
    return {k: summary.get(k) for k in keys}


def _stem(path: Path) -> str:
    from pathfinder.recording.reader import recording_stem

    return recording_stem(path)


class IndexCache:
    """The few recordings being replayed, indexed once and refreshed as they grow."""

    def __init__(self, size: int = 4) -> None:
        self.size = size
        self._indexes: dict[Path, RunIndex] = {}

    def get(self, path: Path) -> RunIndex:
        index = self._indexes.pop(path, None)
        if index is None:
            index = RunIndex(path)
        else:
            try:
                index.refresh()
            except RecordingError:
                index = RunIndex(path)  # replaced by another file of the same name
        self._indexes[path] = index  # most recently used last
        while len(self._indexes) > self.size:
            del self._indexes[next(iter(self._indexes))]
        return index
