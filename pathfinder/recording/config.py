"""The recorder's buffer and durability settings (part of the dashboard's ``WebConfig``)."""

from __future__ import annotations

from pydantic import Field

from pathfinder.config import ConfigModel


class RecordingConfig(ConfigModel):
    """The JSON Lines recorder that writes every run to disk as it happens."""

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
