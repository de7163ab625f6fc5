"""A recorded run as an MCAP file that Foxglove or Lichtblick opens and draws.

One channel per telemetry message type (topic ``/pathfinder/<type>``), JSON
messages with a JSON Schema each; log lines also go to ``/log`` in Foxglove's
``foxglove.Log`` shape so its Log panel works without configuration.

Time is the run's robot time: every message's log and publish time is its
robot time since the run's first control cycle (a message without a ``t`` of
its own takes the time of the one before it), so a 133 s run spans 133 s on
the viewer's timeline whatever the speed it was driven at; the recorder's
wall time stays in each payload as ``wall_ns``.

So the 3D panel has a scene to draw (``foxglove_scene.py``): ``/maze/truth``
(the true maze, in simulation), ``/map/walls`` (the walls known at the time)
and ``/map/path`` (the planned path) as ``foxglove.SceneUpdate`` lines,
``/tf`` (``foxglove.FrameTransform`` map → robot) and ``/robot/pose``
(``foxglove.PoseInFrame``) for the pose, ``/robot/marker`` an arrow that
rides on the robot's frame.  The walls are re-sent whole (the panel keeps
only the latest), at most once per ``scene_every_s`` of robot time.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

from mcap.writer import Writer
from pydantic import Field

from pathfinder.config import ConfigModel
from pathfinder.recording import foxglove_scene as fx
from pathfinder.recording.index import merge_map
from pathfinder.recording.mcap_schemas import FOXGLOVE_LOG, GENERIC, LOG_LEVELS, SCHEMAS
from pathfinder.recording.reader import Record, Recording
from pathfinder.recording.robot_time import robot_timed
from pathfinder.telemetry.encoding import encode

TOPIC_PREFIX = "/pathfinder/"
LOG_TOPIC = "/log"
LIBRARY = "pathfinder"
_WALL_NS = {"type": "integer", "description": "when the recorder wrote it, Unix ns"}


class McapExportConfig(ConfigModel):
    """How an MCAP export draws the scene."""

    scene_every_s: float = Field(
        1.0,
        gt=0,
        description="robot seconds between two re-sent wall and path scenes (each carries "
        "every known wall: a 64 x 64 map's is about 100 kB)",
    )
    wall_width_m: float = Field(0.02, gt=0, description="line width of the walls drawn")


def _with_wall(schema: dict[str, Any]) -> dict[str, Any]:
    props = dict(schema.get("properties") or {})
    props["wall_ns"] = _WALL_NS
    return {**schema, "properties": props}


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


class _Scene:
    """The scene messages a run's records call for, in robot time."""

    def __init__(self, config: McapExportConfig) -> None:
        self.config = config
        self.cell_m = 0.45
        self.map: dict[str, Any] | None = None
        self.walls: list[tuple[int, int, int, int]] | None = None
        self.path: list[list[int]] | None = None
        self.drawn_walls: list[tuple[int, int, int, int]] | None = None
        self.drawn_path: list[list[int]] | None = None
        self.last_drawn = -1e18

    def header(self, msg: dict[str, Any], t: float) -> Iterator[tuple[str, str, dict, dict]]:
        self.cell_m = float(msg.get("cell_m") or self.cell_m)
        truth = msg.get("truth")
        yield (
            "/robot/marker",
            "foxglove.SceneUpdate",
            fx.SCENE_UPDATE,
            fx.robot_marker(t, self.cell_m),
        )
        if isinstance(truth, dict) and isinstance(truth.get("cells"), list):
            segments = fx.wall_segments(truth["cells"], fx.truth_shift(msg))
            update = fx.walls_update(
                t, "truth", segments, self.cell_m, fx.TRUTH_COLOUR, self.config.wall_width_m
            )
            yield "/maze/truth", "foxglove.SceneUpdate", fx.SCENE_UPDATE, update

    def map_message(self, msg: dict[str, Any], t: float) -> Iterator[tuple[str, str, dict, dict]]:
        merged = merge_map(self.map, msg)
        if merged is None:
            return
        self.map = merged
        self.walls = fx.wall_segments(merged["map"]["cells"])
        self.path = merged.get("path") or []
        if t - self.last_drawn >= self.config.scene_every_s:
            yield from self.flush(t)

    def flush(self, t: float) -> Iterator[tuple[str, str, dict, dict]]:
        """The walls and the path, if they changed since last drawn."""
        if self.walls is not None and self.walls != self.drawn_walls:
            self.drawn_walls = self.walls
            update = fx.walls_update(
                t, "walls", self.walls, self.cell_m, fx.WALL_COLOUR, self.config.wall_width_m
            )
            yield "/map/walls", "foxglove.SceneUpdate", fx.SCENE_UPDATE, update
        if self.path is not None and self.path != self.drawn_path:
            self.drawn_path = self.path
            update = fx.path_update(t, self.path, self.cell_m)
            yield "/map/path", "foxglove.SceneUpdate", fx.SCENE_UPDATE, update
        self.last_drawn = t

    @staticmethod
    def pose(msg: dict[str, Any], t: float) -> Iterator[tuple[str, str, dict, dict]]:
        pose = msg.get("pose")
        if isinstance(pose, dict) and all(isinstance(pose.get(k), int | float) for k in "xy"):
            pose = {"x": pose["x"], "y": pose["y"], "theta": pose.get("theta") or 0.0}
            yield "/tf", "foxglove.FrameTransform", fx.FRAME_TRANSFORM, fx.frame_transform(t, pose)
            yield "/robot/pose", "foxglove.PoseInFrame", fx.POSE_IN_FRAME, fx.pose_in_frame(t, pose)


def write_mcap(
    recording: Recording | Iterable[Record],
    out: IO[bytes],
    config: McapExportConfig | None = None,
) -> int:
    """Write ``recording`` (or records read lazily) to ``out``; returns the MCAP message count.

    Time is ``robot_time.robot_timed``'s: robot seconds since the first control cycle.
    """
    writer = Writer(out)
    writer.start(profile="", library=LIBRARY)
    channels = _Channels(writer)
    scene = _Scene(config or McapExportConfig())
    records = recording.records if isinstance(recording, Recording) else recording
    sequence = 0
    last = 0.0

    def put(messages: Iterable[tuple[str, str, dict[str, Any], dict[str, Any]]], t: float) -> None:
        nonlocal sequence
        ns = round(t * 1e9)
        for topic, name, schema, payload in messages:
            writer.add_message(
                channel_id=channels.get(topic, name, schema),
                log_time=ns,
                publish_time=ns,
                data=encode(payload).encode(),
                sequence=sequence,
            )
            sequence += 1

    for t, record in robot_timed(records):
        put(_messages(record, t, scene), t)
        last = t
    put(scene.flush(last), last)  # the walls and path as they ended
    writer.finish()
    return sequence


def _messages(
    record: Record, t: float, scene: _Scene
) -> list[tuple[str, str, dict[str, Any], dict[str, Any]]]:
    msg = record.msg
    kind = str(msg.get("type", "unknown"))
    schema = _with_wall(SCHEMAS.get(kind, GENERIC))
    out = [(TOPIC_PREFIX + kind, f"pathfinder.{kind}", schema, {**msg, "wall_ns": record.wall_ns})]
    if kind == "recording":
        out += scene.header(msg, t)
    elif kind == "map":
        out += scene.map_message(msg, t)
    elif kind == "arbiter":
        out += scene.pose(msg, t)
    elif kind == "log":
        level = LOG_LEVELS.get(str(msg.get("level", "")).lower(), 0)
        entry = {
            "timestamp": fx.stamp(t),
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
