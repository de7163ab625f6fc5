"""Recover: what the progress watchdog runs when the robot has stopped getting anywhere.

A run must never sit idle until its time limit.  When the agent sees no new
cell, no phase change and no step along a path for ``watchdog.stall_s``, it
raises ``ctx.recovering`` and this behaviour (just below the two Stop
behaviours) takes over: it stops, stands still while the walls re-localise
the pose (the agent widens the localiser's doubt so they can pull it back),
backs off a wall that is in front, squares up with the grid, and then drops
whatever path was being followed so the behaviour that set it plans again
from where the robot really is.
"""

from __future__ import annotations

from enum import StrEnum

from pathfinder.behaviours.base import Behaviour
from pathfinder.behaviours.context import Context
from pathfinder.motion import STOP, WheelTargets, rotate_in_place


class RecoverStep(StrEnum):
    IDLE = "idle"
    STOPPING = "stopping"
    RELOCALISING = "re-localising"
    BACKING_OFF = "backing off"
    SQUARING = "squaring"


class Recover(Behaviour):
    name = "Recover"
    description = "Recovers from a stall: stop, re-localise, back off, re-plan"

    def __init__(self) -> None:
        super().__init__()
        self.step = RecoverStep.IDLE
        self._still = 0
        self._backed = 0.0

    def reset(self) -> None:
        super().reset()
        self.step = RecoverStep.IDLE
        self._still = 0
        self._backed = 0.0

    def test(self, ctx: Context) -> bool:
        return ctx.recovering

    def initialise(self, ctx: Context) -> None:
        self.step = RecoverStep.STOPPING
        self.state = self.step.value
        self._still = 0
        self._backed = 0.0

    def execute(self, ctx: Context) -> WheelTargets:
        cfg = ctx.config.watchdog
        if self.step is RecoverStep.STOPPING:
            if ctx.still_cycles >= 1:
                self.step = RecoverStep.RELOCALISING
            return self._show(STOP)
        if self.step is RecoverStep.RELOCALISING:
            self._still += 1
            if self._still < cfg.settle_cycles:
                return self._show(STOP)
            p = ctx.perception
            close = p is not None and p.ir_cm[1] < cfg.backoff_front_cm
            self.step = RecoverStep.BACKING_OFF if close else RecoverStep.SQUARING
        if self.step is RecoverStep.BACKING_OFF:
            self._backed += ctx.speed * ctx.config.robot.cycle_ms / 1000.0
            if self._backed < cfg.backoff_m:
                speed = ctx.config.motion.reverse_speed
                return self._show(WheelTargets(-speed, -speed))
            self.step = RecoverStep.SQUARING
        targets, done = rotate_in_place(ctx.pose.theta, ctx.heading.angle, ctx.motion)
        if not done:
            return self._show(targets)
        ctx.set_path([], "")
        ctx.recovering = False
        ctx.log(f"Recover: re-planning from {ctx.cell}")
        self.step = RecoverStep.IDLE
        return self._show(STOP)

    def _show(self, targets: WheelTargets) -> WheelTargets:
        self.state = self.step.value
        return targets

    def terminate(self, ctx: Context) -> None:
        self.step = RecoverStep.IDLE
        self.state = self.step.value
