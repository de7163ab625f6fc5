"""Recover: what the progress watchdog runs when the robot has stopped getting anywhere.

A run must never sit idle until its time limit.  When the agent sees no new
cell, no phase change, nothing new on the map and no step along a path for
``watchdog.stall_s``, it raises ``ctx.recovering`` and this behaviour (just
below the two Stop behaviours) takes over: it stops, stands still while the
walls re-localise the pose (the agent widens the localiser's doubt so they
can pull it back), backs off a wall that is in front, squares up with the
grid, and then drops whatever path was being followed so the behaviour that
set it plans again from where the robot really is.

Backing off is bounded in time as well as in distance: a robot with another
pressed behind it is held at zero speed by the approach limit, and counting
only the distance it backed, it stood "backing off" until the run's time was up
(the real simulator, five robots, at the target's dead end).
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import STOP, WheelTargets, rotate_in_place
from pathfinder.agent.planner import PathPurpose


class Recover(Behaviour):
    name = "Recover"
    description = "Recovers from a stall: stop, re-localise, back off, re-plan"

    class State(StrEnum):
        IDLE = "idle"
        STOPPING = "stopping"
        RELOCALISING = "re-localising"
        BACKING_OFF = "backing off"
        SQUARING = "squaring"

    initial = State.IDLE

    def __init__(self) -> None:
        super().__init__()
        self._still = 0
        self._backed = 0.0
        self._backing_s = 0.0

    def reset(self) -> None:
        super().reset()
        self._still = 0
        self._backed = 0.0
        self._backing_s = 0.0

    def test(self, ctx: Context) -> bool:
        return ctx.recovering

    def initialise(self, ctx: Context) -> None:
        self.state = self.State.STOPPING
        self._still = 0
        self._backed = 0.0
        self._backing_s = 0.0

    def terminate(self, ctx: Context) -> None:
        self.state = self.State.IDLE

    def execute(self, ctx: Context) -> WheelTargets:
        cfg = ctx.config.watchdog
        if self.state is self.State.STOPPING:
            if ctx.still_cycles < 1:
                return STOP
            self.state = self.State.RELOCALISING
        if self.state is self.State.RELOCALISING:
            self._still += 1
            if self._still < cfg.settle_cycles:
                return STOP
            p = ctx.perception
            close = p is not None and p.front_cm < cfg.backoff_front_cm
            self.state = self.State.BACKING_OFF if close else self.State.SQUARING
        if self.state is self.State.BACKING_OFF:
            cycle_s = ctx.config.robot.cycle_ms / 1000.0
            self._backed += ctx.speed * cycle_s
            self._backing_s += cycle_s
            if self._backed < cfg.backoff_m and self._backing_s < cfg.backoff_max_s:
                speed = ctx.config.motion.reverse_speed
                return WheelTargets(-speed, -speed)
            self.state = self.State.SQUARING
        targets, done = rotate_in_place(ctx.pose.theta, ctx.heading.angle, ctx.motion, ctx.omega)
        if not done:
            return targets
        ctx.set_path([], PathPurpose.NONE)
        ctx.recovering = False
        ctx.log(f"Recover: re-planning from {ctx.map.report(ctx.cell)}")
        self.state = self.State.IDLE
        return STOP
