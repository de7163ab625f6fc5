"""The filter actor: observations in, Perceptions out (the paper's sensor module).

Pose offsets reported by CorrectPosition arrive on their own mailbox and are
applied before the next observation, so every later reading includes them.
A robot without odometry is dead-reckoned from the commands the slewer sent:
those arrive on a third mailbox, and the last one before an observation is
the one that drove the robot into it.
"""

from __future__ import annotations

from dataclasses import fields, is_dataclass

from pathfinder.agent.sensor_filters import SensorFilter
from pathfinder.runtime.actor_messages import Filtered, Reading
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import SensorsMessage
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
        commands: Mailbox[tuple[int, int]] | None = None,
    ) -> None:
        self.filter = sensor_filter
        self.commands = commands
        self.inbox = inbox
        self.offsets = offsets
        self.out = out
        self.hub = hub
        self.run_id = run_id
        self.names = tuple(s.name for s in sensor_filter.robot.ir_sensors)

    async def run(self) -> None:
        while True:
            reading = await self.inbox.get()
            for offset in self.offsets.drain():
                self.filter.report_offset(offset)
            if self.commands is not None:
                for left, right in self.commands.drain():
                    self.filter.commanded(left, right)
            p = self.filter.update(reading.observation)
            self.out.put(Filtered(p, reading.wall))
            if self.hub.subscriber_count:
                raw = reading.observation.raw
                names = self.names
                message: SensorsMessage = {
                    "type": "sensors",
                    "run_id": self.run_id,
                    "t": p.t,
                    "raw": raw_fields(raw),  # type: ignore[typeddict-item]
                    "filtered": {
                        "ir_cm": dict(zip(names, p.ir_cm, strict=True)),  # type: ignore[typeddict-item]
                        "ground": [g >= 0.5 for g in p.ground],
                        "odometry": {
                            "x": p.pose_avg.x,
                            "y": p.pose_avg.y,
                            "theta": p.pose_avg.theta,
                        },
                    },
                }
                self.hub.publish(message)


_RAW_FIELDS: dict[type, tuple[str, ...]] = {}
_NOT_RAW = ("received_s", "boot_id", "t_ms", "battery_dv")


def raw_fields(raw: object) -> dict[str, object]:
    """The source's own record as a flat dict of its numbers, for the dashboard's raw view."""
    if raw is None:
        return {}
    kind = type(raw)
    names = _RAW_FIELDS.get(kind)
    if names is None:
        if is_dataclass(raw):
            names = tuple(
                f.name
                for f in fields(raw)
                if f.name not in _NOT_RAW and isinstance(getattr(raw, f.name), int | float | bool)
            )
        else:
            names = ()
        _RAW_FIELDS[kind] = names
    return {name: getattr(raw, name) for name in names}
