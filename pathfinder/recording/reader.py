"""The run recording file: JSON Lines, one telemetry message per line.

Each line is ``{"wall_ns": <unix time in ns>, "msg": <the hub message>}``; the
first line's message is a ``recording`` header (format version, run id, robot
source, and in simulation the true maze).  The envelope keeps the hub message
untouched, so a record is exactly what the dashboard saw.

A process killed mid-write leaves at most a truncated *last* line: reading
skips it with a warning.  A damaged line anywhere else is an error naming the
line, because silently dropping the middle of a run would hide a real fault.
"""

from __future__ import annotations

import json
import logging
import os
import re
import stat
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

FORMAT_VERSION = 1
SUFFIX = ".jsonl"
RECORDING_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")
WALL_NS_MAX = 2**64 - 1
"""Record times are unsigned 64-bit nanoseconds (MCAP's log time)."""


class RecordingError(ValueError):
    """A recording cannot be found or read; the message says which file and line."""


@dataclass(frozen=True)
class Record:
    wall_ns: int
    msg: dict[str, Any]


@dataclass
class Recording:
    path: Path
    records: list[Record] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def header(self) -> dict[str, Any] | None:
        if self.records and self.records[0].msg.get("type") == "recording":
            return self.records[0].msg
        return None


@dataclass(frozen=True)
class RunInfo:
    """One file in the runs directory, as ``GET /api/runs`` lists it."""

    id: str
    path: Path
    size: int
    modified_ns: int
    run_id: int | None
    started_ns: int | None

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "run_id": self.run_id,
            "size": self.size,
            "modified_ns": self.modified_ns,
            "started_ns": self.started_ns,
        }


def recording_id(stamp: str, run_id: int) -> str:
    """``<server start stamp>-run<n>``: run ids restart at 1 with every server."""
    return f"{stamp}-run{run_id}"


def read_recording(path: Path) -> Recording:
    """All records of ``path``; a truncated last line becomes a warning, not an error."""
    try:
        data = read_regular(path)
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    recording = Recording(path)
    lines = data.split(b"\n")
    complete = data.endswith(b"\n")
    last = len(lines) - 1
    for index, raw in enumerate(lines):
        if not raw.strip():
            continue
        number = index + 1
        try:
            record = _parse(raw)
        except ValueError as exc:
            if index == last and not complete:
                message = f"{path}, line {number}: truncated last record skipped ({exc})"
                log.warning(message)
                recording.warnings.append(message)
                continue
            raise RecordingError(f"{path}, line {number}: {exc}") from None
        recording.records.append(record)
    return recording


def read_regular(path: Path) -> bytes:
    """A recording's bytes; a symlink or anything but a regular file is refused.

    The runs directory is served to the network, so a link placed there (to
    /etc/passwd, say) must never be followed.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise IsADirectoryError(21, "not a regular file", str(path))
        return fh.read()


def _parse(raw: bytes) -> Record:
    try:
        obj = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"not JSON: {exc}") from None
    except RecursionError:
        raise ValueError("not a record: nested too deeply") from None
    if not isinstance(obj, dict) or not isinstance(obj.get("msg"), dict):
        raise ValueError('not a record: expected {"wall_ns": int, "msg": {...}}')
    wall = obj.get("wall_ns")
    if not isinstance(wall, int) or isinstance(wall, bool):
        raise ValueError("record has no integer wall_ns")
    if not 0 <= wall <= WALL_NS_MAX:
        raise ValueError(f"wall_ns {wall:.3g} is outside 0…2^64-1 ns")
    return Record(wall, obj["msg"])


def list_runs(runs_dir: Path) -> list[RunInfo]:
    """Recordings in ``runs_dir``, newest first."""
    if not runs_dir.is_dir():
        return []
    infos = []
    for path in runs_dir.glob(f"*{SUFFIX}"):
        if not RECORDING_ID.match(path.stem) or not _is_regular(path):
            continue  # a symlink, a directory named *.jsonl: never listed, never served
        try:
            infos.append(_info(path))
        except OSError:
            continue  # removed or replaced while listing
    return sorted(infos, key=lambda i: (i.modified_ns, i.id), reverse=True)


def _is_regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(path.lstat().st_mode)
    except OSError:
        return False


def _info(path: Path) -> RunInfo:
    info = path.lstat()
    run_id = started = None
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as fh:
        first = fh.readline(1 << 20)
    try:
        record = _parse(first)
    except ValueError:
        pass
    else:
        if record.msg.get("type") == "recording":
            number = record.msg.get("run_id")
            run_id = number if type(number) is int and 0 <= number < 2**63 else None
            started = record.wall_ns
    return RunInfo(path.stem, path, info.st_size, info.st_mtime_ns, run_id, started)


def find_run(runs_dir: Path, ident: str) -> Path:
    """A recording by id (file stem), or by bare run number (the newest such run)."""
    if not RECORDING_ID.match(ident):
        raise RecordingError(f"{ident!r} is not a recording id")
    path = runs_dir / f"{ident}{SUFFIX}"
    if _is_regular(path):
        return path
    if ident.isdigit():
        for info in list_runs(runs_dir):
            if info.run_id == int(ident) or info.id.endswith(f"-run{ident}"):
                return info.path
    raise RecordingError(f"no recording {ident!r} in {runs_dir}")


def iter_messages(recording: Recording) -> Iterator[dict[str, Any]]:
    for record in recording.records:
        yield record.msg
