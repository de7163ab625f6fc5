"""The end-of-run summary: what ``pathfinder run --json`` prints and benches aggregate."""

from __future__ import annotations

import math
from typing import Any

from pathfinder.connection import CompetitionStatus
from pathfinder.runtime.run_session import RunSession
from pathfinder.telemetry.messages import SummaryMessage


def ciberrato_summary(status: CompetitionStatus | None) -> dict[str, Any] | None:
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


def run_summary(session: RunSession, outcome: str, *, with_map: bool = True) -> dict[str, Any]:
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
    summary: dict[str, Any] = {
        "outcome": outcome,
        "found_target": agent.ctx.target_cell is not None,
        "returned_home": outcome == "home",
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
        "phase_times": agent.phase_times(),
        "proof": agent.ctx.proof.value if agent.ctx.proof is not None else None,
        "return_estimate_s": (
            round(agent.return_estimate_s, 1) if agent.return_estimate_s is not None else None
        ),
        "time_limit_s": arb.time_limit if arb else None,
        "recoveries": agent.recoveries,
        "obstacles": agent.obstacles,  # what was seen that is no wall, and what is blocked
        # what the localiser learnt of the odometry's heading drift (wheels of unequal size)
        "heading_drift_deg_per_m": round(math.degrees(agent.localiser.drift), 2),
        "wall_time_s": round(session.wall_time, 3),
        "speed_factor": round(sim_time / session.wall_time, 1) if session.wall_time else None,
        "cpu_speed_factor": round(sim_time / session.cpu_time, 1) if session.cpu_time else None,
        "cycles": arb.cycles if arb else 0,
        "collisions": collisions,
        "target": list(report(agent.ctx.target_cell)) if agent.ctx.target_cell else None,
        "source": session.source.describe(),
        "latency": session.latency_stats(),
        "map": agent.map.to_json() if with_map else None,
        "ciberrato": ciberrato_summary(competition),
    }
    link = session.connection.status() if session.connection is not None else None
    if summary["ciberrato"] is not None and link is not None and link.kind == "ciberrato":
        # how the link kept up: late answers, missed and skipped cycles (a loaded machine)
        summary["ciberrato"]["link"] = link.counters
    if truth is not None:
        summary["shortest_return_cells"] = truth.shortest_return_length()
        if with_map:
            summary["map_errors"] = agent.map.errors_against(truth, session.source.truth_shift)
    return summary


def summary_message(session: RunSession, summary: dict[str, Any]) -> SummaryMessage:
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


def publish_summary(session: RunSession, outcome: str, error: str | None = None) -> None:
    """Publish how the run ended (the dashboard shows it; the recording keeps it)."""
    summary = run_summary(session, outcome, with_map=False)
    if error is not None:
        summary["error"] = error
    session.hub.publish(summary_message(session, summary))
