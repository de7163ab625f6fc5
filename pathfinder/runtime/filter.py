"""The filter actor: observations in, Perceptions out (the paper's sensor module).

Pose offsets reported by CorrectPosition arrive on their own mailbox and are
applied before the next observation, so every later reading includes them.
A robot without odometry is dead-reckoned from the commands the slewer sent:
those arrive on a third mailbox, and the last one before an observation is
the one that drove the robot into it.
"""

from __future__ import annotations

from pathfinder.agent.sensor_filters import SensorFilter
from pathfinder.runtime.actor_messages import Filtered, Reading
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import sensors_message
from pathfinder.types import Pose


class FilterActor:
    def __init__(
        self,
        sensor_filter: SensorFilter,
        inbox: Mailbox[Reading],
        offsets: Mailbox[Pose],
        out: Mailbox[Filtered],
        hub: TelemetryHub,
        run_id: int,
        sensor_names: tuple[str, ...],
        commands: Mailbox[tuple[int, int]] | None = None,
    ) -> None:
        self.filter = sensor_filter
        self.inbox = inbox
        self.offsets = offsets
        self.out = out
        self.hub = hub
        self.run_id = run_id
        self.sensor_names = sensor_names  # the profile's, in its order: how ir_cm is keyed
        self.commands = commands

    async def run(self) -> None:
        get, offsets, commands, put, hub = (
            self.inbox.get,
            self.offsets,
            self.commands,
            self.out.put,
            self.hub,
        )
        sensor_filter = self.filter
        update = sensor_filter.update
        while True:
            reading = await get()
            if offsets:
                for offset in offsets.drain():
                    sensor_filter.report_offset(offset)
            if commands is not None:
                for left, right in commands.drain():
                    sensor_filter.commanded(left, right)
            observation = reading.observation
            p = update(observation)
            put(Filtered(p, reading.wall))
            if hub.subscriber_count:
                self.hub.publish(
                    sensors_message(
                        self.run_id,
                        p.t,
                        self.sensor_names,
                        p.ir_cm,
                        p.ground,
                        p.pose_avg,
                        observation.raw,
                    )
                )
