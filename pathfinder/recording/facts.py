"""What ``GET /api/runs`` says of each recording, read from the recording itself.

The run list shows maze, seed, noise, robot profile, source, outcome, robot
time, cells, collisions and start time for every file.  Parsing every line
of every recording for that would be slow, so a file is scanned as bytes and
only the few lines that matter are parsed: the header (source, start time),
the ``robot`` message (profile), the last ``summary`` (the figures), the last
``state`` and the first and last ``arbiter`` (outcome and robot time of a
recording made before runs ended with a summary).  Whatever a file does not
say is ``None``.  Answers are cached per file size and modification time, so
a list of finished runs is scanned once.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from pathfinder.recording.index import iter_lines_matching

_KINDS = ("arbiter", "summary", "state", "robot", "recording")
_NEEDLES = {
    needle: kind
    for kind in _KINDS
    for needle in (f'"type":"{kind}"'.encode(), f'"type": "{kind}"'.encode())
}
"""The bytes that mark a line of each kind we read: compact JSON, as the recorder writes
it, and with a space after the colon, as ``json.dumps`` writes it by default."""
_SOURCE_NAMES = {"sim": "simulator", "serial": "serial", "ciberrato": "CiberRato"}
_OUTCOME_OF_STATE = {"failed": "error", "stopped": "stopped", "estopped": "estopped"}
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


def run_facts(path: Path) -> dict[str, Any]:
    """The list's facts of one recording (every key of ``FACT_KEYS``, unknown ones None)."""
    header = robot = summary = state = None
    first_arbiter: bytes | None = None
    last_arbiter: bytes | None = None
    started = None
    for needle, line in iter_lines_matching(path, tuple(_NEEDLES)):
        kind = _NEEDLES[needle]
        if kind == "arbiter":
            if first_arbiter is None:
                first_arbiter = line
            last_arbiter = line
            continue
        msg = _msg(line)
        if msg is None or msg.get("type") != kind:
            continue
        if kind == "summary":
            summary = msg
        elif kind == "state":
            state = msg
        elif kind == "robot":
            robot = msg
        elif header is None:
            header = msg
            with_wall = json.loads(line)
            started = with_wall.get("wall_ns") if isinstance(with_wall, dict) else None
    source = (header or {}).get("source") or {}
    facts: dict[str, Any] = dict.fromkeys(FACT_KEYS)
    facts.update(
        maze=source.get("maze"),
        seed=source.get("seed"),
        noise=source.get("noise"),
        source=_SOURCE_NAMES.get(str(source.get("kind")), source.get("kind")),
        profile=(robot or {}).get("name"),
        started_ns=started if isinstance(started, int) else None,
    )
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
    if state is not None:
        kind = state.get("state")
        outcome = state.get("reason") if kind == "finished" else _OUTCOME_OF_STATE.get(kind)
        facts["outcome"] = outcome
    first = _msg(first_arbiter) if first_arbiter else None
    last = _msg(last_arbiter) if last_arbiter else None
    if (
        first
        and last
        and isinstance(first.get("t"), int | float)
        and isinstance(last.get("t"), int | float)
    ):
        facts["robot_time_s"] = round(last["t"] - first["t"], 3)
    return facts


class FactsCache:
    """``run_facts`` per file, kept while the file's size and modification time stay."""

    def __init__(self) -> None:
        self._facts: dict[Path, tuple[tuple[int, int], dict[str, Any]]] = {}

    def get(self, path: Path) -> dict[str, Any]:
        try:
            info = os.stat(path)
        except OSError:
            return dict.fromkeys(FACT_KEYS)
        key = (info.st_size, info.st_mtime_ns)
        held = self._facts.get(path)
        if held is not None and held[0] == key:
            return held[1]
        facts = run_facts(path)
        self._facts[path] = (key, facts)
        return facts

    def forget_missing(self, present: set[Path]) -> None:
        for path in list(self._facts):
            if path not in present:
                del self._facts[path]
