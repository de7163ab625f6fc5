"""The behaviour arbiter actor: Perceptions in, wheel targets out.

It runs the agent once per perception, forwards pose offsets back to the
filter, tells the mapper when the map changed, and ends the run when the
agent is done or the robot time runs out.  Sensor data older than the
configured limit (200 ms) is not acted on: the robot is told to stand still.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.figures import BudgetStatus, PhaseTimes
from pathfinder.agent.motion import STOP
from pathfinder.agent.step import Agent
from pathfinder.clock import Clock
from pathfinder.results import Outcome
from pathfinder.runtime.actor_messages import Filtered, MotorRequest
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.runtime.run_config import RuntimeConfig
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import ArbiterMessage, BudgetJSON, PhaseTimesJSON, log_message
from pathfinder.types import Pose


class ArbiterActor:
    def __init__(
        self,
        agent: Agent,
        inbox: Mailbox[Filtered],
        out: Mailbox[MotorRequest],
        offsets: Mailbox[Pose],
        map_events: Mailbox[int],
        hub: TelemetryHub,
        clock: Clock,
        config: RuntimeConfig,
        stale_after_s: float,
        run_id: int,
        truth_pose: Callable[[], Pose] | None = None,
    ) -> None:
        self.agent = agent
        self.inbox = inbox
        self.out = out
        self.offsets = offsets
        self.map_events = map_events
        self.hub = hub
        self.clock = clock
        self.config = config
        self.stale_after_s = stale_after_s
        self.run_id = run_id
        self.truth_pose = truth_pose
        self.cycles = 0
        self.stale_cycles = 0
        self.t = 0.0
        self.t0: float | None = None
        self.outcome: Outcome | None = None
        self.done = asyncio.Event()
        arena = agent.arena
        # The competition's limit, when there is one, is also when the run ends.
        budget = agent.config.budget.time_limit_s
        self.time_limit = budget if budget is not None else config.time_limit(arena.area_cells)
        self._path_key: tuple[int, int, int] = (0, 0, 0)

    async def run(self) -> None:
        get, put, now, hub = self.inbox.get, self.out.put, self.clock.now, self.hub
        agent = self.agent
        step = agent.step
        while True:
            item = await get()
            p = item.perception
            if self.t0 is None:
                self.t0 = p.t  # a real robot's clock counts from its boot, not from our start
            self.t = p.t
            if now() - p.received_s > self.stale_after_s:
                self.stale_cycles += 1
                put(MotorRequest(STOP, p.t, item.wall, immediate=True))
                continue
            decision = step(p)
            self.cycles += 1
            for offset in decision.offsets:
                self.offsets.put(offset)
            put(MotorRequest(decision.targets, p.t, item.wall, decision.halt, decision.indicators))
            ctx = agent.ctx
            path_key = (ctx.path_version, len(ctx.path))
            if decision.map_changed or path_key != self._path_key:
                self._path_key = path_key
                self.map_events.put(agent.map.version)
            if hub.subscriber_count:
                self._publish(decision, p.t)
            if self.outcome is None:
                if ctx.phase.finished:
                    self.outcome = (
                        Outcome.HOME if ctx.phase is Phase.HOME else Outcome.TARGET_NOT_FOUND
                    )
                elif p.t - self.t0 >= self.time_limit:
                    self.outcome = Outcome.TIMEOUT
                if self.outcome is not None:
                    self.done.set()

    @property
    def elapsed(self) -> float:
        """Robot time since this run's first perception."""
        return 0.0 if self.t0 is None else self.t - self.t0

    def _publish(self, decision, t: float) -> None:
        agent = self.agent
        pose = agent.arena.report_pose(agent.ctx.pose)  # the map's frame, as the map messages
        true = self.truth_pose() if self.truth_pose else None
        if true is not None:
            true = agent.arena.report_pose(true)
        message: ArbiterMessage = {  # type: ignore[typeddict-item]  # the snapshot's keys
            "type": "arbiter",
            "run_id": self.run_id,
            "t": t,
            **decision.snapshot.to_json(),
            "pose": {"x": pose.x, "y": pose.y, "theta": pose.theta},
            "cell": list(agent.map.report(agent.ctx.cell)),
            "budget": budget_json(self.agent.budget_status()),
            "true_pose": None if true is None else {"x": true.x, "y": true.y, "theta": true.theta},
        }
        self.hub.publish(message)
        for line in decision.logs:
            self.hub.publish(log_message(self.run_id, t, line))


def _round(value: float | None, digits: int) -> float | None:
    return None if value is None else round(value, digits)


def phase_times_json(times: PhaseTimes) -> PhaseTimesJSON:
    return {
        "to_target_s": _round(times.to_target_s, 3),
        "proving_s": _round(times.proving_s, 3),
        "return_s": _round(times.return_s, 3),
    }


def budget_json(status: BudgetStatus) -> BudgetJSON:
    """The ``budget`` of each ``arbiter`` message (the agent's figures; the rounding is shown)."""
    return {
        "elapsed_s": round(status.elapsed_s, 2),
        "limit_s": status.limit_s,
        "left_s": _round(status.left_s, 2),
        "home_estimate_s": _round(status.home_estimate_s, 1),
        "fits": status.fits,
        "proof": status.proof.value if status.proof is not None else None,
        "recoveries": status.recoveries,
        **phase_times_json(status.phases),
    }
