"""The motor slewer: wheel targets in, slew-limited MOTORS out, once per control cycle.

It is the only writer of motor commands during a run, and it writes from the
control cycle itself (never from a keep-alive timer), as the link protocol
requires: if the runtime stalls, the robot's watchdog stops the wheels.
"""

from __future__ import annotations

import time

from pathfinder.agent.motion import SlewLimiter
from pathfinder.connection import Indicators, RobotConnection
from pathfinder.runtime.actor_messages import MotorRequest
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import MotorsMessage


class MotorSlewer:
    def __init__(
        self,
        slew: SlewLimiter,
        inbox: Mailbox[MotorRequest],
        connection: RobotConnection,
        hub: TelemetryHub,
        run_id: int,
        ttl_ms: int,
        commands: Mailbox[tuple[int, int]] | None = None,
    ) -> None:
        self.commands = commands  # dead reckoning's copy of what was sent
        self.slew = slew
        self.inbox = inbox
        self.connection = connection
        self.hub = hub
        self.run_id = run_id
        self.ttl_ms = ttl_ms
        self.sent = 0
        self.latencies: list[float] = []  # seconds from frame received to MOTORS written
        self.command = (0, 0)
        self.indicators: Indicators | None = None

    async def run(self) -> None:
        get, slew, connection, commands, hub = (
            self.inbox.get,
            self.slew,
            self.connection,
            self.commands,
            self.hub,
        )
        send, latencies, wall = connection.send_motors, self.latencies, time.perf_counter
        while True:
            req = await get()
            if req.immediate:  # acting on old data is worse than a hard stop
                slew.reset()
            left, right = slew.update(req.targets)
            indicators = req.indicators
            # The agent hands the same Indicators object on until the phase changes: the
            # identity test spares the field-by-field comparison on almost every cycle.
            if (
                indicators is not None
                and indicators is not self.indicators
                and indicators != self.indicators
            ):
                self.indicators = indicators
                connection.indicate(indicators)  # goes out with these motors
            if commands is not None:  # before sending: the next observation follows it
                commands.put((left, right))
            await send(left, right, self.ttl_ms)
            self.sent += 1
            self.command = (left, right)
            if len(latencies) < 200_000:
                latencies.append(wall() - req.wall)
            if hub.subscriber_count:
                message: MotorsMessage = {
                    "type": "motors",
                    "run_id": self.run_id,
                    "t": req.t,
                    "target": [req.targets.left, req.targets.right],
                    "command": [left, right],
                }
                self.hub.publish(message)
