"""Start, stop, reset and e-stop of runs, as an explicit state machine.

The controller is what the REST API and the CLI drive.  Like starlette's
``WebSocketState`` it refuses illegal transitions with a reason instead of
guessing (start while running, reset while running), which the API answers
with 409.  Each run is a ``RunSession``; the controller owns the one task that
drives it, and cancels it on stop.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
from enum import StrEnum
from typing import Any

from pathfinder.clock import Clock, MonotonicClock
from pathfinder.connection import LinkLost, RobotConnectionError
from pathfinder.results import Outcome
from pathfinder.runtime import views
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.run_session import RunSession
from pathfinder.runtime.source import RobotSource
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import StateMessage, log_message

log = logging.getLogger(__name__)


class RunState(StrEnum):
    IDLE = "idle"  # ready; nothing has moved since the last reset
    RUNNING = "running"
    STOPPED = "stopped"  # stopped by the user; start resumes, reset starts over
    PAUSED = "paused"  # the link was lost: motors at zero until the user starts again
    FINISHED = "finished"  # home, target not found, or timed out
    ESTOPPED = "estopped"  # emergency stop latched; only reset leaves it
    FAILED = "failed"  # an actor failed; the error is in the state


_ALLOWED: dict[str, frozenset[RunState]] = {
    "start": frozenset({RunState.IDLE, RunState.STOPPED, RunState.PAUSED}),
    "stop": frozenset({RunState.RUNNING, RunState.PAUSED}),
    "reset": frozenset(set(RunState) - {RunState.RUNNING}),
    "estop": frozenset(RunState),
    "configure": frozenset(set(RunState) - {RunState.RUNNING, RunState.PAUSED}),
}


class IllegalTransition(RuntimeError):
    """The requested action is not allowed in the current state (HTTP 409)."""

    def __init__(self, action: str, state: RunState) -> None:
        hint = {
            RunState.RUNNING: "stop the run first",
            RunState.FINISHED: "the run has finished; reset to start a new one",
            RunState.ESTOPPED: "the emergency stop is latched; reset to clear it",
            RunState.FAILED: "the run failed; reset to start a new one",
            RunState.PAUSED: "the link was lost; start to resume or stop",
        }.get(state, "")
        super().__init__(f"cannot {action} while {state.value}" + (f": {hint}" if hint else ""))
        self.action = action
        self.state = state


class Controller:
    """Owns the current session and the task that drives it."""

    def __init__(
        self,
        source: RobotSource,
        config: RunConfig | None = None,
        *,
        clock: Clock | None = None,
        hub: TelemetryHub | None = None,
    ) -> None:
        self.source = source
        self.config = config or RunConfig()
        self.clock = clock or MonotonicClock()
        self.hub = hub or TelemetryHub()
        self.state = RunState.IDLE
        self.error: str | None = None
        self._run_ids = itertools.count(1)
        self.run_id = next(self._run_ids)
        self._session: RunSession | None = None
        self._opening: RunSession | None = None  # being connected by start()
        self._keep_connected = False  # prepare() was asked for: reconnect after every reset
        self._task: asyncio.Task[None] | None = None
        self._lock = asyncio.Lock()
        self._estops = 0  # e-stops so far: a reset that saw one arrive while it ran keeps it

    # -- transitions --------------------------------------------------------

    def _require(self, action: str) -> None:
        if self.state not in _ALLOWED[action]:
            raise IllegalTransition(action, self.state)

    def _set(self, state: RunState, reason: str = "") -> None:
        if self.state is RunState.ESTOPPED and state is not RunState.ESTOPPED and reason != "reset":
            return  # only a reset leaves the e-stop, whatever finished in the meantime
        self.state = state
        message: StateMessage = {
            "type": "state",
            "state": state.value,
            "run_id": self.run_id,
            "reason": reason,
        }
        self.hub.publish(message)

    async def start(self) -> None:
        async with self._lock:
            self._require("start")
            if self._session is None:
                session = RunSession(self.source, self.config, self.clock, self.hub, self.run_id)
                self._opening = session
                try:
                    await session.open()
                except BaseException:
                    await session.close()  # a robot that cannot be reached leaves nothing open
                    raise
                finally:
                    self._opening = None
                self._session = session
            else:
                await self._session.resume()
            if self.state is RunState.ESTOPPED:  # pressed while we were connecting or arming
                await self._session.estop()
                raise IllegalTransition("start", self.state)
            self.error = None
            self._task = asyncio.create_task(self._drive(self._session), name="session")
            self._set(RunState.RUNNING)

    async def prepare(self) -> None:
        """Connect to the robot now, without arming it, so its link shows before start.

        For a real robot at the arena: the pill says *live* before anyone
        presses start.  A robot that cannot be reached yet is logged, not
        raised; start tries again.
        """
        async with self._lock:
            self._keep_connected = True
            await self._prepare_locked()

    async def _prepare_locked(self) -> None:
        if self._session is not None or self.state is not RunState.IDLE:
            return
        session = RunSession(self.source, self.config, self.clock, self.hub, self.run_id)
        try:
            await session.connect()
        except RobotConnectionError as exc:
            await session.close()
            reason = f"the robot cannot be reached yet: {exc}"
            self.hub.publish(log_message(self.run_id, 0.0, reason, "warning"))
            return
        self._session = session

    async def stop(self) -> None:
        async with self._lock:
            self._require("stop")
            await self._cancel_task()
            if self._session is not None:
                await self._session.halt()
                self._summarise(self._session, Outcome.STOPPED)
            self._set(RunState.STOPPED, "stopped by the user")

    async def reset(self) -> None:
        async with self._lock:
            self._require("reset")
            estops = self._estops
            await self._cancel_task()
            if self._session is not None:
                if self.state is RunState.ESTOPPED:
                    await self._session.clear_estop()
                await self._session.close()
                self._session = None
            if self._estops != estops:  # pressed while this reset was under way: it holds
                return
            self.error = None
            self.run_id = next(self._run_ids)
            self._set(RunState.IDLE, "reset")
            if self._keep_connected:
                await self._prepare_locked()

    async def estop(self) -> None:
        """Always allowed and idempotent: motors stop at once and stay stopped.

        The state changes before anything is awaited, so a start or stop that
        is half-way through sees it and cannot undo it; a reset half-way
        through keeps it too (only a reset that starts after it clears it).
        """
        self._estops += 1
        was = self.state
        self._set(RunState.ESTOPPED, "emergency stop")
        await self._cancel_task()  # no control cycle may send another MOTORS
        for session in (self._session, self._opening):
            if session is not None:
                reason = await session.estop()
                if reason != "emergency stop":
                    self.error = reason
                    self._set(RunState.ESTOPPED, reason)
        if was in (RunState.RUNNING, RunState.PAUSED) and self._session is not None:
            self._summarise(self._session, Outcome.ESTOPPED)

    def configure(self, source: RobotSource) -> None:
        """Swap the robot source (e.g. a new simulated maze); only while not moving."""
        self._require("configure")
        if self._session is not None:
            raise IllegalTransition("configure", self.state)
        self.source = source

    async def aclose(self) -> None:
        await self._cancel_task()
        if self._session is not None:
            await self._session.close()
            self._session = None

    async def wait_finished(self) -> None:
        """Wait until the driving task has ended (finished, failed or paused)."""
        if self._task is not None:
            with contextlib.suppress(asyncio.CancelledError):
                await asyncio.shield(self._task)

    # -- the driving task ---------------------------------------------------

    async def _drive(self, session: RunSession) -> None:
        try:
            outcome = await session.run()
        except asyncio.CancelledError:
            raise
        except LinkLost as exc:
            await session.halt()
            self._set(RunState.PAUSED, f"link lost: {exc}")
        except Exception as exc:  # an actor failed: stop cleanly and say why
            log.exception("run failed")
            self.error = f"{type(exc).__name__}: {exc}"
            with contextlib.suppress(Exception):
                await session.halt()
            self._summarise(session, Outcome.ERROR, self.error)
            self._set(RunState.FAILED, self.error)
        else:
            self._summarise(session, outcome)
            self._set(RunState.FINISHED, outcome)

    def _summarise(self, session: RunSession, outcome: Outcome, error: str | None = None) -> None:
        """Publish the run's ``summary``; a failure here is logged and never stops the run."""
        if session.arbiter is None:  # never driven: nothing to summarise
            return
        try:
            views.publish_summary(session, outcome, error)
        except Exception:
            log.exception("the run's summary could not be made")

    async def _cancel_task(self) -> None:
        task, self._task = self._task, None
        if task is not None and not task.done():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    # -- views --------------------------------------------------------------

    @property
    def session(self) -> RunSession | None:
        return self._session

    def snapshot(self) -> views.Snapshot:
        """Everything ``GET /api/state`` shows."""
        run = (
            views.run_snapshot(self._session)
            if self._session is not None
            else views.idle_snapshot(self.source, self.config, self.run_id)
        )
        return views.snapshot(self.state.value, self.run_id, self.error, self.source, run)

    def render_map(self, fmt: views.MapFormat, truth: bool = False) -> Any:
        if self._session is not None:
            return views.render_map(self._session, fmt, truth=truth)
        return views.render_blank(self.source, fmt, truth=truth)
