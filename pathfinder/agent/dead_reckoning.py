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
        self.step_m = robot.max_speed_mps * cycle_s  # per cycle at full output
        self.turn_rad = self.step_m / robot.wheel_base_m  # per cycle per unit of output difference
        step = math.radians(config.compass_step_deg)
        self.compass_var = math.radians(config.compass_sigma_deg) ** 2 + step**2 / 12
        self.out = (0.0, 0.0)  # the model's wheel outputs, a share of full speed
        self.command = (0.0, 0.0)  # the last command sent, a share of full speed
        self.x = self.y = 0.0
        self.theta: float | None = None  # set by the first compass reading (or 0)
        self.theta_var = self.compass_var
        self.cycles = 0

    def commanded(self, left: float, right: float) -> None:
        """The slewer sent these wheel commands (±FULL_SPEED); they drive the next cycle."""
        self.command = (left / FULL_SPEED, right / FULL_SPEED)

    def advance(self, compass: float | None, collided: bool) -> Pose:
        """One cycle of motion under the last command; the pose the robot reports now."""
        if self.theta is None:  # the first observation: the robot has not moved yet
            self.theta = (
                0.0 if compass is None else math.remainder(compass - self.heading, math.tau)
            )
            return Pose(self.x, self.y, self.theta)
        cfg = self.config
        lag = self.lag
        (ol, orr), (cl, cr) = self.out, self.command
        ol = (1.0 - lag) * cl + lag * ol
        orr = (1.0 - lag) * cr + lag * orr
        self.out = (ol, orr)
        if not collided:  # a blocked robot keeps its place and only takes the new heading
            ds = (ol + orr) / 2.0 * self.step_m
            self.x += ds * math.cos(self.theta)
            self.y += ds * math.sin(self.theta)
        theta = self.theta + (orr - ol) * self.turn_rad
        moving = abs(ol) > cfg.at_rest_share or abs(orr) > cfg.at_rest_share
        if moving:
            # each wheel's output is off by motor_sigma of itself: the turn by their difference
            noise = cfg.motor_sigma * self.turn_rad
            self.theta_var += noise * noise * (ol * ol + orr * orr)
            if compass is not None:
                gain = self.theta_var / (self.theta_var + self.compass_var)
                theta += gain * math.remainder(compass - self.heading - theta, math.tau)
                self.theta_var *= 1.0 - gain
        self.theta = math.remainder(theta, math.tau)
        self.cycles += 1
        return Pose(self.x, self.y, self.theta)
