"""A recorded run as an MCAP file that Foxglove or Lichtblick opens.

One channel per telemetry message type (topic ``/pathfinder/<type>``), JSON
messages with a JSON Schema each; log lines also go to ``/log`` in Foxglove's
``foxglove.Log`` shape so its Log panel works without configuration.  Log time
is the wall time the recorder wrote the record.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import IO, Any

from mcap.writer import Writer

from pathfinder.recording.mcap_schemas import FOXGLOVE_LOG, GENERIC, LOG_LEVELS, SCHEMAS
from pathfinder.recording.reader import Record, Recording
from pathfinder.telemetry.encoding import encode

TOPIC_PREFIX = "/pathfinder/"
LOG_TOPIC = "/log"
LIBRARY = "pathfinder"


class _Channels:
    def __init__(self, writer: Writer) -> None:
        self._writer = writer
        self._ids: dict[str, int] = {}

    def get(self, topic: str, schema_name: str, schema: dict[str, Any]) -> int:
        channel = self._ids.get(topic)
        if channel is None:
            schema_id = self._writer.register_schema(
                name=schema_name, encoding="jsonschema", data=json.dumps(schema).encode()
            )
            channel = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_id
            )
            self._ids[topic] = channel
        return channel


def write_mcap(recording: Recording | Iterable[Record], out: IO[bytes]) -> int:
    """Write ``recording`` (or records read lazily) to ``out``; returns the MCAP message count."""
    writer = Writer(out)
    writer.start(profile="", library=LIBRARY)
    channels = _Channels(writer)
    sequence = 0
    records = recording.records if isinstance(recording, Recording) else recording
    for record in records:
        for topic, name, schema, payload in _messages(record):
            channel = channels.get(topic, name, schema)
            writer.add_message(
                channel_id=channel,
                log_time=record.wall_ns,
                publish_time=record.wall_ns,
                data=encode(payload).encode(),
                sequence=sequence,
            )
            sequence += 1
    writer.finish()
    return sequence


def _messages(record: Record) -> list[tuple[str, str, dict[str, Any], dict[str, Any]]]:
    msg = record.msg
    kind = str(msg.get("type", "unknown"))
    schema = SCHEMAS.get(kind, GENERIC)
    out = [(TOPIC_PREFIX + kind, f"pathfinder.{kind}", schema, msg)]
    if kind == "log":
        sec, nsec = divmod(record.wall_ns, 1_000_000_000)
        level = LOG_LEVELS.get(str(msg.get("level", "")).lower(), 0)
        entry = {
            "timestamp": {"sec": sec, "nsec": nsec},
            "level": level,
            "message": str(msg.get("message", "")),
            "name": str(msg.get("logger", "pathfinder")),
            "file": "",
            "line": 0,
        }
        out.append((LOG_TOPIC, "foxglove.Log", FOXGLOVE_LOG, entry))
    return out


def export_file(recording: Recording, path: Path) -> int:
    """Write to ``path`` via a temporary file, so a failed export leaves no half file."""
    tmp = path.with_name(path.name + ".part")
    try:
        with tmp.open("wb") as fh:
            count = write_mcap(recording, fh)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return count
