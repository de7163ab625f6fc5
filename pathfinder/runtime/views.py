"""What a run looks like from outside, built in one place: its summary, its snapshot, its map.

``pathfinder run --json`` prints the summary and benches aggregate it; the
``summary`` stream message is it without the map; ``GET /api/state`` is the
snapshot; ``GET /api/map`` renders the map.  Each has a declared type (like the
telemetry messages), and the session, the controller and the agent only hand
over their state: no other module builds these dicts.  The wire format is
what it always was (the dashboard, replays and old recordings read it).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal, TypedDict

from pathfinder.agent.figures import ObstacleFigures
from pathfinder.agent.gridmap import GridMap
from pathfinder.connection import CompetitionStatus
from pathfinder.render import map_ascii, map_svg
from pathfinder.results import Outcome, SourceKind
from pathfinder.runtime.arbiter import phase_times_json
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import RobotSource
from pathfinder.telemetry.messages import (
    CiberRatoSummaryJSON,
    CompetitionMessage,
    PoseJSON,
    RobotMessage,
    RunFiguresJSON,
    SummaryMessage,
    competition_message,
    robot_message,
)
from pathfinder.types import Cell

if TYPE_CHECKING:
    from pathfinder.runtime.run_session import RunSession

MapFormat = Literal["ascii", "svg", "json"]


class ObstaclesJSON(TypedDict):
    sighting_cycles: int
    obstacle_looks: int
    suspect_walls: int
    blocked: list[list[int]]  # the map's frame


class LatencyJSON(TypedDict, total=False):
    """Perception → MOTORS, wall milliseconds (empty before two samples)."""

    p50_ms: float
    p99_ms: float
    samples: int


class RunSummary(RunFiguresJSON, total=False):
    """The end of a run (``pathfinder run --json``); cells in the map's frame."""

    error: str | None  # why, for outcome error
    obstacles: ObstaclesJSON
    heading_drift_deg_per_m: float
    wall_time_s: float
    speed_factor: float | None
    cpu_speed_factor: float | None
    latency: LatencyJSON
    map: dict[str, Any] | None
    shortest_return_cells: int  # the true shortest way home (simulation only)
    map_errors: list[Any]  # cells the map got wrong against the truth (simulation only)
    ascii_map: str  # added by ``headless_run`` for printing


class Counters(TypedDict, total=False):
    cycles: int
    stale_cycles: int
    explore_cells: int
    prove_cells: int
    return_cells: int
    collisions: int | None
    wall_looks: int
    pose_corrections: int
    ranges_rejected: int
    localiser_reacquired: int
    non_finite_targets: int
    dropped: dict[str, int]


class PathJSON(TypedDict):
    purpose: str
    cells: list[list[int]]


class Snapshot(TypedDict, total=False):
    """``GET /api/state``: the controller's state and the run (or the idle robot) now."""

    state: str
    run_id: int
    error: str | None
    source: dict[str, Any]
    robot: RobotMessage  # the profile this run (or the next) drives
    competition: CompetitionMessage | None
    phase: str
    t: float
    pose: PoseJSON | None
    cell: list[int]
    active_behaviour: str | None
    behaviour_state: str
    target: list[int] | None
    path: PathJSON
    counters: Counters
    link: dict[str, object] | None


# -- the agent's figures (its clock's are the arbiter message's: ``phase_times_json``) ---


def obstacles_json(figures: ObstacleFigures, report: Callable[[Cell], Cell]) -> ObstaclesJSON:
    return {
        "sighting_cycles": figures.sighting_cycles,
        "obstacle_looks": figures.obstacle_looks,
        "suspect_walls": figures.suspect_walls,
        "blocked": [list(report(c)) for c in figures.blocked],
    }


# -- the summary -------------------------------------------------------------------
def ciberrato_summary(status: CompetitionStatus | None) -> CiberRatoSummaryJSON | None:
    """What the scoring simulator said at the end (None where it did not say); None: no such."""
    if status is None:
        return None
    return {
        "score": status.score,
        "collisions": status.collisions,
        "arrival_time": status.arrival_time,
        "returning_time": status.returning_time,
        "leds": status.to_json()["leds"],
        "cycles": status.time,  # cycles simulated when the run ended
        "sim_time": status.sim_time,  # the cycles it was allowed
    }


