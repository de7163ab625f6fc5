"""The run recording file: JSON Lines, one telemetry message per line, usually gzip'd.

Each line is ``{"wall_ns": <unix time in ns>, "msg": <the hub message>}``; the
first line's message is a ``recording`` header (format version, run id, robot
source, in simulation the true maze, and how the file was thinned).  The
envelope keeps the hub message's shape, so a record reads like what the
dashboard saw.

Two layouts, told apart by their first bytes, not their names: ``<id>.jsonl``
(format 1, and format 2 with ``recording.compress`` off) and ``<id>.jsonl.gz``,
one gzip stream flushed after every record.  A process killed mid-write
leaves at most a truncated *last* line (in a gzip file, a stream cut short):
reading skips it with a warning.  A damaged line anywhere else, or damaged
compressed data, is an error naming the line, because silently dropping the
middle of a run would hide a real fault.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import re
import stat
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

log = logging.getLogger(__name__)

FORMAT_VERSION = 2
"""2: the per-cycle streams may be thinned and rounded (the header says how); 1: every message."""
SUFFIX = ".jsonl"
GZIP_SUFFIX = ".jsonl.gz"
SUFFIXES = (GZIP_SUFFIX, SUFFIX)
RECORDING_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")
WALL_NS_MAX = 2**64 - 1
"""Record times are unsigned 64-bit nanoseconds (MCAP's log time)."""
MAX_LINE_BYTES = 16 * 1024 * 1024
"""A longer line is no record the recorder wrote (a 64 x 64 full map is about 400 kB)."""
_GZIP_MAGIC = b"\x1f\x8b"
_CHUNK = 256 * 1024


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
    recording = Recording(path)
    recording.records.extend(iter_records(path, recording.warnings))
    for warning in recording.warnings:
        log.warning(warning)
    return recording


def open_recording(path: Path) -> IO[bytes]:
    """``path`` opened for reading; a symlink or anything but a regular file is refused.

    The runs directory is served to the network, so a link placed there (to
    /etc/passwd, say) must never be followed.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    fh = os.fdopen(fd, "rb")
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        fh.close()
        raise RecordingError(f"{path}: cannot read: not a regular file")
    return fh


def iter_records(
    path: Path, warnings: list[str] | None = None, max_line_bytes: int = MAX_LINE_BYTES
) -> Iterator[Record]:
    """The records of ``path`` in order, a line at a time (constant memory, either layout).

    A truncated last line (a killed server, a file still being written) is
    skipped with a warning appended to ``warnings``; anything else damaged
    raises ``RecordingError`` naming the line.
    """
    with open_recording(path) as fh:
        number = 0
        for raw, complete in _lines(fh, path, max_line_bytes):
            number += 1
            if not raw.strip():
                continue
            try:
                yield _parse(raw)
            except ValueError as exc:
                if not complete:
                    if warnings is not None:
                        warnings.append(
                            f"{path}, line {number}: truncated last record skipped ({exc})"
                        )
                    return
                raise RecordingError(f"{path}, line {number}: {exc}") from None


def iter_complete_lines(path: Path, max_line_bytes: int = MAX_LINE_BYTES) -> Iterator[bytes]:
    """The file's JSON Lines, decompressed, up to its last complete line (it may be mid-write)."""
    with open_recording(path) as fh:
        for raw, complete in _lines(fh, path, max_line_bytes):
            if complete:
                yield raw


def is_compressed(fh: IO[bytes]) -> bool:
    """Whether the open recording is gzip'd (the reading position is kept)."""
    where = fh.tell()
    head = fh.read(len(_GZIP_MAGIC))
    fh.seek(where)
    return head == _GZIP_MAGIC


def _lines(fh: IO[bytes], path: Path, max_line_bytes: int) -> Iterator[tuple[bytes, bool]]:
    """``(line, ends with a newline)`` pairs; only the last can lack its newline."""
    if is_compressed(fh):
        yield from _split(_inflate(fh, path), path, max_line_bytes)
        return
    number = 0
    while raw := fh.readline(max_line_bytes + 1):
        number += 1
        if len(raw) > max_line_bytes:
            raise RecordingError(f"{path}, line {number}: longer than {max_line_bytes} bytes")
        yield raw, raw.endswith(b"\n")


def _inflate(fh: IO[bytes], path: Path) -> Iterator[tuple[bytes, int]]:
    """Decompressed blocks of the gzip stream, with how many newlines came before each.

    Output is bounded per step (a small file cannot expand into memory at once).
    A stream that simply stops (no trailer yet) ends quietly: that is a file
    being written or a killed writer, and the line splitter deals with the cut.
    """
    inflater = zlib.decompressobj(zlib.MAX_WBITS | 16)
    newlines = 0

    def damaged(what: str) -> RecordingError:
        return RecordingError(f"{path}, line {newlines + 1}: {what}")

    while not inflater.eof:
        data = inflater.unconsumed_tail or fh.read(_CHUNK)
        try:
            out = inflater.decompress(data, _CHUNK) if data else inflater.flush()
        except zlib.error as exc:
            raise damaged(f"compressed data damaged ({exc})") from None
        if out:
            yield out, newlines
            newlines += out.count(b"\n")
        if not data:
            return  # the file ends before the stream does: cut short, or still being written
    rest = inflater.unused_data
    while rest or (rest := fh.read(_CHUNK)):
        if rest.strip(b"\0"):  # zeros: blocks a power cut allocated but never wrote
            raise damaged("data after the end of the compressed stream")
        rest = b""


def _split(
    blocks: Iterator[tuple[bytes, int]], path: Path, max_line_bytes: int
) -> Iterator[tuple[bytes, bool]]:
    partial = bytearray()
    for block, newlines in blocks:
        start = 0
        while (cut := block.find(b"\n", start)) >= 0:
            partial += block[start : cut + 1]
            start = cut + 1
            yield bytes(partial), True
            partial.clear()
        partial += block[start:]
        if len(partial) > max_line_bytes:
            line = newlines + block.count(b"\n") + 1
            raise RecordingError(f"{path}, line {line}: longer than {max_line_bytes} bytes")
    if partial:
        yield bytes(partial), False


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


def recording_name(name: str) -> str | None:
    """The recording id of a file name in the runs directory, or None if it is no recording."""
    for suffix in SUFFIXES:
        if name.endswith(suffix):
            ident = name[: -len(suffix)]
            return ident if RECORDING_ID.match(ident) else None
    return None


def recording_stem(path: Path) -> str:
    """``path``'s name without ``.jsonl`` or ``.jsonl.gz`` (without its last suffix otherwise)."""
    for suffix in SUFFIXES:
        if path.name.endswith(suffix) and len(path.name) > len(suffix):
            return path.name[: -len(suffix)]
    return path.stem


def list_runs(runs_dir: Path) -> list[RunInfo]:
    """Recordings in ``runs_dir``, newest first."""
    if not runs_dir.is_dir():
        return []
    infos = []
    for path in runs_dir.iterdir():
        ident = recording_name(path.name)
        if ident is None or not _is_regular(path):
            continue  # a symlink, a directory named *.jsonl: never listed, never served
        try:
            infos.append(_info(ident, path))
        except OSError:
            continue  # removed or replaced while listing
    return sorted(infos, key=lambda i: (i.modified_ns, i.id), reverse=True)


def _is_regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(path.lstat().st_mode)
    except OSError:
        return False


def _info(ident: str, path: Path) -> RunInfo:
    info = path.lstat()
    run_id = started = None
    try:
        with contextlib.closing(iter_records(path)) as records:
            first = next(records, None)
    except RecordingError:
        first = None
    if first is not None and first.msg.get("type") == "recording":
        number = first.msg.get("run_id")
        run_id = number if type(number) is int and 0 <= number < 2**63 else None
        started = first.wall_ns
    return RunInfo(ident, path, info.st_size, info.st_mtime_ns, run_id, started)


def find_run(runs_dir: Path, ident: str) -> Path:
    """A recording by id, or by bare run number (the newest such run)."""
    if not RECORDING_ID.match(ident):
        raise RecordingError(f"{ident!r} is not a recording id")
    for suffix in SUFFIXES:
        path = runs_dir / f"{ident}{suffix}"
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
