"""CiberRato's default (competitive) scoring for one robot and one target; lower is better.

The rules are the published ones (docs/ciberrato.md): a penalty counter P
starts at 100 + 100 per target, a visit with VisitingLed takes 100 off, a
return accepted on the target (ReturningLed in a *later* cycle than the visit)
takes another 100 off, and while returning the shown score adds the share of
the way home still to go.

One approximation: the simulator measures the way home as the shortest path
of the robot's disc over a visibility graph of wall corners.  Here it is the
maze's cell-to-cell breadth-first distance from the start cell times the cell
size (2 units), read at the robot's current cell; so the returning score falls
in steps of one cell rather than smoothly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pathfinder.ciberrato.protocol import RobotState, Score

TARGET_REWARD = 100.0
BASE_PENALTY = 100.0
WRONG_VISIT_PENALTY = 5.0
LATE_RETURN_PENALTY = 15.0
"""Added once when the run ends while the robot is still returning."""


@dataclass
class LedInputs:
    """The LED facts of one cycle: latched states plus whether ReturningLed On was sent now."""

    visiting: bool = False
    returning: bool = False
    end: bool = False
    returning_sent: bool = False


@dataclass
class Scorer:
    penalty: float = BASE_PENALTY + TARGET_REWARD
    state: RobotState = RobotState.STOPPED
    score: float = 0.0
    visited: bool = False
    visit_time: int = -1
    return_distance: float = 0.0
    return_time: int = 0
    arrival_time: int = 0
    returning_time: int = 0
    collisions: int = 0
    collision: bool = False
    wall_penalty: float = 2.0
    robot_penalty: float = 2.0

    def snapshot(self) -> Score:
        return Score(
            score=self.score,
            arrival_time=self.arrival_time,
            returning_time=self.returning_time,
            collisions=self.collisions,
            collision=self.collision,
            visited_mask=1 if self.visited else 0,
        )

    def cycle(
        self,
        time: int,
        leds: LedInputs,
        *,
        on_target: bool,
        home_distance: float,
        wall_hit: bool,
        robot_hit: bool,
    ) -> None:
        """Score one running cycle (after the move and the sensors)."""
        hit = wall_hit or robot_hit
        if self.state is RobotState.FINISHED:
            self.collision = hit
            return
        if self.state is RobotState.STOPPED:
            self.state = RobotState.RUNNING
        if hit and not self.collision:
            self.collisions += 1
            self.penalty += (self.wall_penalty if wall_hit else 0.0) + (
                self.robot_penalty if robot_hit else 0.0
            )
        self.collision = hit
        if not self.visited:
            self.arrival_time = time
        entered_return = False
        if self.state is RobotState.RUNNING:
            if leds.visiting:
                if on_target and not self.visited:
                    self.visited, self.visit_time = True, time
                    self.penalty -= TARGET_REWARD
                elif not on_target:
                    self.penalty += WRONG_VISIT_PENALTY
            if leds.returning:
                if on_target and self.visited:
                    self.state, self.return_time, entered_return = RobotState.RETURNING, time, True
                    if self.visit_time < time:
                        self.penalty -= TARGET_REWARD
                        self.return_distance = home_distance
                    else:
                        self.return_distance = 0.0  # same cycle as the visit: no credit
                else:
                    self.state, self.score = RobotState.FINISHED, self.penalty
                    return
            elif leds.end:
                bonus = TARGET_REWARD if on_target and self.visited else 0.0
                self.state, self.score = RobotState.FINISHED, self.penalty + bonus
                return
            if self.state is RobotState.RUNNING:
                self.score = self.penalty + (TARGET_REWARD if leds.visiting else 0.0)
                return
        # Returning
        if not entered_return:
            if leds.visiting and not on_target:
                self.penalty += WRONG_VISIT_PENALTY
            if leds.returning_sent and on_target:
                self.return_distance, self.return_time = home_distance, time
        self.returning_time = time - self.return_time
        self._returning_score(home_distance)
        if leds.end:
            self.state = RobotState.FINISHED

    def _returning_score(self, home_distance: float) -> None:
        share = 0.0
        if self.return_distance > 0:
            share = math.floor(TARGET_REWARD * home_distance / self.return_distance)
        self.score = self.penalty + share

    def end_of_time(self, home_distance: float) -> None:
        """The run reached SimTime: a robot still on its way home pays the late penalty."""
        if self.state is RobotState.RETURNING:
            self.penalty += LATE_RETURN_PENALTY
            self._returning_score(home_distance)
