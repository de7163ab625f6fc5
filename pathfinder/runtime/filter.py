"""The filter actor: SENSORS frames in, Perceptions out (the paper's sensor module).

Pose offsets reported by CorrectPosition arrive on their own mailbox and are
applied before the next frame, so every later reading includes them.
"""

from __future__ import annotations

from pathfinder.agent.sensor_filters import SensorFilter
from pathfinder.runtime.actor_messages import Filtered, Reading
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import RAW_SENSOR_FIELDS, SensorsMessage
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
    ) -> None:
        self.filter = sensor_filter
        self.inbox = inbox
        self.offsets = offsets
        self.out = out
        self.hub = hub
        self.run_id = run_id

    async def run(self) -> None:
        while True:
            reading = await self.inbox.get()
            for offset in self.offsets.drain():
                self.filter.report_offset(offset)
            p = self.filter.update(reading.frame)
            self.out.put(Filtered(p, reading.wall))
            if self.hub.subscriber_count:
                f = reading.frame
                left, front, right = p.ir_cm
                message: SensorsMessage = {
                    "type": "sensors",
                    "run_id": self.run_id,
                    "t": p.t,
                    "raw": {k: getattr(f, k) for k in RAW_SENSOR_FIELDS},  # type: ignore[typeddict-item]
                    "filtered": {
                        "ir_cm": {"left": left, "front": front, "right": right},
                        "ground": [g >= 0.5 for g in p.ground],
                        "odometry": {
                            "x": p.pose_avg.x,
                            "y": p.pose_avg.y,
                            "theta": p.pose_avg.theta,
                        },
                    },
                }
                self.hub.publish(message)
