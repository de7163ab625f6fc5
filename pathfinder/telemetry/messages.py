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

import dataclasses
import enum
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Literal, TypedDict

if TYPE_CHECKING:
    from pathfinder.config import RobotConfig
    from pathfinder.connection import CompetitionStatus
    from pathfinder.types import Pose


class PoseJSON(TypedDict):
    x: float  # metres
    y: float
    theta: float  # radians, CCW from east


class FilteredSensors(TypedDict):
    # Keyed by the profile's sensor names, in its order (mr32: left, front, right; ciberrato
    # adds back); cm, median of the buffer; null (a non-finite value) when nothing is in range.
    ir_cm: dict[str, float | None]
    ground: list[bool]  # per line sensor, left to right: black floor
    odometry: PoseJSON  # the paper's weighted average of the buffered poses


class SensorsMessage(TypedDict):
    """Filter actor, every cycle: the source's raw record and what the filter made of it."""

    type: Literal["sensors"]
    run_id: int
    t: float  # robot time, s
    raw: dict[str, Any]  # the source's own record, field by field (``raw_json``)
    filtered: FilteredSensors


class SensorJSON(TypedDict):
    name: str  # the profile's name for it: left, front, right, and extras such as back
    angle_deg: float  # mounting angle, CCW from straight ahead
    unit: str  # of ``sensors.filtered.ir_cm``


class RobotMessage(TypedDict):
    """Run session, once at the start of every run: the profile the dashboard plots by."""

    type: Literal["robot"]
    run_id: int
    name: str  # the profile's name (mr32, ciberrato, ...)
    sensors: list[SensorJSON]  # range sensors, in profile order (the order of ``ir_cm``)
    ground_sensors: int
    pose_source: str  # odometry | commands_and_compass


class LedsJSON(TypedDict):
    visiting: bool  # the target was reached
    returning: bool  # the return started, on the target
    end: bool  # home, run over


class CompetitionMessage(TypedDict):
    """Run session, on every change: what a scoring simulator says (``CompetitionStatus``)."""

    type: Literal["competition"]
    run_id: int
    t: float  # robot time, s, when it was seen
    time: int  # cycles simulated
    sim_time: int | None  # cycles the run may take
    cycles_left: int | None
    score: float | None
    collisions: int | None
    arrival_time: int | None  # cycle the target was reached (VisitingLed credited)
    returning_time: int | None  # cycle the return was credited
    leds: LedsJSON
    state: str | None  # the simulator's robot state (Running, Returning, Finished, ...)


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
    stale_cycles: int  # cycles the arbiter did not act on (data too old), so far this run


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


class PhaseTimesJSON(TypedDict):
    to_target_s: float | None
    proving_s: float | None
    return_s: float | None


class _CiberRatoLinkJSON(TypedDict, total=False):
    link: dict[str, int]  # how the link kept up (our CiberRato client's counters)


class CiberRatoSummaryJSON(_CiberRatoLinkJSON):
    """What a scoring simulator said at the end (``runtime.views.ciberrato_summary``)."""

    score: float | None
    collisions: int | None
    arrival_time: int | None
    returning_time: int | None
    leds: LedsJSON
    cycles: int | None  # cycles simulated when the run ended
    sim_time: int | None  # cycles allowed


class RunFiguresJSON(TypedDict):
    """How good a run was: what the ``summary`` message and ``runtime.views.RunSummary``
    (``pathfinder run --json``) both carry."""

    outcome: str  # a results.Outcome: home | target_not_found | timeout | stopped | ...
    found_target: bool
    returned_home: bool
    strategy: str
    frame: str
    explore_cells: int
    prove_cells: int
    return_cells: int
    sim_time_s: float  # robot time from the first perception
    found_target_s: float | None
    phase_times: PhaseTimesJSON
    proof: str | None
    return_estimate_s: float | None
    time_limit_s: float | None
    recoveries: int
    collisions: int
    cycles: int
    target: list[int] | None
    return_path: list[list[int]]
    source: dict[str, Any]
    ciberrato: CiberRatoSummaryJSON | None


class SummaryMessage(RunFiguresJSON):
    """Controller, when a run ends (home, timeout, target not found, stopped, e-stop, error):
    how good the run was, the figures ``pathfinder run --json`` prints, without the map."""

    type: Literal["summary"]
    run_id: int
    t: float  # robot time when the run ended
    error: str | None  # why, for outcome error
    shortest_return_cells: int | None  # the true shortest way home (simulation only)
    route: list[list[int]]  # every cell entered, in order (the route driven)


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
    "robot": RobotMessage,
    "competition": CompetitionMessage,
    "state": StateMessage,
    "link": LinkMessage,
    "log": LogMessage,
    "skipped": SkippedMessage,
    "summary": SummaryMessage,
    "recording": RecordingHeader,
}
"""Message ``type`` → its declaration."""


