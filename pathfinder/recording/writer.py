"""Writes every run to its own JSON Lines file while it happens.

The recorder is one more hub subscriber with a large buffer, so it can never
slow the control loop; if it ever falls that far behind, the hub's ``skipped``
message lands in the file and says how much is missing.  Each record is
flushed to the OS at once (a killed process loses nothing written); ``fsync``
runs in a worker thread at most once per interval, so a slow disk stalls the
recorder, not the event loop.

A file opens at the first message of a run that is not the ``idle`` state
(resetting without starting records nothing), and closes when the controller
moves to another run id or the server stops.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from pathfinder.recording.config import RecordingConfig
from pathfinder.recording.reader import FORMAT_VERSION, SUFFIX, recording_id
from pathfinder.telemetry.encoding import encode
from pathfinder.telemetry.hub import Message, TelemetryHub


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
        self._sub = hub.subscribe(self.config.buffer)
        self._pending: deque[Message] = deque(maxlen=self.config.pending_unassigned)
        self._file: IO[bytes] | None = None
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

    @property
    def active_id(self) -> str | None:
        """The recording being written now, if any."""
        return self.current_id if self._file is not None else None

    def start(self) -> None:
        self._task = asyncio.create_task(self._run(), name="recorder")

    async def aclose(self) -> None:
        """Write what is queued, then close; the last run's file stays readable."""
        self._sub.close()
        if self._task is not None:
            await self._task
        await self._close_file()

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
                    self._maybe_sync(force=True)
                    continue
                except StopAsyncIteration:
                    return
                finally:
                    self._waiting = False
                await self._handle(message)
                self._maybe_sync()
        finally:
            self._wake_waiters()

    async def _handle(self, message: Message) -> None:
        run_id = message.get("run_id")
        if isinstance(run_id, int) and run_id != self._run_id:
            if run_id in self._done:
                return  # a straggler from a run whose file is already closed
            await self._close_file()
            if message.get("type") == "state" and message.get("state") == "idle":
                return
            self._open(run_id)
            while self._pending:
                self._write(self._pending.popleft())
        if self._file is None:
            self._pending.append(message)
            return
        self._write(message)

    def _open(self, run_id: int) -> None:
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        ident = recording_id(self._stamp, run_id)
        self._file = (self.runs_dir / f"{ident}{SUFFIX}").open("ab")
        self._run_id, self.current_id = run_id, ident
        header = {
            "type": "recording",
            "format": FORMAT_VERSION,
            "recording_id": ident,
            "run_id": run_id,
            **self.header(),
        }
        self._write(header)

    def _write(self, message: Message) -> None:
        assert self._file is not None
        line = encode({"wall_ns": self._wall_ns(), "msg": message}) + "\n"
        self._file.write(line.encode())
        self._file.flush()
        self._dirty = True
        self.records += 1

    def _maybe_sync(self, force: bool = False) -> None:
        if not self._dirty or self._file is None:
            return
        if self._sync_task is not None and not self._sync_task.done():
            return
        now = time.monotonic()
        if force or now - self._last_sync >= self.config.fsync_interval_s:
            self._last_sync, self._dirty = now, False
            fd = self._file.fileno()
            self._sync_task = asyncio.create_task(asyncio.to_thread(os.fsync, fd))

    async def _close_file(self) -> None:
        if self._sync_task is not None:
            with contextlib.suppress(OSError):
                await self._sync_task
            self._sync_task = None
        if self._file is not None:
            self._file.flush()
            with contextlib.suppress(OSError):
                await asyncio.to_thread(os.fsync, self._file.fileno())
            self._file.close()
        if self._run_id is not None:
            self._done.add(self._run_id)
        self._file, self._run_id, self._dirty = None, None, False
