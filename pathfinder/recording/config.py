"""The recorder's buffer, durability and size settings (part of the dashboard's ``WebConfig``)."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from pathfinder.config import ConfigModel

RUNS_DIR = Path("runs")
"""Where recordings go (``serve``) and are looked up (``export``) unless ``--runs-dir`` says."""


class RecordingConfig(ConfigModel):
    """The JSON Lines recorder that writes every run to disk as it happens.

    The size settings exist because the per-cycle streams (``sensors``,
    ``arbiter``, ``motors``: three messages 25 times a robot second) were
    nine tenths of a recording; they touch the file only, never the live stream.
    """

    buffer: int = Field(
        100_000,
        ge=1,
        description="messages the recorder may fall behind before it too drops (and says so)",
    )
    fsync_interval_s: float = Field(
        1.0,
        gt=0,
        description="at most this much of a run is lost if the machine (not just the "
        "process) dies; each record is flushed to the OS at once",
    )
    pending_unassigned: int = Field(
        64,
        ge=0,
        description="messages without a run id (link, log) kept while no run is recording, "
        "so the link handshake before a run's first state change lands in its file",
    )
    compress: bool = Field(
        True,
        description="write <id>.jsonl.gz: one gzip stream flushed record by record, so a "
        "file cut anywhere (a killed server) still reads back up to the cut; false writes "
        "plain <id>.jsonl",
    )
    compress_level: int = Field(
        6, ge=1, le=9, description="zlib level: 1 fastest, 9 smallest (6: gzip's default)"
    )
    cycle_streams_hz: float | None = Field(
        10.0,
        gt=0,
        description="sensors, arbiter and motors are recorded at most this often per robot "
        "second; every arbiter change of decision (behaviour, state, tests, phase, cell, "
        "the budget's events) is kept with its cycle's sensors and motors; null records "
        "every cycle",
    )
    float_digits: int | None = Field(
        6,
        ge=0,
        le=15,
        description="decimals the floats of sensors, arbiter and motors are rounded to in the "
        "file (6: a micrometre, a microradian, far below any sensor's resolution); null "
        "keeps them exact",
    )
