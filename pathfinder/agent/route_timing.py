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
from dataclasses import dataclass, replace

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
    diagonals: bool = False  # staircases on the diagonal (motion.known_route.diagonals)
    eighth_m: float = 0.0  # radius of the turns onto and off a diagonal
    diagonal_corners: int = 3  # the fewest corners a staircase needs to be one
    wide_m: float = 0.0  # the widest arc of a corner with long straights either side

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
                known = replace(known, wide_m=motion.known_route.corner_radius_cells * cell_m)
                if motion.known_route.diagonals:
                    stairs = motion.known_route
                    known = replace(
                        known,
                        diagonals=True,
                        eighth_m=stairs.diagonal_turn_cells * cell_m,
                        diagonal_corners=stairs.diagonal_corners,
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
        stairs = self._staircases(runs, self.diagonal_corners) if self.diagonals else {}
        cut = self.eighth_m * math.tan(math.pi / 8)  # where an eighth turn meets its lines
        v_eighth = 0.0
        if stairs:
            v_eighth = self._arc_mps(self.eighth_m)
        ends = set(stairs.values())
        v_in = trim_in = 0.0
        r = half
        i = 0
        while i < len(runs):
            length, step = runs[i]
            last = i == len(runs) - 1
            u_turn = not last and runs[i + 1][1] is step.opposite
            corner_after = not last and not u_turn
            diagonal = stairs.get(i + 1) if corner_after else None  # its last corner
            if diagonal is not None:
                trim_out, v_out = half + cut, v_eighth
            elif corner_after:
                # RouteDriver's: as wide as the straights either side hold, up to wide_m
                r = half
                if self.wide_m > half and i not in ends and (i + 2) not in stairs:
                    before = length * self.cell_m - (trim_in if trim_in else half)
                    after = runs[i + 1][0] * self.cell_m - half
                    r = max(half, min(self.wide_m, before, after))
                trim_out, v_out = r, self._arc_mps(r)
            else:
                trim_out, v_out = 0.0, 0.0
            distance = length * self.cell_m - trim_in - trim_out
            total += self.straight_s(max(0.0, distance), v_in, v_out)
            if diagonal is not None:
                # onto the diagonal, along it through the corner cells, off it
                along = (diagonal - i) * self.cell_m / math.sqrt(2) - 2 * cut
                total += 2 * (math.pi / 4 * self.eighth_m) / v_eighth
                total += self.straight_s(max(0.0, along), v_eighth, v_eighth)
                i, v_in, trim_in = diagonal, v_eighth, half + cut  # on with the run after it
                continue
            if u_turn:
                total += self.turn_s(2)
            elif corner_after:
                total += (math.pi / 2 * r) / v_out
            v_in, trim_in = v_out, (r if corner_after else 0.0)
            i += 1
        return total * self.factor

    def _arc_mps(self, radius: float) -> float:
        """RouteDriver's arc speed (``_arc_speed``): the sideways pull of a half-cell arc, and
        the outer wheel no faster than on one (exactly ``corner_mps`` at half a cell)."""
        half = self.cell_m / 2
        outer = (1 + self.half_base_m / half) / (1 + self.half_base_m / radius)
        return self.corner_mps * min(math.sqrt(radius / half), outer)

    @staticmethod
    def _staircases(runs: list[list], fewest: int) -> dict[int, int]:
        """RouteDriver's staircases, by corner: the first's → the last's (corner k ends run
        k - 1).  ``fewest`` or more corners one cell apart that turn left and right in turn,
        with a straight of two cells or more either side.
        """

        def turn(k: int) -> int:  # +1 left, -1 right, 0 a U-turn
            a, b = runs[k - 1][1], runs[k][1]
            return 0 if b is a.opposite else (1 if b is a.left else -1)

        n = len(runs)
        found: dict[int, int] = {}
        k = 1
        while k < n:
            j = k
            while turn(k) and j + 1 < n and runs[j][0] == 1 and turn(j + 1) == -turn(j) != 0:
                j += 1
            before, after = runs[k - 1][0] >= 2, runs[j][0] >= 2
            if j - k + 1 >= fewest and before and after:
                found[k] = j
            k = j + 1
        return found
