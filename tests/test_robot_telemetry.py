"""The dashboard's view of the robot: the profile's sensors, the raw record, a simulator's score."""

from __future__ import annotations

import asyncio
import dataclasses
import enum
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pathfinder.arena import Arena
from pathfinder.clock import ManualClock
from pathfinder.config import IRSensorConfig, RobotConfig
from pathfinder.connection import CompetitionStatus, Indicators, Observation
from pathfinder.maze.files import load_builtin
from pathfinder.results import Outcome, SourceKind
from pathfinder.robots.mr32 import SensorFrame
from pathfinder.runtime.actor_messages import Reading
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.run_session import RunSession
from pathfinder.runtime.source import RobotSource, SimSource
from pathfinder.runtime.views import run_snapshot, run_summary
from pathfinder.telemetry.encoding import encode
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import raw_json, sensors_message
from pathfinder.testing.mock import MockConnection, blank_frame
from pathfinder.types import Heading, Pose
from pathfinder.web.app import create_app
from pathfinder.web.auth import SUBPROTOCOL

FOUR = RobotConfig(
    name="four-eyed",
    ir_sensors=(
        IRSensorConfig(name="front", angle_deg=0.0),
        IRSensorConfig(name="left", angle_deg=60.0),
        IRSensorConfig(name="right", angle_deg=-60.0),
        IRSensorConfig(name="back", angle_deg=180.0),
    ),
)


class ScoredConnection(MockConnection):
    """A scripted robot whose simulator scores it: the test sets what ``competition()`` says."""

    def __init__(self, frames: Any) -> None:
        super().__init__(frames)
        self.scored: CompetitionStatus | None = None

    def competition(self) -> CompetitionStatus | None:
        return self.scored


class ScriptedSource(RobotSource):
    kind = SourceKind.MOCK

    def __init__(self, frames: int, scored: bool = True) -> None:
        self.arena = Arena(3, 2, (0, 0), Heading.N)
        self.frames = frames
        self.scored = scored
        self.connections: list[MockConnection] = []

    def _frame(self, conn: MockConnection) -> SensorFrame | None:
        if conn.frames_sent >= self.frames:
            return None  # the robot goes away: the run pauses, the session stays
        return blank_frame(t_ms=40 * conn.frames_sent)

    def connect(self, clock: object) -> MockConnection:
        conn = ScoredConnection(self._frame) if self.scored else MockConnection(self._frame)
        self.connections.append(conn)
        return conn


def drain(sub: Any) -> list[dict[str, Any]]:
    out = []
    while (message := sub.get_nowait()) is not None:
        out.append(message)
    return out


async def test_a_four_sensor_profile_is_announced_and_plotted_by_name() -> None:
    hub = TelemetryHub()
    sub = hub.subscribe(maxsize=10_000)
    config = RunConfig(robot=FOUR)
    session = RunSession(ScriptedSource(frames=100, scored=False), config, ManualClock(), hub, 7)
    await session.connect()
    try:
        first = drain(sub)
        robot = first[0]  # before the map and before any sensors
        assert robot == {
            "type": "robot",
            "run_id": 7,
            "name": "four-eyed",
            "sensors": [
                {"name": "front", "angle_deg": 0.0, "unit": "cm"},
                {"name": "left", "angle_deg": 60.0, "unit": "cm"},
                {"name": "right", "angle_deg": -60.0, "unit": "cm"},
                {"name": "back", "angle_deg": 180.0, "unit": "cm"},
            ],
            "ground_sensors": 5,
            "pose_source": "odometry",
        }
        snapshot = run_snapshot(session)
        assert snapshot["robot"] == robot and snapshot["competition"] is None

        # the session's own filter actor, wired with the profile's names
        actor = session.filter_actor
        task = asyncio.create_task(actor.run())
        for i, front_m in enumerate((0.50, 0.30, 0.20)):  # the front sensor closes in
            raw = {"ir_front": front_m, "ir_left": 0.6, "t_ms": 40 * i}
            observation = Observation(
                0.04 * i,
                (front_m, 0.6, 0.55, 0.31 + 0.01 * i),  # profile order: front, left, right, back
                (False,) * 5,
                Pose(0.0, 0.0, 0.0),
                None,
                1,
                raw=raw,
            )
            session.readings.put(Reading(observation, 0.0))
            while len(session.perceptions) == 0:
                await asyncio.sleep(0)
            session.perceptions.drain()
        task.cancel()
        sensors = [m for m in drain(sub) if m["type"] == "sensors"]
    finally:
        await session.close()
    assert len(sensors) == 3
    for m in sensors:
        assert list(m["filtered"]["ir_cm"]) == ["front", "left", "right", "back"]
    back = [m["filtered"]["ir_cm"]["back"] for m in sensors]
    assert back == pytest.approx([31.0, 31.5, 32.0])  # the median of the back readings
    front = [m["filtered"]["ir_cm"]["front"] for m in sensors]
    assert front[0] > front[2] and front[1] != front[0]  # the median follows the front reading
    assert sensors[0]["filtered"]["ir_cm"]["left"] > front[0]  # left reads further: not swapped
    raw = sensors[2]["raw"]  # the source's own record, as it came
    assert raw == {"ir_front": 0.2, "ir_left": 0.6, "t_ms": 80}