def run_summary(session: RunSession, outcome: Outcome, *, with_map: bool = True) -> RunSummary:
    agent = session.agent
    truth = session.source.truth
    world = session.connection.ground_truth() if session.connection else None
    arb = session.arbiter
    report = agent.map.report  # every cell below in the map's frame
    sim_time = arb.elapsed if arb else 0.0
    competition = session.connection.competition() if session.connection else None
    collisions = (
        world.collisions
        if world is not None
        else (competition.collisions or 0)
        if competition is not None
        else 0
    )
    summary: RunSummary = {
        "outcome": outcome.value,
        "found_target": agent.ctx.target_cell is not None,
        "returned_home": outcome is Outcome.HOME,
        "strategy": session.config.strategy.value,
        "explore_cells": agent.explore_cells,
        "prove_cells": agent.prove_cells,
        "return_cells": agent.return_cells,
        "frame": agent.map.frame,
        "return_path": [list(report(c)) for c in agent.return_trail],
        "sim_time_s": round(sim_time, 3),
        "found_target_s": (
            round(agent.found_target_at - arb.t0, 3)
            if agent.found_target_at is not None and arb is not None and arb.t0 is not None
            else None
        ),
        "phase_times": phase_times_json(agent.phase_times()),
        "proof": agent.ctx.proof.value if agent.ctx.proof is not None else None,
        "return_estimate_s": (
            round(agent.return_estimate_s, 1) if agent.return_estimate_s is not None else None
        ),
        "time_limit_s": arb.time_limit if arb else None,
        "recoveries": agent.recoveries,
        # what was seen that is no wall, and what is blocked
        "obstacles": obstacles_json(agent.obstacles, report),
        # what the localiser learnt of the odometry's heading drift (wheels of unequal size)
        "heading_drift_deg_per_m": round(math.degrees(agent.localiser.drift), 2),
        "wall_time_s": round(session.wall_time, 3),
        "speed_factor": round(sim_time / session.wall_time, 1) if session.wall_time else None,
        "cpu_speed_factor": round(sim_time / session.cpu_time, 1) if session.cpu_time else None,
        "cycles": arb.cycles if arb else 0,
        "collisions": collisions,
        "target": list(report(agent.ctx.target_cell)) if agent.ctx.target_cell else None,
        "source": session.source.describe(),
        "latency": latency_stats(session),
        "map": agent.map.to_json() if with_map else None,
        "ciberrato": ciberrato_summary(competition),
    }
    link = session.connection.status() if session.connection is not None else None
    ciberrato = summary["ciberrato"]
    if ciberrato is not None and link is not None and link.kind is SourceKind.CIBERRATO:
        # how the link kept up: late answers, missed and skipped cycles (a loaded machine)
        ciberrato["link"] = dict(link.counters)
    if truth is not None:
        summary["shortest_return_cells"] = truth.shortest_return_length()
        if with_map:
            summary["map_errors"] = agent.map.errors_against(truth, session.source.truth_shift)
    return summary


def summary_message(session: RunSession, summary: RunSummary) -> SummaryMessage:
    """The ``summary`` stream message of a run that ended: ``summary`` without the map.

    The dashboard shows it at the end of the run and the recording keeps it, so
    a recording says how its run went without being replayed; the route driven
    (every cell entered, in order) is there for the map and for comparisons.
    """
    report = session.agent.map.report
    arb = session.arbiter
    message: SummaryMessage = {
        "type": "summary",
        "run_id": session.run_id,
        "t": arb.t if arb is not None else 0.0,
        "outcome": summary["outcome"],
        "error": summary.get("error"),
        "found_target": summary["found_target"],
        "returned_home": summary["returned_home"],
        "strategy": summary["strategy"],
        "frame": summary["frame"],
        "explore_cells": summary["explore_cells"],
        "prove_cells": summary["prove_cells"],
        "return_cells": summary["return_cells"],
        "shortest_return_cells": summary.get("shortest_return_cells"),
        "sim_time_s": summary["sim_time_s"],
        "found_target_s": summary["found_target_s"],
        "phase_times": summary["phase_times"],
        "proof": summary["proof"],
        "return_estimate_s": summary["return_estimate_s"],
        "time_limit_s": summary["time_limit_s"],
        "recoveries": summary["recoveries"],
        "collisions": summary["collisions"],
        "cycles": summary["cycles"],
        "target": summary["target"],
        "route": [list(report(c)) for c in session.agent.trail],
        "return_path": summary["return_path"],
        "source": summary["source"],
        "ciberrato": summary["ciberrato"],
    }
    return message


def publish_summary(session: RunSession, outcome: Outcome, error: str | None = None) -> None:
    """Publish how the run ended (the dashboard shows it; the recording keeps it)."""
    summary = run_summary(session, outcome, with_map=False)
    if error is not None:
        summary["error"] = error
    session.hub.publish(summary_message(session, summary))


