"""The mapper actor: listens for map changes and publishes the map for the viewers.

Rendering the map is the costly part of telemetry, so it happens here, off the
control loop, and a burst of changes collapses into one update (its mailbox
keeps only the newest version).
"""

from __future__ import annotations

from pathfinder.agent.step import Agent
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import MapMessage


def map_message(agent: Agent, run_id: int, t: float) -> MapMessage:
    ctx = agent.ctx
    path = [list(ctx.cell), *[list(c) for c in ctx.path]] if ctx.path else []
    return {
        "type": "map",
        "run_id": run_id,
        "t": t,
        "version": agent.map.version,
        "map": agent.map.to_json(),
        "path": path,
        "visited": [list(c) for c in dict.fromkeys(agent.trail)],
        "phase": ctx.phase.value,
    }


class MapperActor:
    def __init__(
        self, agent: Agent, inbox: Mailbox[int], hub: TelemetryHub, run_id: int, clock_t
    ) -> None:
        self.agent = agent
        self.inbox = inbox
        self.hub = hub
        self.run_id = run_id
        self.clock_t = clock_t
        self.published = 0

    async def run(self) -> None:
        while True:
            await self.inbox.get()
            if self.hub.subscriber_count:
                self.hub.publish(map_message(self.agent, self.run_id, self.clock_t()))
                self.published += 1
