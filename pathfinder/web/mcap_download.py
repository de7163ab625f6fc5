"""Recording downloads in constant memory: read a line or a chunk at a time, MCAP spooled.

A recording of a long run is a hundred megabytes; reading it whole, converting
it in memory and sending one body cost about nine times its size and stalled
the event loop that also runs the robot.  Here a worker thread reads the file
line by line into the MCAP writer (which holds one chunk at a time), the result
goes to a temporary file, and the response streams that file; the temporary
file is removed once it has been sent.
"""

from __future__ import annotations

import asyncio
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from starlette.background import BackgroundTask
from starlette.responses import FileResponse, StreamingResponse

from pathfinder.recording.mcap_export import write_mcap
from pathfinder.recording.reader import (
    MAX_LINE_BYTES,
    Record,
    is_compressed,
    iter_complete_lines,
    iter_records,
    recording_stem,
)

__all__ = ["MAX_LINE_BYTES", "jsonl_response", "mcap_response", "stream_records"]


def stream_records(path: Path) -> Iterator[Record]:
    """The records of ``path`` in order, as ``read_recording`` reads them, one line at a time.

    A damaged line raises ``RecordingError`` naming it, except a truncated last
    line (a killed server), which is skipped like ``read_recording`` does.
    """
    return iter_records(path)


def _write_spooled(path: Path, directory: str | None) -> str:
    fd, name = tempfile.mkstemp(prefix="pathfinder-", suffix=".mcap", dir=directory)
    try:
        with os.fdopen(fd, "wb") as out:
            write_mcap(stream_records(path), out)
    except BaseException:
        os.unlink(name)
        raise
    return name


async def mcap_response(path: Path, filename: str, directory: str | None = None) -> FileResponse:
    """The MCAP of ``path`` as a streamed file response; RecordingError before any byte is sent."""
    name = await asyncio.to_thread(_write_spooled, path, directory)
    return FileResponse(
        name,
        media_type="application/octet-stream",
        filename=filename,
        background=BackgroundTask(os.unlink, name),
    )


CHUNK_BYTES = 256 * 1024


def _complete_length(fh: IO[bytes], size: int) -> int:
    """Bytes up to and including the last newline (the file may be mid-write)."""
    end = size
    while end > 0:
        start = max(0, end - CHUNK_BYTES)
        fh.seek(start)
        block = fh.read(end - start)
        cut = block.rfind(b"\n")
        if cut >= 0:
            return start + cut + 1
        end = start
    return 0


def _chunks(fh: IO[bytes], length: int) -> Iterator[bytes]:
    with fh:
        fh.seek(0)
        left = length
        while left > 0:
            block = fh.read(min(CHUNK_BYTES, left))
            if not block:
                return
            left -= len(block)
            yield block


def jsonl_response(path: Path) -> StreamingResponse:
    """The recording as JSON Lines up to its last complete line (a run may still be writing it).

    A gzip'd recording is decompressed as it is sent, so the download is the
    same JSON Lines whichever way the file was written.  The whole file is read
    once first (in constant memory, in the caller's worker thread): a damaged
    stream or an over-long line raises ``RecordingError`` here, before a status
    line is sent, instead of aborting a 200 response half-way.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    fh = os.fdopen(fd, "rb")
    name = f"{recording_stem(path)}.jsonl"
    disposition = {"Content-Disposition": f'attachment; filename="{name}"'}
    try:
        for _line in iter_complete_lines(path):
            pass
        compressed = is_compressed(fh)
        if not compressed:
            length = _complete_length(fh, os.fstat(fd).st_size)
    except BaseException:
        fh.close()
        raise
    if compressed:
        fh.close()
        return StreamingResponse(
            _batched(iter_complete_lines(path)),
            media_type="application/x-ndjson",
            headers=disposition,
        )
    return StreamingResponse(
        _chunks(fh, length),
        media_type="application/x-ndjson",
        headers={**disposition, "Content-Length": str(length)},
    )


def _batched(lines: Iterator[bytes]) -> Iterator[bytes]:
    """Lines joined into blocks of about ``CHUNK_BYTES`` (one send per line would be slow)."""
    block: list[bytes] = []
    size = 0
    for line in lines:
        block.append(line)
        size += len(line)
        if size >= CHUNK_BYTES:
            yield b"".join(block)
            block, size = [], 0
    if block:
        yield b"".join(block)