def test_the_idle_state_names_the_profile_the_next_run_drives() -> None:
    c = Controller(ScriptedSource(frames=1), RunConfig(robot=FOUR), clock=ManualClock())
    snap = c.snapshot()
    assert [s["name"] for s in snap["robot"]["sensors"]] == ["front", "left", "right", "back"]
    assert snap["competition"] is None


def test_sensors_message_refuses_to_mislabel() -> None:
    with pytest.raises(ValueError):
        sensors_message(
            1, 0.0, ("left", "front", "right", "back"), (1.0, 2.0, 3.0), (), Pose(0, 0, 0), None
        )


class Mode(enum.StrEnum):
    RUNNING = "Running"


@dataclasses.dataclass(frozen=True, slots=True)
class Lights:
    visiting: bool
    end: bool


@dataclasses.dataclass(frozen=True, slots=True)
class ForeignRecord:
    """Not the MR32's frame: another robot's record, as a CiberRato-like source would keep it."""

    time: int
    ir: tuple[float | None, ...]
    compass: float | None
    leds: Lights
    mode: Mode
    received_ns: int = 0


def test_raw_is_whatever_the_source_record_holds() -> None:
    record = ForeignRecord(12, (0.5, None, 1.25, 3.0), -90.0, Lights(True, False), Mode.RUNNING, 9)
    raw = raw_json(record)
    assert raw == {
        "time": 12,
        "ir": [0.5, None, 1.25, 3.0],
        "compass": -90.0,
        "leds": {"visiting": True, "end": False},
        "mode": "Running",
    }  # the arrival stamp is ours, not the robot's
    assert json.loads(encode(raw)) == raw  # plain JSON, nothing the browser cannot parse
    assert raw_json({"adc": (1, 2)}) == {"adc": [1, 2]}
    assert raw_json(None) == {}


def status(time: int, **kw: Any) -> CompetitionStatus:
    base: dict[str, Any] = dict(
        sim_time=5000, score=None, collisions=0, arrival_time=None, returning_time=None
    )
    base.update(kw)
    return CompetitionStatus(time=time, **base)


