"""Request and response bodies of the REST API.

Requests are strict (``extra="forbid"``, no type coercion, finite floats, every
range checked) because a typo in a control body must be refused with a 422
naming the field, never half-applied to a robot.  Responses that echo runtime
snapshots allow extra keys: the runtime may add fields without breaking clients.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from pathfinder.arena import Frame
from pathfinder.limits import MAX_MAZE_FILE_BYTES, SEED_MAX

SPEED_MIN = 0.05
SPEED_MAX = 100.0
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"
MAX_UPLOAD_CHARS = MAX_MAZE_FILE_BYTES
"""Largest maze file accepted, as on the command line (a 64 x 64 text maze is about 33 kB)."""

Noise = Literal["none", "default", "high"]


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


class _Response(BaseModel):
    model_config = ConfigDict(extra="allow")


class SimSetup(_Request):
    """The simulated world of the next run (``PUT /api/sim``)."""

    maze: str = Field(description="a name from GET /api/sim 'mazes' (built-in or uploaded)")
    seed: int = Field(ge=0, le=SEED_MAX, description="seed of every random draw of the simulator")
    noise: Noise = Field(description="sensor and motor noise preset")
    speed: float = Field(
        ge=SPEED_MIN, le=SPEED_MAX, description="simulated seconds per wall second"
    )
    frame: Frame | None = Field(
        None,
        description="arena: the agent is told its start cell; start: only the maze's size, and "
        "the map is relative to the start (start = (0, 0)); omitted or null keeps the current one",
    )


class MazeUpload(_Request):
    """A maze file sent as text (``POST /api/mazes``)."""

    name: str = Field(pattern=NAME_PATTERN, description="name to list the maze under")
    format: Literal["text", "xml"] = Field(
        "text", description="classic micromouse text, or CiberRato lab XML"
    )
    text: str = Field(min_length=1, max_length=MAX_UPLOAD_CHARS, description="the file's content")
    grid: str | None = Field(
        None,
        max_length=MAX_UPLOAD_CHARS,
        description="the lab's grid file (start position), for format 'xml'",
    )


class MazeInfo(_Response):
    name: str
    width: int
    height: int
    builtin: bool


class SimView(_Response):
    """``GET /api/sim``: the current setup, and what it may be changed to."""

    maze: str
    seed: int
    noise: Noise
    speed: float
    frame: Frame = Field(description="arena: told the start cell; start: map relative to it")
    editable: bool = Field(description="false while a run exists: reset first")
    mazes: list[MazeInfo]
    speed_range: tuple[float, float] = (SPEED_MIN, SPEED_MAX)


class Transition(_Response):
    """What a control request led to."""

    state: str
    run_id: int


class StateView(_Response):
    """``GET /api/state``: ``Controller.snapshot()`` plus the current recording."""

    state: str
    run_id: int
    recording: str | None = None
    recording_error: str | None = Field(
        None, description="why runs are not being recorded (disk full, read-only, ...)"
    )


class RunView(_Response):
    id: str
    run_id: int | None
    size: int
    modified_ns: int
    started_ns: int | None
    active: bool
    maze: str | None = None
    seed: int | None = None
    noise: str | None = None
    profile: str | None = Field(None, description="the robot profile (mr32, ciberrato, ...)")
    source: str | None = Field(None, description="simulator, serial or CiberRato")
    outcome: str | None = Field(None, description="home, timeout, target_not_found, stopped, ...")
    robot_time_s: float | None = None
    explore_cells: int | None = None
    return_cells: int | None = None
    shortest_return_cells: int | None = Field(None, description="true shortest (simulation)")
    collisions: int | None = None
    proof: str | None = None
    phase_times: dict[str, float | None] | None = None


class Problem(BaseModel):
    """Error body of 401/403/404/409."""

    detail: str


def field_error(loc: list[str | int], msg: str, kind: str = "value_error") -> dict[str, Any]:
    """One entry of a 422 body, in FastAPI's own shape, for checks done after parsing."""
    return {"loc": loc, "msg": msg, "type": kind}
