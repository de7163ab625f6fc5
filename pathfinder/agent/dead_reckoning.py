"""The pose of a robot without wheel encoders: the commands sent, the motor model, the compass.

A CiberRato robot reports no odometry, but its motors follow a known model:
each cycle a wheel's output moves ``1 − motor_lag`` of the way to its input,
and the body moves with the mean of the two outputs and turns with their
difference over the wheel base.  Integrating the commands actually sent
(the slewer's output, one per cycle) through that model gives the position;
the compass bounds the heading, which the model alone would let drift.
When the robot reports a collision it did not move, only turned, so the
position is held.  The result is an odometry-like pose in the robot's own
frame (start = origin, +x the start heading), so the filter treats it
exactly as it treats the MR32's odometry.  Standing still, the heading is
held: the compass's noise would otherwise look like turning.

Cycles the agent did not see (a loaded laptop falls behind the simulator's timer
and acts on the newest Measures, or a datagram is lost) still moved the robot:
the simulator kept the last inputs.  ``advance`` is told the observation's time
and integrates every cycle since the last one under the command then in force;
counting only the observations lost a cell's worth of travel in a real run that
skipped 24 cycles, and the robot "came home" a cell short.
"""

from __future__ import annotations

import math

from pathfinder.agent.config import DeadReckoningConfig
from pathfinder.config import FULL_SPEED, RobotConfig
from pathfinder.types import Pose


class DeadReckoner:
    def __init__(self, robot: RobotConfig, config: DeadReckoningConfig, heading: float) -> None:
        self.config = config
        self.heading = heading  # the frame's +x, absolute (what the compass reads at theta 0)
        self.lag = robot.motor_lag ** (robot.cycle_ms / robot.motor_model_ms)
        cycle_s = robot.cycle_ms / 1000.0
        self.cycle_s = cycle_s
        self.step_m = robot.max_speed_mps * cycle_s  # per cycle at full output
        self.turn_rad = self.step_m / robot.wheel_base_m  # per cycle per unit of output difference
        step = math.radians(config.compass_step_deg)
        self.compass_var = math.radians(config.compass_sigma_deg) ** 2 + step**2 / 12
        self.out = (0.0, 0.0)  # the model's wheel outputs, a share of full speed
        self.command = (0.0, 0.0)  # the last command sent, a share of full speed
        self.in_force = (0.0, 0.0)  # the command the robot was last driven by
        self.x = self.y = 0.0
        self.theta: float | None = None  # set by the first compass reading (or 0)
        self.theta_var = self.compass_var
        self.cycles = 0
        self.caught_up = 0  # cycles integrated that no observation was seen for
        self._t: float | None = None  # the last observation's robot time

    def commanded(self, left: float, right: float) -> None:
        """The slewer sent these wheel commands (±FULL_SPEED); they drive from the next cycle
        (or from the observation's ``command_from_t``), replacing one that never got to."""
        self.command = (left / FULL_SPEED, right / FULL_SPEED)

    def turn_frame(self, turn: float) -> None:
        """The frame this pose is read in turned by ``turn`` (a correction from the walls):
        the compass then steers the heading to undo it, unless the walls keep saying it."""
        self.heading = math.remainder(self.heading + turn, math.tau)

    def _cycles_since(self, t: float | None, command_from_t: float | None) -> tuple[int, int]:
        """Simulator cycles from the last observation to one at robot time ``t`` (1 if
        unknown), and how many of them the command before the last one still drove."""
        last, self._t = self._t, t
        if t is None or last is None:
            return 1, 0
        cycles = max(0, min(round((t - last) / self.cycle_s), self.config.max_catch_up_cycles))
        if command_from_t is None:
            return cycles, 0
        before = round((command_from_t - last) / self.cycle_s) - 1
        return cycles, max(0, min(before, cycles))

    def advance(
        self,
        compass: float | None,
        collided: bool,
        t: float | None = None,
        command_from_t: float | None = None,
    ) -> Pose:
        """The motion since the last observation (at robot time ``t``): the command in force,
        then from ``command_from_t`` on (the cycle after the last observation if None) the
        last command sent.

        Without ``t`` one cycle is assumed; an observation of the same cycle again moves
        nothing.
        """
        if self.theta is None:  # the first observation: the robot has not moved yet
            self._t = t
            self.theta = (
                0.0 if compass is None else math.remainder(compass - self.heading, math.tau)
            )
            return Pose(self.x, self.y, self.theta)
        cycles, before = self._cycles_since(t, command_from_t)
        if cycles == 0:
            return Pose(self.x, self.y, self.theta)
        self.caught_up += cycles - 1
        cfg = self.config
        lag = self.lag
        (ol, orr), (pl, pr), (nl, nr) = self.out, self.in_force, self.command
        if before < cycles:
            self.in_force = self.command
        theta = self.theta
        for cycle in range(cycles):
            cl, cr = (pl, pr) if cycle < before else (nl, nr)
            ol = (1.0 - lag) * cl + lag * ol
            orr = (1.0 - lag) * cr + lag * orr
            if not collided:  # a blocked robot keeps its place and only takes the new heading
                ds = (ol + orr) / 2.0 * self.step_m
                self.x += ds * math.cos(theta)
                self.y += ds * math.sin(theta)
            theta += (orr - ol) * self.turn_rad
        self.out = (ol, orr)
        moving = abs(ol) > cfg.at_rest_share or abs(orr) > cfg.at_rest_share
        if moving:
            # each wheel's output is off by motor_sigma of itself: the turn by their difference
            noise = cfg.motor_sigma * self.turn_rad
            self.theta_var += noise * noise * (ol * ol + orr * orr) * cycles
            if compass is not None:
                gain = self.theta_var / (self.theta_var + self.compass_var)
                theta += gain * math.remainder(compass - self.heading - theta, math.tau)
                self.theta_var *= 1.0 - gain
        self.theta = math.remainder(theta, math.tau)
        self.cycles += cycles
        return Pose(self.x, self.y, self.theta)
