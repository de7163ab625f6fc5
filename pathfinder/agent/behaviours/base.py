"""The behaviour lifecycle: test, initialise, execute, terminate, reset.

``test`` says whether the behaviour wants control this cycle (the paper's
test function); the arbiter calls ``initialise`` when control passes to it and
``terminate`` when it is taken away (py_trees' lifecycle); ``execute`` returns
the wheel targets for this cycle; ``reset`` forgets everything for a new run.
``state`` is the behaviour's control state, an enum of its own (``State``);
``detail`` says more for the dashboard (the straight being driven, the side
being cleared) and is never read back, so display and control cannot mix.
"""

from __future__ import annotations

import abc
from enum import StrEnum
from typing import ClassVar

from pathfinder.agent.behaviours.blackboard import Context
from pathfinder.agent.motion import WheelTargets


class Idle(StrEnum):
    """The states of a behaviour that has none but waiting."""

    IDLE = "idle"


class Behaviour(abc.ABC):
    name: ClassVar[str]
    description: ClassVar[str] = ""
    initial: ClassVar[StrEnum] = Idle.IDLE  # the state after construction and reset

    def __init__(self) -> None:
        self.state: StrEnum = self.initial
        self.detail = ""

    @property
    def shown(self) -> str:
        """What the dashboard shows: the detail if there is one, else the state."""
        return self.detail or self.state.value

    @abc.abstractmethod
    def test(self, ctx: Context) -> bool:
        """Whether this behaviour wants control now; must not change ``ctx``."""

    @abc.abstractmethod
    def execute(self, ctx: Context) -> WheelTargets:
        """One cycle of the behaviour while it is in control."""

    def initialise(self, ctx: Context) -> None:  # noqa: B027 - an optional hook
        """Control has just passed to this behaviour."""

    def terminate(self, ctx: Context) -> None:  # noqa: B027 - an optional hook
        """A higher priority took control (or the list changed)."""

    def reset(self) -> None:
        self.state = self.initial
        self.detail = ""
