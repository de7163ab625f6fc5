"""What travels between the actors, in the direction robot → poller → filter → arbiter → slewer."""

from __future__ import annotations

from dataclasses import dataclass

from pathfinder.agent.motion import WheelTargets
from pathfinder.agent.sensor_filters import Perception
from pathfinder.connection import Indicators, Observation
from pathfinder.records import quick_init


@quick_init
@dataclass(frozen=True, slots=True)
class Reading:
    """An observation as the poller received it; ``wall`` is perf_counter time, for latency only."""

    observation: Observation
    wall: float


@quick_init
@dataclass(frozen=True, slots=True)
class Filtered:
    perception: Perception
    wall: float


@quick_init
@dataclass(frozen=True, slots=True)
class MotorRequest:
    targets: WheelTargets
    t: float  # robot time of the perception it answers
    wall: float
    immediate: bool = False  # stop now, past the slew limiter (stale data, obstacles.halt_cm)
    indicators: Indicators | None = None  # the run's signals (LEDs), None: unchanged
