"""Every telemetry message type, declared once: what the actors publish and the viewers read.

Messages travel as plain dicts (the hub hands the same object to every
subscriber and the stream encodes it once), so the types are ``TypedDict``s:
a producer writes a dict literal annotated with its type and pays nothing at
run time, a type checker sees a missing or misspelt field, and the MCAP
schemas (``pathfinder.recording.mcap_schemas``) are derived from these
declarations instead of being a second copy.  The dashboard's field lists
(``static/js``) read the same names; ``docs/dashboard.md`` lists them.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, Literal, TypedDict

from pathfinder.connection import SensorFrame


class PoseJSON(TypedDict):
    x: float  # metres
    y: float
    theta: float  # radians, CCW from east


RAW_SENSOR_FIELDS: tuple[str, ...] = tuple(
    f.name
    for f in fields(SensorFrame)
    if f.name not in ("t_ms", "battery_dv", "received_s", "boot_id")
)
"""The ``raw`` fields, in the frame's order: the filter actor copies exactly these."""

# The SENSORS frame as it arrived: integers named as in ``SensorFrame`` (their one owner).
RawSensors = TypedDict("RawSensors", {name: int for name in RAW_SENSOR_FIELDS})  # type: ignore[misc]


class IRDistances(TypedDict):
    left: float  # cm, median of the buffer
    front: float
    right: float


class FilteredSensors(TypedDict):
    ir_cm: IRDistances
    ground: list[bool]  # per line sensor, left to right: black floor
    odometry: PoseJSON  # the paper's weighted average of the buffered poses


class SensorsMessage(TypedDict):
    """Filter actor, every cycle: the raw frame and what the filter made of it."""

    type: Literal["sensors"]
    run_id: int
    t: float  # robot time, s
    raw: RawSensors
    filtered: FilteredSensors


class ArbiterSnapshotJSON(TypedDict):
    """``ArbiterSnapshot.to_json()``: the whole priority list, not just the winner."""

    phase: str
    list_name: str  # "searching" or "returning"
    list: list[str]  # the priority list, highest first
    tests: dict[str, bool]  # every behaviour's test this cycle
    active: str | None
    behaviour_state: str  # the active behaviour's state (or its detail)
    states: dict[str, str]  # each listed behaviour's state (or its detail)


class BudgetJSON(TypedDict):
    """The competition clock as the agent sees it (``Agent.budget_status``)."""

    elapsed_s: float
    limit_s: float | None  # the time limit planned for; None: none
    left_s: float | None
    home_estimate_s: float | None  # the known way home from here, estimated
    fits: bool | None  # home before the limit with the margin; None: no limit or no way
    proof: str | None  # complete | not needed | cut short, once decided
    recoveries: int
    to_target_s: float | None
    proving_s: float | None
    return_s: float | None


class ArbiterMessage(ArbiterSnapshotJSON):
    """Arbiter actor, every cycle: who is in control, and the believed (and true) pose."""

    type: Literal["arbiter"]
    run_id: int
    t: float
    pose: PoseJSON
    cell: list[int]
    budget: BudgetJSON
    true_pose: PoseJSON | None  # simulation only


class MotorsMessage(TypedDict):
    """Slewer, every cycle: the wheel targets and the slew-limited command sent."""

    type: Literal["motors"]
    run_id: int
    t: float
    target: list[float]  # left, right before slew limiting
    command: list[int]  # left, right as sent in MOTORS


class MapJSON(TypedDict):
    """The mapper's map (``runtime/map_delta.py``): in a delta ``cells`` holds only the cells
    that changed.  Cells are in the map's frame, the grid's south-west cell at ``origin``."""

    frame: str  # "arena" or "start"
    origin: list[int]
    width: int
    height: int
    start: list[int]
    targets: list[list[int]]  # always whole
    cells: list[dict[str, Any]]  # GridMap.cell_json(): x, y, state and one entry per side


class _MapDeltaBase(TypedDict, total=False):
    base: int | None  # deltas only: the version this one applies to


class MapMessage(_MapDeltaBase):
    """Mapper: the map when it or the path changed, and at the start and end of a run.

    A full message (``full``) carries every cell and every visited cell; the
    ones between carry only what changed since the message of version
    ``base`` (``runtime/map_delta.py`` makes them, ``merge_map`` applies them).
    """

    type: Literal["map"]
    run_id: int
    t: float
    version: int
    full: bool  # True: cells and visited are whole; False: a delta on top of base
    map: MapJSON
    path: list[list[int]]  # the current cell, then the planned path; empty when none
    visited: list[list[int]]  # full: every visited cell; delta: the newly visited ones
    phase: str


class StateMessage(TypedDict):
    """Controller: the run's state changed (idle, running, …) and why."""

    type: Literal["state"]
    state: str
    run_id: int
    reason: str


class LinkMessage(TypedDict):
    """Session: the connection's health (on every change, and its counters once a second)."""

    type: Literal["link"]
    run_id: int
    status: dict[str, Any]  # LinkStatus.to_json()


class LogMessage(TypedDict):
    """Anyone: one line for the dashboard's log."""

    type: Literal["log"]
    run_id: int
    t: float
    level: str  # info, warning or error
    message: str


class SkippedMessage(TypedDict):
    """The hub, to one slow subscriber: this many messages were dropped before the next."""

    type: Literal["skipped"]
    count: int


class RecordingHeader(TypedDict, total=False):
    """The first record of a run file (the recorder adds the source and the truth)."""

    type: Literal["recording"]
    format: int
    recording_id: str
    run_id: int


MESSAGES: dict[str, type] = {
    "sensors": SensorsMessage,
    "arbiter": ArbiterMessage,
    "motors": MotorsMessage,
    "map": MapMessage,
    "state": StateMessage,
    "link": LinkMessage,
    "log": LogMessage,
    "skipped": SkippedMessage,
    "recording": RecordingHeader,
}
"""Message ``type`` → its declaration."""


def log_message(run_id: int, t: float, message: str, level: str = "info") -> LogMessage:
    """A log line for the dashboard (the one shape every producer uses)."""
    return {"type": "log", "run_id": run_id, "t": t, "level": level, "message": message}
