"""The words a run's result is told in: how it ended, and what kind of robot source it drove.

Both are ``StrEnum``s, so a summary, a recording or the stream carries the
same strings it always did ("home", "ciberrato"), while code compares members
(``Outcome.HOME``), never spelt-out strings (``tests/test_layout.py`` checks).
"""

from __future__ import annotations

from enum import StrEnum


class Outcome(StrEnum):
    """How a run ended."""

    HOME = "home"  # back on the start cell after finding the target
    TARGET_NOT_FOUND = "target_not_found"  # home again, the target never seen
    TIMEOUT = "timeout"  # the robot-time limit came first
    STOPPED = "stopped"  # a person stopped it
    ESTOPPED = "estopped"  # the emergency stop
    ERROR = "error"  # the run failed (the summary says why)


class SourceKind(StrEnum):
    """Where a run's robot comes from (``runtime/source.py``)."""

    SIM = "sim"  # our physics simulator
    SERIAL = "serial"  # the real robot over a serial port
    CIBERRATO = "ciberrato"  # a robot in a CiberRato simulator (UDP)
    MOCK = "mock"  # a scripted connection (``pathfinder/testing/mock.py``)
