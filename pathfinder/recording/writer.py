"""Writes every run to its own JSON Lines file (gzip'd by default) while it happens.

The recorder is one more hub subscriber with a large buffer, so it can never
slow the control loop; if it ever falls that far behind, the hub's ``skipped``
message lands in the file and says how much is missing.  Each record is
flushed to the OS at once (a killed process loses nothing written); ``fsync``
runs in a worker thread at most once per interval, so a slow disk stalls the
recorder, not the event loop.

A file opens at the first message of a run that is not the ``idle`` state
(resetting without starting records nothing), and closes when the controller
moves to another run id or the server stops.  Files are created exclusively
(never appended to, never through a symlink): a second server started in the
same second on the same directory gets ``<stamp>-2-run<n>``.

A write that fails (read-only or full disk, the directory removed) is loud:
the same goes for a file that vanishes under the writer (``rm -r runs`` mid-run:
writes into an unlinked file all succeed), which the periodic sync finds by
comparing the path's inode with the open file's (``fstat``);
``error`` says why (``/api/state`` and the hello show it), an error ``log``
message goes to the stream and the Python log, the rest of that run is read and
dropped (the queue never grows), and the next run tries to record again.

Size: the per-cycle streams are thinned and rounded on the way in
(``decimation.py``; the header says how), and the file is one gzip stream
that is sync-flushed after every record.  A sync flush ends the deflate data
on a byte boundary, so whatever the OS holds is decodable up to the last
record however the process dies; the trailer is written only on a clean close.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import logging
import os
import time
import zlib
from collections import Counter, deque
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from pathfinder.recording.config import RecordingConfig
from pathfinder.recording.decimation import CycleDecimator
from pathfinder.recording.reader import (
    FORMAT_VERSION,
    GZIP_SUFFIX,
    SUFFIX,
    SUFFIXES,
    recording_id,
)
from pathfinder.telemetry.encoding import encode
from pathfinder.telemetry.hub import Message, TelemetryHub

log = logging.getLogger(__name__)
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0)
_MAX_STAMP_SUFFIX = 100


def runs_dir_problem(runs_dir: Path) -> str | None:
    """Why runs cannot be recorded in ``runs_dir``, or None; asked once at server start."""
    try:
        runs_dir.mkdir(parents=True, exist_ok=True)
        probe = runs_dir / f".pathfinder-probe-{os.getpid()}"
        fd = os.open(probe, _CREATE, 0o644)
        try:
            os.write(fd, b"\n")
        finally:
            os.close(fd)
            probe.unlink(missing_ok=True)
    except OSError as exc:
        return f"cannot record runs in {runs_dir}: {exc.strerror or exc}"
    return None


class _GzipLines:
    """A gzip stream written a record at a time, each one decodable the moment it is written."""

    def __init__(self, fh: IO[bytes], level: int) -> None:
        self._fh = fh
        self._deflate = zlib.compressobj(level, zlib.DEFLATED, zlib.MAX_WBITS | 16)

    def write(self, data: bytes) -> int:
        out = self._deflate.compress(data) + self._deflate.flush(zlib.Z_SYNC_FLUSH)
        self._fh.write(out)
        return len(out)

    def finish(self) -> None:
        self._fh.write(self._deflate.flush(zlib.Z_FINISH))


class _PlainLines:
    def __init__(self, fh: IO[bytes]) -> None:
        self._fh = fh

    def write(self, data: bytes) -> int:
        self._fh.write(data)
        return len(data)

    def finish(self) -> None:
        pass


_NO_RUN_YET = frozenset({"idle", "estopped"})
"""States a run id can be in before anything ran: a reset announcing the next run, or an
e-stop pressed while nothing moved.  Neither opens a recording of its own (the run list
would show an "emergency stop" run that never started); the run's first real message does."""


