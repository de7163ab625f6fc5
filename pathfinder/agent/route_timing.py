"""How long a route will take the robot: the time budget's estimates.

A competitor's question before every leg is "can I still do this and be home
in time?".  The answer needs a time per route, not a cell count: the robot
runs a straight at cruise speed but pays for every start, stop and turn.  The
estimate follows the motion module's own model — straights accelerate at the
slew limit, brake with ``brake_share`` of it, turns in place spin up and down
the same way — and is then stretched by ``BudgetConfig.estimate_factor``, so
it errs on the slow side (it is a promise to be home, not a forecast).

A route is timed with the settings it is driven with: the way home and back
to the target with the known-route profile (``motion.known_route``), a leg to
an unknown side with the exploring ones.  Timed with the exploring settings
while driven with the known-route ones, the estimate came to 1.40 × the actual
return and cut proofs short early; modelled alike, it is a median 0.98 × the
actual, so the stretch is 1.15 rather than 1.4.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from pathfinder.agent.config import BudgetConfig, KnownRouteConfig, MotionConfig
from pathfinder.config import FULL_SPEED, RobotConfig
from pathfinder.types import Cell, Heading

_OFF = KnownRouteConfig(enabled=False)


@dataclass(frozen=True, slots=True)
class RouteTimer:
    cell_m: float
    cruise_mps: float
    accel_mps2: float  # what the slew limiter allows
    brake_mps2: float  # what the braking profiles plan with
    half_base_m: float
    turn_max_mps: float  # wheel speed of a fast in-place turn
    corner_mps: float  # round a corner's half-cell arc
    factor: float
    known: RouteTimer | None = None  # the known-route profile's timer (motion.known_route)

    @classmethod
    def for_robot(
        cls, motion: MotionConfig, robot: RobotConfig, budget: BudgetConfig, cell_m: float
    ) -> RouteTimer:
        known = None
        if motion.known_route.enabled:
            profile = motion.for_known_route()
            if profile is not motion:
                known = cls.for_robot(
                    profile.model_copy(update={"known_route": _OFF}), robot, budget, cell_m
                )
        units_per_mps = FULL_SPEED / robot.max_speed_mps
        accel = motion.slew_step / (robot.cycle_ms / 1000.0) / units_per_mps
        # Round the half-cell arc the outer wheel runs (1 + half the base / radius) × the
        # corner speed, and never beyond full speed.
        outer = 1.0 + robot.wheel_base_m / cell_m
        return cls(
            cell_m=cell_m,
            cruise_mps=motion.cruise / units_per_mps,
            accel_mps2=accel,
            brake_mps2=accel * motion.brake_share,
            half_base_m=robot.wheel_base_m / 2,
            turn_max_mps=motion.rotate_max / units_per_mps,
            corner_mps=min(motion.corner_speed, motion.cruise, FULL_SPEED / outer) / units_per_mps,
            factor=budget.estimate_factor,
            known=known,
        )

    def straight_s(self, distance_m: float, v_in: float = 0.0, v_out: float = 0.0) -> float:
        """Over ``distance_m`` from speed ``v_in`` to ``v_out``: accelerate, cruise, brake."""
        if distance_m <= 0:
            return 0.0
        a, b, v = self.accel_mps2, self.brake_mps2, self.cruise_mps
        ramps = (v * v - v_in * v_in) / (2 * a) + (v * v - v_out * v_out) / (2 * b)
        if ramps >= distance_m:  # never reaches cruise
            peak = math.sqrt((2 * a * b * distance_m + b * v_in**2 + a * v_out**2) / (a + b))
            peak = max(peak, v_in, v_out)
            return (peak - v_in) / a + (peak - v_out) / b
        return (v - v_in) / a + (v - v_out) / b + (distance_m - ramps) / v

    def turn_s(self, quarter_turns: int) -> float:
        """An in-place turn of ``quarter_turns`` × 90°, rest to rest."""
        if quarter_turns == 0:
            return 0.0
        wheel_m = abs(quarter_turns) * math.pi / 2 * self.half_base_m
        a, b, v = self.accel_mps2, self.brake_mps2, self.turn_max_mps
        ramps = v * v / (2 * a) + v * v / (2 * b)
        if ramps >= wheel_m:
            peak = math.sqrt(2 * wheel_m / (1 / a + 1 / b))
            return peak / a + peak / b
        return v / a + v / b + (wheel_m - ramps) / v

    def route_s(
        self, cells: Sequence[Cell], heading: Heading | None = None, *, known: bool = True
    ) -> float:
        """Seconds to drive ``cells`` (the first is where the robot is, facing ``heading``).

        ``known``: the route runs through mapped cells (home, back to the target) and is
        driven with the known-route profile; a leg to an unknown side is not.

        A route is driven as FollowPath drives it: a turn on the spot first if
        the robot faces another way, then straights that brake only to the
        corner speed, joined by quarter circles of half a cell taken at that
        speed; a U-turn stops and turns on the spot.
        """
        if known and self.known is not None:
            return self.known.route_s(cells, heading, known=False)
        if len(cells) < 2:
            return 0.0
        steps = [Heading.between(a, b) for a, b in itertools.pairwise(cells)]
        total = 0.0
        if heading is not None and steps[0] is not heading:
            total += self.turn_s(2 if steps[0] is heading.opposite else 1)
        runs: list[list] = []  # [cells, heading]
        for step in steps:
            if runs and runs[-1][1] is step:
                runs[-1][0] += 1
            else:
                runs.append([1, step])
        half = self.cell_m / 2
        v_in = 0.0
        for i, (length, step) in enumerate(runs):
            last = i == len(runs) - 1
            u_turn = not last and runs[i + 1][1] is step.opposite
            corner_after = not last and not u_turn
            corner_before = v_in > 0
            distance = length * self.cell_m - half * (corner_before + corner_after)
            v_out = self.corner_mps if corner_after else 0.0
            total += self.straight_s(max(0.0, distance), v_in, v_out)
            if u_turn:
                total += self.turn_s(2)
            elif corner_after:
                total += (math.pi / 2 * half) / self.corner_mps
            v_in = v_out
        return total * self.factor
