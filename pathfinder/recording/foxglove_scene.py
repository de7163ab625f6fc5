"""Foxglove's scene messages for a recorded run, so Foxglove or Lichtblick draw the maze.

Their 3D panel draws ``foxglove.SceneUpdate`` (entities made of line, arrow,
… primitives), places frames by ``foxglove.FrameTransform`` and shows a
``foxglove.PoseInFrame``.  The schemas below follow Foxglove's published JSON
Schemas for those messages (field names, types and required fields; the
descriptions are ours), written out once from a few building blocks.

Everything is in the map's frame ``map``, in metres: cell (x, y) of the
recording spans x·cell … (x+1)·cell, as the ``arbiter`` pose is given, so
walls, path and robot line up in either frame (arena or start).
"""

from __future__ import annotations

import math
from typing import Any

MAP_FRAME = "map"
ROBOT_FRAME = "robot"

_NUM, _INT, _STR, _BOOL = (
    {"type": "number"},
    {"type": "integer"},
    {"type": "string"},
    {"type": "boolean"},
)


def _object(title: str, props: dict[str, Any], required: list[str] | None = None) -> dict[str, Any]:
    return {
        "title": title,
        "type": "object",
        "properties": props,
        "required": list(props) if required is None else required,
    }


def _array(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


_TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
}
_DURATION = {
    "type": "object",
    "title": "duration",
    "properties": {"sec": _INT, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
}
_VECTOR3 = _object("foxglove.Vector3", {"x": _NUM, "y": _NUM, "z": _NUM})
_POINT3 = _object("foxglove.Point3", {"x": _NUM, "y": _NUM, "z": _NUM})
_QUATERNION = _object("foxglove.Quaternion", {"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM})
_POSE = _object("foxglove.Pose", {"position": _VECTOR3, "orientation": _QUATERNION})
_COLOR = _object("foxglove.Color", {"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM})
_LINE_TYPE = {"title": "foxglove.LineType", "enum": [0, 1, 2]}  # strip, loop, list
_LINE = _object(
    "foxglove.LinePrimitive",
    {
        "type": _LINE_TYPE,
        "pose": _POSE,
        "thickness": _NUM,
        "scale_invariant": _BOOL,
        "points": _array(_POINT3),
        "color": _COLOR,
        "colors": _array(_COLOR),
        "indices": _array({"type": "integer", "minimum": 0}),
    },
)
_ARROW = _object(
    "foxglove.ArrowPrimitive",
    {
        "pose": _POSE,
        "shaft_length": _NUM,
        "shaft_diameter": _NUM,
        "head_length": _NUM,
        "head_diameter": _NUM,
        "color": _COLOR,
    },
)
_PRIMITIVE_LISTS = (
    "arrows",
    "cubes",
    "spheres",
    "cylinders",
    "lines",
    "triangles",
    "texts",
    "models",
)
_ENTITY = _object(
    "foxglove.SceneEntity",
    {
        "timestamp": _TIME,
        "frame_id": _STR,
        "id": _STR,
        "lifetime": _DURATION,
        "frame_locked": _BOOL,
        "metadata": _array(_object("foxglove.KeyValuePair", {"key": _STR, "value": _STR})),
        **{name: _array({"type": "object"}) for name in _PRIMITIVE_LISTS},
    },
)
_ENTITY["properties"]["lines"] = _array(_LINE)
_ENTITY["properties"]["arrows"] = _array(_ARROW)
_DELETION = _object(
    "foxglove.SceneEntityDeletion", {"timestamp": _TIME, "type": {"enum": [0, 1]}, "id": _STR}
)

SCENE_UPDATE = _object(
    "foxglove.SceneUpdate",
    {"deletions": _array(_DELETION), "entities": _array(_ENTITY)},
)
FRAME_TRANSFORM = _object(
    "foxglove.FrameTransform",
    {
        "timestamp": _TIME,
        "parent_frame_id": _STR,
        "child_frame_id": _STR,
        "translation": _VECTOR3,
        "rotation": _QUATERNION,
    },
)
POSE_IN_FRAME = _object(
    "foxglove.PoseInFrame", {"timestamp": _TIME, "frame_id": _STR, "pose": _POSE}
)

WALL_COLOUR = {"r": 0.1, "g": 0.12, "b": 0.15, "a": 1.0}
TRUTH_COLOUR = {"r": 0.55, "g": 0.6, "b": 0.68, "a": 0.6}
PATH_COLOUR = {"r": 0.15, "g": 0.4, "b": 0.95, "a": 1.0}
ROBOT_COLOUR = {"r": 0.86, "g": 0.15, "b": 0.15, "a": 1.0}
_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_ORIGIN = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": _IDENTITY}


def stamp(t_s: float) -> dict[str, int]:
    ns = max(0, round(t_s * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def yaw(theta: float) -> dict[str, float]:
    """The quaternion of a rotation by ``theta`` about z (CCW from east)."""
    return {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)}


def wall_segments(
    cells: list[dict[str, Any]], shift: tuple[int, int] = (0, 0)
) -> list[tuple[int, int, int, int]]:
    """Every ``occupied`` side of ``cells`` once, as corner-to-corner segments in cells."""
    dx, dy = shift
    out: set[tuple[int, int, int, int]] = set()
    for c in cells:
        x, y = c["x"] + dx, c["y"] + dy
        if c.get("N") == "occupied":
            out.add((x, y + 1, x + 1, y + 1))
        if c.get("S") == "occupied":
            out.add((x, y, x + 1, y))
        if c.get("E") == "occupied":
            out.add((x + 1, y, x + 1, y + 1))
        if c.get("W") == "occupied":
            out.add((x, y, x, y + 1))
    return sorted(out)


def _entity(t_s: float, ident: str, frame: str = MAP_FRAME, **primitives: Any) -> dict[str, Any]:
    entity: dict[str, Any] = {
        "timestamp": stamp(t_s),
        "frame_id": frame,
        "id": ident,
        "lifetime": {"sec": 0, "nsec": 0},  # until replaced
        "frame_locked": frame != MAP_FRAME,
        "metadata": [],
    }
    for name in _PRIMITIVE_LISTS:
        entity[name] = primitives.get(name, [])
    return entity


def _line(kind: int, points: list[tuple[float, float]], colour: dict[str, float], width: float):
    return {
        "type": kind,
        "pose": _ORIGIN,
        "thickness": width,
        "scale_invariant": False,
        "points": [{"x": x, "y": y, "z": 0.0} for x, y in points],
        "color": colour,
        "colors": [],
        "indices": [],
    }


def walls_update(
    t_s: float,
    ident: str,
    segments: list[tuple[int, int, int, int]],
    cell_m: float,
    colour: dict[str, float],
    width: float,
) -> dict[str, Any]:
    """One entity of ``segments`` (a line list), replacing the previous one of that id."""
    points: list[tuple[float, float]] = []
    for x0, y0, x1, y1 in segments:
        points += [(x0 * cell_m, y0 * cell_m), (x1 * cell_m, y1 * cell_m)]
    line = _line(2, points, colour, width)
    return {"deletions": [], "entities": [_entity(t_s, ident, lines=[line] if points else [])]}


def path_update(t_s: float, path: list[list[int]], cell_m: float) -> dict[str, Any]:
    """The planned path (cell centres, from the robot's cell on) as a line strip."""
    points = [((x + 0.5) * cell_m, (y + 0.5) * cell_m) for x, y in path]
    lines = [_line(0, points, PATH_COLOUR, 0.03)] if len(points) > 1 else []
    return {"deletions": [], "entities": [_entity(t_s, "path", lines=lines)]}


def robot_marker(t_s: float, cell_m: float) -> dict[str, Any]:
    """An arrow in the robot's own frame: it follows ``FrameTransform`` map → robot."""
    arrow = {
        "pose": _ORIGIN,
        "shaft_length": 0.3 * cell_m,
        "shaft_diameter": 0.08 * cell_m,
        "head_length": 0.15 * cell_m,
        "head_diameter": 0.2 * cell_m,
        "color": ROBOT_COLOUR,
    }
    return {"deletions": [], "entities": [_entity(t_s, "robot", ROBOT_FRAME, arrows=[arrow])]}


def frame_transform(t_s: float, pose: dict[str, float]) -> dict[str, Any]:
    return {
        "timestamp": stamp(t_s),
        "parent_frame_id": MAP_FRAME,
        "child_frame_id": ROBOT_FRAME,
        "translation": {"x": float(pose["x"]), "y": float(pose["y"]), "z": 0.0},
        "rotation": yaw(float(pose["theta"])),
    }


def pose_in_frame(t_s: float, pose: dict[str, float]) -> dict[str, Any]:
    return {
        "timestamp": stamp(t_s),
        "frame_id": MAP_FRAME,
        "pose": {
            "position": {"x": float(pose["x"]), "y": float(pose["y"]), "z": 0.0},
            "orientation": yaw(float(pose["theta"])),
        },
    }


def truth_shift(header: dict[str, Any]) -> tuple[int, int]:
    """The recording's cells minus the true maze's: (0, 0) in the arena frame."""
    truth = header.get("truth") or {}
    arena = (header.get("source") or {}).get("arena") or {}
    (ax, ay), (mx, my) = arena.get("start", [0, 0]), truth.get("start", [0, 0])
    return ax - mx, ay - my