class Recorder:
    def __init__(
        self,
        hub: TelemetryHub,
        runs_dir: Path,
        *,
        stamp: str,
        config: RecordingConfig | None = None,
        header: Callable[[], dict[str, Any]] | None = None,
        wall_ns: Callable[[], int] = time.time_ns,
    ) -> None:
        self.runs_dir = runs_dir
        self.config = config or RecordingConfig()
        self._stamp = stamp
        self.header = header or dict
        self._wall_ns = wall_ns
        self._hub = hub
        self._sub = hub.subscribe(self.config.buffer)
        self._pending: deque[Message] = deque(maxlen=self.config.pending_unassigned)
        self._file: IO[bytes] | None = None
        self._path: Path | None = None
        self._identity: tuple[int, int] | None = None  # (st_dev, st_ino) of the open file
        self._lines: _GzipLines | _PlainLines | None = None
        self._decimator = self._new_decimator()
        self._run_id: int | None = None
        self._done: set[int] = set()
        self._dirty = False
        self._last_sync = time.monotonic()
        self._sync_task: asyncio.Task[None] | None = None
        self._task: asyncio.Task[None] | None = None
        self._waiting = False
        self._waiters: list[asyncio.Future[None]] = []
        self.current_id: str | None = None
        self.records = 0
        self.bytes_by_type: Counter[str] = Counter()  # file bytes per message type, all runs
        self.left_out = 0  # per-cycle messages thinned out of the files, all runs
        self.error: str | None = None  # why the last recording stopped; cleared by the next

    @property
    def active_id(self) -> str | None:
        """The recording being written now, if any."""
        return self.current_id if self._file is not None else None

    def start(self) -> None:
        problem = runs_dir_problem(self.runs_dir)
        if problem is not None:  # runs go on, and every view says they are not recorded
            self.error = f"recording is off: {problem}"
            log.error("recorder: %s", self.error)
        self._task = asyncio.create_task(self._run(), name="recorder")

    async def aclose(self) -> None:
        """Write what is queued, then close; the last run's file stays readable."""
        self._sub.close()
        if self._task is not None:
            await self._task
        try:
            await self._close_file()
        except OSError as exc:
            log.error("recorder: closing %s failed: %s", self.current_id, exc)

    async def flushed(self) -> None:
        """Wait until every message published so far has been written."""
        if self._waiting and not self._sub.pending():
            return
        waiter = asyncio.get_running_loop().create_future()
        self._waiters.append(waiter)
        await waiter

    def _wake_waiters(self) -> None:
        for waiter in self._waiters:
            if not waiter.done():
                waiter.set_result(None)
        self._waiters.clear()

    async def _run(self) -> None:
        try:
            while True:
                if not self._sub.pending():
                    self._waiting = True
                    self._wake_waiters()
                try:
                    message = await asyncio.wait_for(self._sub.get(), self.config.fsync_interval_s)
                except TimeoutError:
                    await self._sync_checked(force=True)
                    continue
                except StopAsyncIteration:
                    return
                finally:
                    self._waiting = False
                await self._handle(message)
                await self._sync_checked()
        finally:
            self._wake_waiters()

    async def _handle(self, message: Message) -> None:
        try:
            await self._handle_unsafe(message)
        except OSError as exc:
            await self._fail(exc)

    async def _handle_unsafe(self, message: Message) -> None:
        run_id = message.get("run_id")
        if isinstance(run_id, int) and run_id != self._run_id:
            if run_id in self._done:
                return  # a straggler from a run whose file is closed (or failed)
            await self._close_file()
            if message.get("type") == "state" and message.get("state") in _NO_RUN_YET:
                return
            self._done.add(run_id)  # from now on this run's file opens at most once
            self._open(run_id)
            while self._pending:
                self._write(self._pending.popleft())
        if self._file is None:
            self._pending.append(message)
            return
        self._write(message)

    async def _fail(self, exc: OSError) -> None:
        """Stop this run's recording loudly; its remaining messages are read and dropped."""
        run_id = self._run_id
        what = self.current_id or "the recording"
        self.error = f"{what}: write failed: {exc.strerror or exc}; this run is not recorded"
        log.error("recorder: %s", self.error)
        if self._file is not None:
            with contextlib.suppress(OSError):
                self._file.close()
        self._file, self._lines, self._run_id, self._dirty = None, None, None, False
        self._path = self._identity = None
        self.current_id = None
        self._sync_task = None
        self._pending.clear()
        self._hub.publish(
            {
                "type": "log",
                "run_id": run_id,
                "t": 0.0,
                "level": "error",
                "message": f"recording stopped: {self.error}",
                "logger": "recorder",
            }
        )

    def _new_decimator(self) -> CycleDecimator:
        return CycleDecimator(self.config.cycle_streams_hz, self.config.float_digits)

    def _open(self, run_id: int) -> None:
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        suffix = GZIP_SUFFIX if self.config.compress else SUFFIX
        for attempt in range(_MAX_STAMP_SUFFIX):
            stamp = self._stamp if attempt == 0 else f"{self._stamp}-{attempt + 1}"
            ident = recording_id(stamp, run_id)
            if any(os.path.lexists(self.runs_dir / f"{ident}{s}") for s in SUFFIXES):
                continue  # the id is taken, in either layout
            try:
                fd = os.open(self.runs_dir / f"{ident}{suffix}", _CREATE, 0o644)
            except FileExistsError:
                continue  # another server of the same second: take the next stamp
            self._stamp = stamp  # later runs of this server keep it
            break
        else:
            raise FileExistsError(17, f"recordings {self._stamp}-N-run{run_id} all exist")
        self._file = os.fdopen(fd, "ab")
        st = os.fstat(fd)
        self._path, self._identity = self.runs_dir / f"{ident}{suffix}", (st.st_dev, st.st_ino)
        config = self.config
        if config.compress:
            self._lines = _GzipLines(self._file, config.compress_level)
        else:
            self._lines = _PlainLines(self._file)
        self._decimator = self._new_decimator()
        self._run_id, self.current_id = run_id, ident
        self.error = None
        header = {
            "type": "recording",
            "format": FORMAT_VERSION,
            "recording_id": ident,
            "run_id": run_id,
            "compression": "gzip" if config.compress else None,
            "cycle_streams_hz": config.cycle_streams_hz,
            "float_digits": config.float_digits,
            **self.header(),
        }
        self._write_record(header)

    def _write(self, message: Message) -> None:
        """``message`` as this run's file takes it: per-cycle streams thinned and rounded."""
        before = self._decimator.left_out
        for admitted in self._decimator.admit(message):
            self._write_record(admitted)
        self.left_out += self._decimator.left_out - before

    def _write_record(self, message: Message) -> None:
        assert self._file is not None and self._lines is not None
        line = encode({"wall_ns": self._wall_ns(), "msg": message}) + "\n"
        written = self._lines.write(line.encode())
        self._file.flush()
        self._dirty = True
        self.records += 1
        self.bytes_by_type[str(message.get("type"))] += written

    async def _sync_checked(self, force: bool = False) -> None:
        try:
            self._maybe_sync(force)
        except OSError as exc:
            await self._fail(exc)

    def _maybe_sync(self, force: bool = False) -> None:
        if not self._dirty or self._file is None:
            return
        if self._sync_task is not None and not self._sync_task.done():
            return
        task = self._sync_task
        if task is not None and not task.cancelled() and task.exception() is not None:
            raise task.exception()  # type: ignore[misc]  # a full disk often shows only here
        now = time.monotonic()
        if force or now - self._last_sync >= self.config.fsync_interval_s:
            self._check_still_there()
            self._last_sync, self._dirty = now, False
            fd = self._file.fileno()
            self._sync_task = asyncio.create_task(asyncio.to_thread(os.fsync, fd))

    def _check_still_there(self) -> None:
        """Raise like a failed write if the open file is no longer the one at its path."""
        if self._path is None or self._identity is None:
            return
        try:
            st = os.stat(self._path, follow_symlinks=False)
            present = (st.st_dev, st.st_ino) == self._identity
        except FileNotFoundError:
            present = False
        if not present:
            raise OSError(
                errno.ENOENT, "the file was deleted or its runs directory removed", str(self._path)
            )

    async def _close_file(self) -> None:
        if self._sync_task is not None:
            with contextlib.suppress(OSError):
                await self._sync_task
            self._sync_task = None
        if self._file is not None:
            before = self._decimator.left_out
            self._decimator.finish()
            self.left_out += self._decimator.left_out - before
            if self._lines is not None:
                self._lines.finish()  # the gzip trailer: the file is complete
            self._file.flush()
            with contextlib.suppress(OSError):
                await asyncio.to_thread(os.fsync, self._file.fileno())
            self._file.close()
        if self._run_id is not None:
            self._done.add(self._run_id)
        self._file, self._lines, self._run_id, self._dirty = None, None, None, False
        self._path = self._identity = None
