"""Every tunable number of the dashboard server, with the reason for its default.

The stream and the recorder are the two places where a slow consumer meets a
fast control loop, so their buffer sizes and timings live here rather than as
literals in the code that uses them.
"""

from __future__ import annotations

from pydantic import Field

from pathfinder.config import ConfigModel
from pathfinder.recording.config import RecordingConfig
from pathfinder.web.body_limit import BodyLimitConfig


class StreamConfig(ConfigModel):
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


class WebConfig(ConfigModel):
    stream: StreamConfig = StreamConfig()
    recording: RecordingConfig = RecordingConfig()
    body: BodyLimitConfig = BodyLimitConfig()
