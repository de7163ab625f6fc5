"""The sensor poller: the one reader of the robot connection.

It stamps each observation with the wall clock (for latency figures only: control
decisions use the injected clock) and hands it to the filter.  A lost link
surfaces here as ``LinkLost`` and ends the run's task group.
"""

from __future__ import annotations

import time

from pathfinder.connection import RobotConnection
from pathfinder.runtime.actor_messages import Reading
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.telemetry.hub import TelemetryHub


class SensorPoller:
    def __init__(
        self, connection: RobotConnection, out: Mailbox[Reading], hub: TelemetryHub
    ) -> None:
        self.connection = connection
        self.out = out
        self.hub = hub
        self.frames = 0

    async def run(self) -> None:
        read, put, wall = self.connection.read_observation, self.out.put, time.perf_counter
        while True:
            observation = await read()
            self.frames += 1
            put(Reading(observation, wall()))
