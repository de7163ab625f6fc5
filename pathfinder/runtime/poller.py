"""The sensor poller: the one reader of the robot connection.

It stamps each frame with the wall clock (for latency figures only: control
decisions use the injected clock) and hands it to the filter.  A lost link
surfaces here as ``LinkLost`` and ends the run's task group.
"""

from __future__ import annotations

import time

from pathfinder.connection import LinkState, RobotConnection
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.runtime.messages import Reading
from pathfinder.runtime.telemetry import TelemetryHub

_LINK_EVERY = 25  # frames: once a second at the 40 ms cycle


class SensorPoller:
    def __init__(
        self, connection: RobotConnection, out: Mailbox[Reading], hub: TelemetryHub
    ) -> None:
        self.connection = connection
        self.out = out
        self.hub = hub
        self.frames = 0
        self.boot_id: int | None = None
        self._link_state: LinkState | None = None

    async def run(self) -> None:
        while True:
            frame = await self.connection.read_frame()
            self.frames += 1
            self.out.put(Reading(frame, time.perf_counter()))
            self._publish_link()

    def _publish_link(self) -> None:
        """On every change of link state, and once every ``_LINK_EVERY`` frames for the counters."""
        if not self.hub.subscriber_count:
            return
        status = self.connection.status()
        if status.state is not self._link_state or self.frames % _LINK_EVERY == 0:
            self._link_state = status.state
            self.hub.publish({"type": "link", "status": status.to_json()})