def log_message(run_id: int, t: float, message: str, level: str = "info") -> LogMessage:
    """A log line for the dashboard (the one shape every producer uses)."""
    return {"type": "log", "run_id": run_id, "t": t, "level": level, "message": message}


IR_UNIT = "cm"
"""The unit of ``sensors.filtered.ir_cm``, whichever robot: the filter works in centimetres."""

_BLACK_SHARE = 0.5  # a line sensor shows black when most of its buffer (weighted) saw black
_LOCAL_STAMPS = frozenset({"received_s", "received_ns", "boot_id"})  # ours, not the robot's
_SCALARS = frozenset({int, float, str, bool, type(None)})
_RECORD_FIELDS: dict[type, tuple[str, ...]] = {}


def sensors_message(
    run_id: int,
    t: float,
    names: Sequence[str],
    ir_cm: Sequence[float],
    ground: Sequence[float],
    odometry: Pose,
    raw: object,
) -> SensorsMessage:
    """The per-cycle sensors message: ``ir_cm`` named by the profile's sensors, in its order.

    The filter actor calls this and nothing else, so the message's shape is
    owned here whatever the filter's internals become.  A filter that returns
    a different number of ranges than the profile names is a bug: it raises
    rather than mislabel a trace.
    """
    return {
        "type": "sensors",
        "run_id": run_id,
        "t": t,
        "raw": raw_json(raw),
        "filtered": {
            "ir_cm": dict(zip(names, ir_cm, strict=True)),
            "ground": [g >= _BLACK_SHARE for g in ground],
            "odometry": {"x": odometry.x, "y": odometry.y, "theta": odometry.theta},
        },
    }


def raw_json(record: object) -> dict[str, Any]:
    """The source's own record as a JSON object, field by field, whatever the robot.

    A dataclass (the MR32's SensorFrame, CiberRato's Measures) or named tuple
    gives its fields (nested records become objects, tuples arrays, enums their
    value); a mapping is copied.  The stamps our side adds (arrival time, boot
    id) are left out: they are not what the robot sent.  The field list is
    worked out once per record type, so the per-cycle cost stays one getattr
    per field.
    """
    if record is None:
        return {}
    if isinstance(record, dict):
        return {str(k): _json_value(v) for k, v in record.items()}
    kind = type(record)
    names = _RECORD_FIELDS.get(kind)
    if names is None:
        if dataclasses.is_dataclass(record):
            names = tuple(f.name for f in dataclasses.fields(record))
        elif isinstance(record, tuple) and hasattr(record, "_fields"):
            names = tuple(record._fields)
        else:
            return {"value": _json_value(record)}
        names = tuple(n for n in names if n not in _LOCAL_STAMPS)
        _RECORD_FIELDS[kind] = names
    out: dict[str, Any] = {}
    for k in names:  # the robot's own numbers go as they are; only the rest is converted
        v = getattr(record, k)
        out[k] = v if v.__class__ in _SCALARS else _json_value(v)
    return out


def _json_value(value: Any) -> Any:
    if value.__class__ in _SCALARS:
        return value
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, int | float | str):  # bool is an int
        return value
    if isinstance(value, dict) or (dataclasses.is_dataclass(value) and not isinstance(value, type)):
        return raw_json(value)
    if isinstance(value, list | tuple):
        if hasattr(value, "_fields"):
            return raw_json(value)
        return [_json_value(v) for v in value]
    return str(value)


def robot_message(robot: RobotConfig, run_id: int) -> RobotMessage:
    """What the dashboard needs to know of the profile to label and plot the sensors."""
    return {
        "type": "robot",
        "run_id": run_id,
        "name": robot.name,
        "sensors": [
            {"name": s.name, "angle_deg": s.angle_deg, "unit": IR_UNIT} for s in robot.ir_sensors
        ],
        "ground_sensors": robot.ground_sensors,
        "pose_source": robot.pose_source.value,
    }


def competition_message(run_id: int, t: float, status: CompetitionStatus) -> CompetitionMessage:
    """A scoring simulator's view of the run, as the dashboard's competition panel shows it."""
    return {"type": "competition", "run_id": run_id, "t": t, **status.to_json()}  # type: ignore[typeddict-item]