# -- the snapshot (GET /api/state) ---------------------------------------------------


def counters(session: RunSession) -> Counters:
    a = session.arbiter
    agent = session.agent
    truth = session.connection.ground_truth() if session.connection else None
    return {
        "cycles": a.cycles if a else 0,
        "stale_cycles": a.stale_cycles if a else 0,
        "explore_cells": agent.explore_cells,
        "prove_cells": agent.prove_cells,
        "return_cells": agent.return_cells,
        "collisions": truth.collisions if truth is not None else None,
        "wall_looks": agent.surveyor.looks,
        "pose_corrections": agent.localiser.used,
        "ranges_rejected": agent.localiser.rejected,
        "localiser_reacquired": agent.localiser.reacquired,
        "non_finite_targets": session.slew.non_finite,
        "dropped": {
            m.name: m.dropped for m in (session.readings, session.perceptions, session.requests)
        },
    }


def run_snapshot(session: RunSession) -> Snapshot:
    """The run as the dashboard shows it, cells and pose in the map's frame."""
    agent = session.agent
    ctx = agent.ctx
    arb = agent.arbiter
    active = arb.behaviours[arb.active] if arb.active else None
    report = agent.map.report
    pose = agent.arena.report_pose(ctx.pose)
    ahead, purpose = ctx.shown_path()
    return {
        "phase": ctx.phase.value,
        "t": session.arbiter.t if session.arbiter else 0.0,
        "pose": {"x": pose.x, "y": pose.y, "theta": pose.theta},
        "cell": list(report(ctx.cell)),
        "active_behaviour": arb.active,
        "behaviour_state": active.shown if active else "",
        "target": list(report(ctx.target_cell)) if ctx.target_cell else None,
        "path": {"purpose": purpose, "cells": [list(report(c)) for c in ahead]},
        "counters": counters(session),
        "link": session.connection.status().to_json() if session.connection else None,
        "robot": robot_message(session.config.robot, session.run_id),
        "competition": competition_json(session),
    }


def competition_json(session: RunSession) -> CompetitionMessage | None:
    """The scoring simulator's status now (``/api/state``); None without one."""
    status = session.connection.competition() if session.connection else None
    if status is None:
        return None
    t = session.arbiter.t if session.arbiter else 0.0
    return competition_message(session.run_id, t, status)


def idle_snapshot(source: RobotSource, config: RunConfig, run_id: int) -> Snapshot:
    a = source.arena
    return {
        "robot": robot_message(config.robot, run_id),  # the profile the next run drives
        "competition": None,
        "phase": "idle",
        "t": 0.0,
        "pose": None,
        "cell": list(a.report(a.start)),
        "active_behaviour": None,
        "behaviour_state": "",
        "target": None,
        "counters": {},
        "link": None,
    }


def snapshot(
    state: str, run_id: int, error: str | None, source: RobotSource, run: Snapshot
) -> Snapshot:
    """Everything ``GET /api/state`` shows: the controller's state, then the run's view."""
    base: Snapshot = {
        "state": state,
        "run_id": run_id,
        "error": error,
        "source": source.describe(),
    }
    base.update(run)
    return base


# -- the map ---------------------------------------------------------------------------


def render_map(session: RunSession, fmt: MapFormat, *, truth: bool = False) -> Any:
    agent = session.agent
    ctx = agent.ctx
    if fmt == "ascii":
        return map_ascii(agent.map, ctx.cell)
    if fmt == "json":
        return agent.map.to_json()
    ahead, _purpose = ctx.shown_path()
    path = [ctx.cell, *ahead] if ahead else []
    return map_svg(
        agent.map,
        pose=ctx.pose,
        cell_m=agent.arena.geometry.cell_m,
        path=path,
        visited=agent.trail,
        truth=session.source.truth if truth else None,
        truth_shift=session.source.truth_shift,
    )


def render_blank(source: RobotSource, fmt: MapFormat, *, truth: bool = False) -> Any:
    a = source.arena
    gmap = GridMap.for_arena(a)
    if fmt == "ascii":
        return map_ascii(gmap)
    if fmt == "json":
        return gmap.to_json()
    return map_svg(gmap, truth=source.truth if truth else None, truth_shift=source.truth_shift)


def latency_stats(session: RunSession) -> LatencyJSON:
    lat = session.slewer.latencies if session.slewer else []
    if len(lat) < 2:
        return {}
    q = statistics.quantiles(lat, n=100)
    return {"p50_ms": q[49] * 1000, "p99_ms": q[98] * 1000, "samples": len(lat)}
