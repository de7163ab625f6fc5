"""Progress of a long command (``bench``, ``tune``): elapsed time, ETA and a status on stderr.

On a terminal it is a rich progress bar redrawn in place.  Into a file or a
pipe (a CI log, ``2> bench.log``) it is plain lines, at most one every
``interval_s`` and one at the end: a log must not fill with ``\\r`` frames.
The clock is injected so that tests see the lines without waiting.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import TextIO

_LINE_INTERVAL_S = 10.0  # plain mode: one line this often at most (a CI log stays short)


def _clock_text(seconds: float) -> str:
    seconds = max(0, round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}"


class Progress:
    """``with Progress(total, "runs") as p: ... p.advance(status="best 41.2 s")``."""

    def __init__(
        self,
        total: int,
        what: str,
        *,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
        interval_s: float = _LINE_INTERVAL_S,
        terminal: bool | None = None,
    ) -> None:
        self.total = total
        self.what = what
        self.done = 0
        self.status = ""
        self._stream = stream if stream is not None else sys.stderr
        self._clock = clock
        self._interval = interval_s
        self._terminal = self._stream.isatty() if terminal is None else terminal
        self._start = 0.0
        self._last_line = -float("inf")
        self._bar = None
        self._task = None

    def __enter__(self) -> Progress:
        self._start = self._clock()
        if self._terminal:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as Bar

            self._bar = Bar(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("elapsed"),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                TextColumn("{task.fields[status]}"),
                console=Console(file=self._stream, force_terminal=True),
                get_time=self._clock,
                transient=False,
            )
            self._bar.start()
            self._task = self._bar.add_task(self.what, total=self.total, status="")
        return self

    def advance(self, n: int = 1, *, status: str | None = None) -> None:
        self.done += n
        if status is not None:
            self.status = status
        if self._bar is not None:
            self._bar.update(self._task, advance=n, status=self.status)
            return
        now = self._clock()
        if now - self._last_line >= self._interval or self.done >= self.total:
            self._last_line = now
            self._line(now)

    def eta_s(self, now: float) -> float | None:
        elapsed = now - self._start
        if not self.done or self.done >= self.total:
            return None if not self.done else 0.0
        return elapsed / self.done * (self.total - self.done)

    def _line(self, now: float) -> None:
        eta = self.eta_s(now)
        text = (
            f"{self.done}/{self.total} {self.what}, elapsed {_clock_text(now - self._start)}, "
            f"ETA {'?' if eta is None else _clock_text(eta)}"
        )
        if self.status:
            text += f", {self.status}"
        self._stream.write(text + "\n")
        self._stream.flush()

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._bar is not None:
            self._bar.stop()
