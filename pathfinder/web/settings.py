"""Every tunable number of the dashboard server, with the reason for its default.

The stream and the recorder are the two places where a slow consumer meets a
fast control loop, so their buffer sizes and timings live here rather than as
literals in the code that uses them.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from pathfinder.web.body_limit import BodyLimitConfig


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class StreamConfig(_Model):
    """The live stream to each browser tab."""

    client_buffer: int = Field(
        512,
        ge=1,
        description="messages queued per client before the oldest are dropped "
        "(about 5 s of telemetry at 1x speed: enough to ride out a GC pause or a tab switch)",
    )
    heartbeat_s: float = Field(
        1.0,
        gt=0,
        description="a heartbeat is sent when nothing else was, so a client can tell "
        "'idle robot' from 'dead connection'",
    )
    batch_s: float = Field(
        0.005,
        ge=0,
        description="after the first message of a burst a client waits this long, then sends "
        "all that is queued: the sending then happens after the control cycle that produced "
        "the burst has written its motor command, off the loop's critical path",
    )
    max_batch: int = Field(
        256, ge=1, description="most messages in one WebSocket frame (a JSON array)"
    )
    encode_cache: int = Field(
        64,
        ge=1,
        description="recently encoded messages kept, so N clients cost one json.dumps each",
    )


class RecordingConfig(_Model):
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


class WebConfig(_Model):
    stream: StreamConfig = StreamConfig()
    recording: RecordingConfig = RecordingConfig()
    body: BodyLimitConfig = BodyLimitConfig()
