"""What ``GET /api/runs`` says of each recording, read from the recording itself.

The run list shows maze, seed, noise, robot profile, source, outcome, robot
time, cells, collisions and start time for every file.  Parsing every line
of every recording for that would be slow, so a file is scanned as bytes and
only the few lines that matter are parsed: the header (source, start time),
the ``robot`` message (profile), the last ``summary`` (the figures), the last
``state`` and the first and last ``arbiter`` (outcome and robot time of a
recording made before runs ended with a summary).  Whatever a file does not
say is ``None``.  A file is scanned again only when its size or modification
time moved, and then from where the last scan stopped (the active run's
recording grows while it is listed), so a list of finished runs is read once.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Any

from pathfinder.recording.index import TailReader
from pathfinder.recording.reader import RecordingError
from pathfinder.results import Outcome, SourceKind

_KINDS = ("arbiter", "summary", "state", "robot", "recording")
_NEEDLES = {
    needle: kind
    for kind in _KINDS
    for needle in (f'"type":"{kind}"'.encode(), f'"type": "{kind}"'.encode())
}
"""The bytes that mark a line of each kind we read: compact JSON, as the recorder writes
it, and with a space after the colon, as ``json.dumps`` writes it by default."""
_SOURCE_NAMES = {
    SourceKind.SIM: "simulator",
    SourceKind.SERIAL: "serial",
    SourceKind.CIBERRATO: "CiberRato",
}
_OUTCOME_OF_STATE = {
    "failed": Outcome.ERROR.value,
    "stopped": Outcome.STOPPED.value,
    "estopped": Outcome.ESTOPPED.value,
}
FACT_KEYS = (
    "maze",
    "seed",
    "noise",
    "profile",
    "source",
    "outcome",
    "robot_time_s",
    "explore_cells",
    "return_cells",
    "shortest_return_cells",
    "collisions",
    "proof",
    "phase_times",
    "started_ns",
)


def _msg(line: bytes) -> dict[str, Any] | None:
    try:
        record = json.loads(line)
    except ValueError:
        return None
    msg = record.get("msg") if isinstance(record, dict) else None
    return msg if isinstance(msg, dict) else None


class FactsScan:
    """One recording's facts, scanned a step at a time: a growing file (the active run's)
    is read on from where the last scan stopped, not from its start again."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.reader = TailReader(path)
        self.header: dict[str, Any] | None = None
        self.robot: dict[str, Any] | None = None
        self.summary: dict[str, Any] | None = None
        self.state: dict[str, Any] | None = None
        self.started: int | None = None
        self.first_arbiter: bytes | None = None
        self.last_arbiter: bytes | None = None

    def scan(self) -> None:
        """Read what was appended since the last scan (best effort: damage ends it)."""
        with contextlib.suppress(RecordingError):
            for line in self.reader.new_lines():
                for needle, kind in _NEEDLES.items():
                    if needle in line:
                        self._take(kind, line)
                        break

    def _take(self, kind: str, line: bytes) -> None:
        if kind == "arbiter":  # parsed only if it is the first or the last
            if self.first_arbiter is None:
                self.first_arbiter = line
            self.last_arbiter = line
            return
        msg = _msg(line)
        if msg is None or msg.get("type") != kind:
            return
        if kind == "summary":
            self.summary = msg
        elif kind == "state":
            self.state = msg
        elif kind == "robot":
            self.robot = msg
        elif self.header is None:
            self.header = msg
            with_wall = json.loads(line)
            started = with_wall.get("wall_ns") if isinstance(with_wall, dict) else None
            self.started = started if isinstance(started, int) else None

    def facts(self) -> dict[str, Any]:
        """Every key of ``FACT_KEYS``, the ones the file does not say None."""
        source = (self.header or {}).get("source") or {}
        facts: dict[str, Any] = dict.fromkeys(FACT_KEYS)
        facts.update(
            maze=source.get("maze"),
            seed=source.get("seed"),
            noise=source.get("noise"),
            source=_SOURCE_NAMES.get(str(source.get("kind")), source.get("kind")),
            profile=(self.robot or {}).get("name"),
            started_ns=self.started,
        )
        summary = self.summary
        if summary is not None:
            facts.update(
                outcome=summary.get("outcome"),
                robot_time_s=summary.get("sim_time_s"),
                explore_cells=summary.get("explore_cells"),
                return_cells=summary.get("return_cells"),
                shortest_return_cells=summary.get("shortest_return_cells"),
                collisions=summary.get("collisions"),
                proof=summary.get("proof"),
                phase_times=summary.get("phase_times"),
            )
            return facts
        # Recorded before runs ended with a summary (or still running): what the file shows.
        if self.state is not None:
            kind = self.state.get("state")
            reason = self.state.get("reason")
            facts["outcome"] = reason if kind == "finished" else _OUTCOME_OF_STATE.get(kind)
        first = _msg(self.first_arbiter) if self.first_arbiter else None
        last = _msg(self.last_arbiter) if self.last_arbiter else None
        t0, t1 = (first or {}).get("t"), (last or {}).get("t")
        if isinstance(t0, int | float) and isinstance(t1, int | float):
            facts["robot_time_s"] = round(t1 - t0, 3)
        return facts


def run_facts(path: Path) -> dict[str, Any]:
    """The list's facts of one recording (every key of ``FACT_KEYS``, unknown ones None)."""
    scan = FactsScan(path)
    scan.scan()
    return scan.facts()


class FactsCache:
    """The facts per file, scanned on only when the file's size or modification time moved."""

    def __init__(self) -> None:
        self._scans: dict[Path, tuple[tuple[int, int], FactsScan, dict[str, Any]]] = {}

    def get(self, path: Path) -> dict[str, Any]:
        try:
            info = os.stat(path)
        except OSError:
            return dict.fromkeys(FACT_KEYS)
        key = (info.st_size, info.st_mtime_ns)
        held = self._scans.get(path)
        if held is not None and held[0] == key:
            return held[2]
        scan = held[1] if held is not None and info.st_size >= held[0][0] else FactsScan(path)
        scan.scan()
        facts = scan.facts()
        self._scans[path] = (key, scan, facts)
        return facts

    def forget_missing(self, present: set[Path]) -> None:
        for path in list(self._scans):
            if path not in present:
                del self._scans[path]