async def test_competition_status_is_published_on_change_and_summarised() -> None:
    clock = ManualClock()
    hub = TelemetryHub()
    sub = hub.subscribe(maxsize=10_000)
    source = ScriptedSource(frames=5)
    c = Controller(source, RunConfig(), clock=clock, hub=hub)
    await c.start()
    await c.wait_finished()
    assert c.state is RunState.PAUSED  # the scripted robot went away after five frames
    conn = source.connections[0]
    assert isinstance(conn, ScoredConnection)

    async def poll() -> list[dict[str, Any]]:
        clock.advance(0.25)  # the link watch's period
        for _ in range(5):
            await asyncio.sleep(0)
        return [m for m in drain(sub) if m["type"] == "competition"]

    assert await poll() == []  # nothing scored yet: nothing to show
    conn.scored = status(120, state="Running")
    first = await poll()
    assert len(first) == 1
    assert first[0] == {
        "type": "competition",
        "run_id": c.run_id,
        "t": pytest.approx(0.16),  # the robot time of the last frame
        "time": 120,
        "sim_time": 5000,
        "cycles_left": 4880,
        "score": None,
        "collisions": 0,
        "arrival_time": None,
        "returning_time": None,
        "leds": {"visiting": False, "returning": False, "end": False},
        "state": "Running",
    }
    conn.scored = status(120, state="Running")  # equal: not published again
    assert await poll() == []
    conn.scored = status(
        130, score=100.0, arrival_time=128, indicators=Indicators(visiting=True), state="Running"
    )
    second = await poll()
    assert [(m["time"], m["score"], m["leds"]["visiting"]) for m in second] == [(130, 100.0, True)]
    assert c.snapshot()["competition"] == second[0]  # what GET /api/state shows
    summary = run_summary(c.session, Outcome.STOPPED)
    assert summary["ciberrato"] == {
        "score": 100.0,
        "collisions": 0,
        "arrival_time": 128,
        "returning_time": None,
        "leds": {"visiting": True, "returning": False, "end": False},
        "cycles": 130,
        "sim_time": 5000,
    }
    await c.aclose()


@pytest.fixture
def scored_client(tmp_path: Path) -> Iterator[tuple[TestClient, ScriptedSource]]:
    source = ScriptedSource(frames=3)
    app = create_app(Controller(source, RunConfig(robot=FOUR)), runs_dir=tmp_path)
    with TestClient(app) as client:
        yield client, source


def test_api_state_carries_the_robot_and_the_competition(
    scored_client: tuple[TestClient, ScriptedSource],
) -> None:
    client, source = scored_client
    idle = client.get("/api/state").json()
    assert idle["robot"]["name"] == "four-eyed" and idle["competition"] is None
    assert client.post("/api/run/start").json()["state"] == "running"
    conn = source.connections[0]
    assert isinstance(conn, ScoredConnection)
    conn.scored = status(
        4000, score=250.0, indicators=Indicators(True, True, True), state="Finished"
    )
    state = client.get("/api/state").json()
    assert state["robot"]["sensors"][3] == {"name": "back", "angle_deg": 180.0, "unit": "cm"}
    competition = state["competition"]
    assert (competition["score"], competition["cycles_left"], competition["state"]) == (
        250.0,
        1000,
        "Finished",
    )
    assert competition["leds"] == {"visiting": True, "returning": True, "end": True}
    # a tab that joins now gets the robot first, then the retained competition status
    with client.websocket_connect("/api/stream", subprotocols=[SUBPROTOCOL]) as ws:
        kinds: list[str] = []
        seen: dict[str, dict[str, Any]] = {}
        for _ in range(50):
            for message in json.loads(ws.receive_text()):
                kinds.append(message["type"])
                seen[message["type"]] = message
            if "competition" in seen:
                break
    assert kinds[0] == "hello" and kinds[1] == "robot"
    assert seen["robot"]["name"] == "four-eyed"
    assert seen["competition"]["score"] == 250.0


def test_a_robot_without_a_scoring_simulator_has_no_competition(tmp_path: Path) -> None:
    source = SimSource(load_builtin("tiny-3x2"), seed=1, mode="realtime", speed=20.0)
    with TestClient(create_app(Controller(source), runs_dir=tmp_path)) as client:
        client.post("/api/run/start")
        state = client.get("/api/state").json()
        client.post("/api/estop")
    assert state["competition"] is None
    assert [s["name"] for s in state["robot"]["sensors"]] == ["left", "front", "right"]
