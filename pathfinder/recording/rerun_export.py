"""A recorded run as a Rerun recording (``.rrd``), on a robot-time timeline.

``pathfinder export RUN --rerun OUT.rrd`` writes what Rerun's viewer draws
and plots: the true maze (simulation) and the walls known at each moment,
the pose and its trail, the planned path, the range sensors and wheel
commands as scalars, and the log, all on the timeline ``robot_time`` (robot
seconds since the run's first control cycle, as the MCAP export).  World
units are metres in the map's frame; y points north.

``rerun-sdk`` is an optional extra (``pip install '.[rerun]'``): the rest of
Pathfinder never imports it, and without it the command says what to install.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from pathfinder.recording import foxglove_scene as fx
from pathfinder.recording.index import merge_map
from pathfinder.recording.reader import Record
from pathfinder.recording.robot_time import robot_timed

TIMELINE = "robot_time"
INSTALL_HINT = "the Rerun export needs rerun-sdk: pip install 'pathfinder[rerun]' (or rerun-sdk)"
TRAIL_EVERY_S = 0.5
"""Robot seconds between two re-logged trails (each carries the whole trail so far)."""
_LEVELS = {"debug": "DEBUG", "info": "INFO", "warning": "WARN", "error": "ERROR"}


class RerunMissing(RuntimeError):
    """rerun-sdk is not installed; the message says how to install it."""


def _rerun() -> Any:
    try:
        import rerun
    except ImportError:
        raise RerunMissing(INSTALL_HINT) from None
    return rerun


def _strips(segments: list[tuple[int, int, int, int]], cell_m: float) -> list[list[list[float]]]:
    return [[[x0 * cell_m, y0 * cell_m], [x1 * cell_m, y1 * cell_m]] for x0, y0, x1, y1 in segments]


def write_rrd(records: Iterable[Record], out: Path, name: str = "pathfinder") -> int:
    """Write ``records`` to ``out`` (an ``.rrd``); returns how many records were logged."""
    rr = _rerun()
    rec = rr.RecordingStream("pathfinder", recording_id=name)
    rec.save(str(out))
    cell_m = 0.45
    last = 0.0
    merged: dict[str, Any] | None = None
    trail: list[list[float]] = []
    trail_logged = -1e18
    count = 0

    def log_one(msg: dict[str, Any], t_rel: float) -> None:
        nonlocal cell_m, merged, trail_logged
        kind = msg.get("type")
        rec.set_time(TIMELINE, duration=t_rel)
        if kind == "recording":
            cell_m = float(msg.get("cell_m") or cell_m)
            truth = msg.get("truth")
            if isinstance(truth, dict) and isinstance(truth.get("cells"), list):
                segments = fx.wall_segments(truth["cells"], fx.truth_shift(msg))
                strips = _strips(segments, cell_m)
                rec.log("maze/truth", rr.LineStrips2D(strips, colors=[150, 160, 175]), static=True)
        elif kind == "map":
            new = merge_map(merged, msg)
            if new is None:
                return
            merged = new
            strips = _strips(fx.wall_segments(merged["map"]["cells"]), cell_m)
            rec.log("maze/walls", rr.LineStrips2D(strips, colors=[20, 25, 35]))
            path = [[(x + 0.5) * cell_m, (y + 0.5) * cell_m] for x, y in merged.get("path") or []]
            rec.log(
                "robot/path",
                rr.LineStrips2D([path] if len(path) > 1 else [], colors=[40, 100, 240]),
            )
        elif kind == "arbiter":
            pose = msg.get("pose") or {}
            if not isinstance(pose.get("x"), int | float):
                return
            x, y = float(pose["x"]), float(pose["y"])
            theta = float(pose.get("theta") or 0.0)
            rec.log(
                "robot/pose",
                rr.Arrows2D(
                    origins=[[x, y]],
                    vectors=[[0.15 * math.cos(theta), 0.15 * math.sin(theta)]],
                    colors=[220, 40, 40],
                ),
            )
            trail.append([x, y])
            if t_rel - trail_logged >= TRAIL_EVERY_S:
                trail_logged = t_rel
                rec.log("robot/trail", rr.LineStrips2D([trail], colors=[230, 120, 60]))
            active = msg.get("active")
            if isinstance(active, str):
                rec.log("behaviour/active", rr.TextLog(active, level="INFO"))
        elif kind == "sensors":
            ir = ((msg.get("filtered") or {}).get("ir_cm")) or {}
            for sensor, value in ir.items():
                if isinstance(value, int | float):
                    rec.log(f"sensors/ir_cm/{sensor}", rr.Scalars(float(value)))
        elif kind == "motors":
            for side, value in zip(("left", "right"), msg.get("command") or [], strict=False):
                if isinstance(value, int | float):
                    rec.log(f"motors/command/{side}", rr.Scalars(float(value)))
        elif kind == "log":
            level = _LEVELS.get(str(msg.get("level", "")).lower(), "INFO")
            rec.log("log", rr.TextLog(str(msg.get("message", "")), level=level))
        elif kind == "summary":
            text = f"summary: {msg.get('outcome')}, {msg.get('sim_time_s')} s"
            rec.log("log", rr.TextLog(text, level="INFO"))

    for t_rel, record in robot_timed(records):
        count += 1
        log_one(record.msg, t_rel)
        last = t_rel
    if trail:
        rec.set_time(TIMELINE, duration=last)
        rec.log("robot/trail", rr.LineStrips2D([trail], colors=[230, 120, 60]))
    rec.flush()
    rec.disconnect()
    return count


def export_rrd(records: Iterable[Record], path: Path, name: str) -> int:
    """Write via a temporary file, so a failed export leaves no half file."""
    tmp = path.with_name(path.name + ".part.rrd")
    try:
        count = write_rrd(records, tmp, name)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return count
