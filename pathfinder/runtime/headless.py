"""One run from start to its end without a dashboard: the library's "run one episode".

``pathfinder run``, ``pathfinder bench``, the benchmarks and the end-to-end
tests all drive a run through here, so they see exactly the same runtime.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Awaitable, Callable
from dataclasses import dataclass

from pathfinder.clock import Clock, ManualClock
from pathfinder.connection import LinkLost, RobotConnectionError
from pathfinder.render import map_ascii
from pathfinder.results import Outcome
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.run_session import RunSession
from pathfinder.runtime.source import RobotSource
from pathfinder.runtime.views import RunSummary, run_summary, summary_message
from pathfinder.telemetry.hub import TelemetryHub


@dataclass(frozen=True, slots=True)
class Progress:
    """Where a run is, for a person watching a real-time run from the command line."""

    phase: str
    explore_cells: int
    return_cells: int
    robot_time_s: float


async def headless_run(
    source: RobotSource,
    config: RunConfig,
    hub: TelemetryHub | None = None,
    *,
    clock: Clock | None = None,
    on_link_lost: Callable[[str], Awaitable[bool]] | None = None,
    progress: Callable[[Progress], None] | None = None,
    progress_every_s: float = 1.0,
) -> RunSummary:
    """One run to its end; a lost link pauses it until ``on_link_lost`` says go on.

    ``progress`` is told where the run is every ``progress_every_s`` on the run's clock
    (a real robot's 95 s should not pass in silence).
    """
    clock = clock or ManualClock()
    session = RunSession(source, config, clock, hub or TelemetryHub(), run_id=1)
    reporter: asyncio.Task[None] | None = None
    try:
        await session.open()
        if progress is not None:
            reporter = asyncio.create_task(_report(session, clock, progress, progress_every_s))
        try:
            while True:
                try:
                    outcome = await session.run()
                    break
                except LinkLost as lost:
                    await _pause_until_resumed(session, str(lost), on_link_lost)
        except Exception as exc:  # an actor failed or the link is gone: report it
            summary = run_summary(session, Outcome.ERROR)
            summary["error"] = f"{type(exc).__name__}: {exc}"
            _publish(session, summary)
            return summary
        summary = run_summary(session, outcome)
        _publish(session, summary)
        summary["ascii_map"] = map_ascii(session.agent.map, session.agent.ctx.cell)
        return summary
    finally:
        if reporter is not None:
            reporter.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await reporter
        await session.close()


def _publish(session: RunSession, summary: RunSummary) -> None:
    """The ``summary`` message too, for whoever listens (nobody, in most headless runs)."""
    if session.hub.subscriber_count:
        session.hub.publish(summary_message(session, summary))


def progress_of(session: RunSession) -> Progress:
    agent = session.agent
    return Progress(
        agent.ctx.phase.value,
        agent.explore_cells,
        agent.return_cells,
        session.arbiter.elapsed if session.arbiter else 0.0,
    )


async def _report(
    session: RunSession, clock: Clock, progress: Callable[[Progress], None], every_s: float
) -> None:
    while True:
        await clock.sleep(every_s)
        progress(progress_of(session))


_RELINK_WAIT_S = 10.0  # after the user says go on, how long to wait for the link to come back


async def _pause_until_resumed(
    session: RunSession, reason: str, ask: Callable[[str], Awaitable[bool]] | None
) -> None:
    """Ask until the run may go on and the link is live again; re-raise LinkLost if not."""
    while True:
        if ask is None or not await ask(reason):
            raise LinkLost(reason)
        if not await session.wait_live(_RELINK_WAIT_S):
            reason = "the robot is still not answering"
            continue
        try:
            await session.resume()
            return
        except RobotConnectionError as exc:
            reason = str(exc)
