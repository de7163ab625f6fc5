"""The mapper actor: listens for map changes and publishes the map for the viewers.

Rendering the map is the costly part of telemetry, so it happens here, off the
control loop, and a burst of changes collapses into one update (its mailbox
keeps only the newest version); updates carry only what changed.
"""

from __future__ import annotations

from pathfinder.agent.step import Agent
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.runtime.map_delta import MapDeltas
from pathfinder.runtime.run_config import RuntimeConfig
from pathfinder.telemetry.hub import TelemetryHub


class MapperActor:
    def __init__(
        self,
        agent: Agent,
        inbox: Mailbox[int],
        hub: TelemetryHub,
        run_id: int,
        clock_t,
        full_every_s: float = RuntimeConfig().map_full_every_s,
    ) -> None:
        self.agent = agent
        self.deltas = MapDeltas(agent, run_id, full_every_s)
        self.inbox = inbox
        self.hub = hub
        self.run_id = run_id
        self.clock_t = clock_t
        self.published = 0

    async def run(self) -> None:
        while True:
            await self.inbox.get()
            self.publish_now(self.clock_t())

    def publish_now(self, t: float) -> None:
        """The map as it is now (full or the changes); also at connect and at the end of a run."""
        if self.hub.subscriber_count:
            self.hub.publish(self.deltas.message(t))
            self.published += 1
        else:
            self.deltas.invalidate()  # whoever subscribes next needs the whole map
