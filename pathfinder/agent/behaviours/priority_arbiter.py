"""The subsumption arbiter: the highest-priority behaviour whose test passes runs.

The priority lists are data from the configuration: the searching list until
the target is found, the returning list after.  Every behaviour of the active
list is tested every cycle (as in the paper), so the snapshot the dashboard
shows is the whole picture, not just the winner.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.behaviours.registry import BEHAVIOURS
from pathfinder.agent.config import BehaviourConfig
from pathfinder.agent.motion import STOP, WheelTargets
from pathfinder.records import quick_init

_SEARCHING, _PROVING = Phase.SEARCHING, Phase.PROVING


@quick_init
@dataclass(frozen=True, slots=True)
class ArbiterSnapshot:
    """One tick's whole picture: every test's result and every behaviour's state.

    A tick records the results and states as bare lists in list order (built
    every cycle, 25 times a second of robot time); the name-keyed dicts the
    dashboard, telemetry and recordings read (``tests``, ``states``,
    ``to_json``) are made only when someone asks, from the same content.
    """

    phase: str
    list_name: str
    priorities: tuple[str, ...]
    results: Sequence[bool]  # each behaviour's test, in ``priorities`` order
    active: str | None
    shown: Sequence[str]  # each behaviour's detail or state, in ``priorities`` order

    @property
    def tests(self) -> dict[str, bool]:
        return dict(zip(self.priorities, self.results, strict=True))

    @property
    def states(self) -> dict[str, str]:
        return dict(zip(self.priorities, self.shown, strict=True))

    @property
    def behaviour_state(self) -> str:
        active = self.active
        return "" if active is None else self.shown[self.priorities.index(active)]

    def to_json(self) -> dict[str, object]:
        return {
            "phase": self.phase,
            "list_name": self.list_name,
            "list": list(self.priorities),
            "tests": self.tests,
            "active": self.active,
            "behaviour_state": self.behaviour_state,
            "states": self.states,
        }


class Arbiter:
    def __init__(self, config: BehaviourConfig) -> None:
        self.lists = {"searching": config.searching, "returning": config.returning}
        names = dict.fromkeys((*config.searching, *config.returning))
        self.behaviours: dict[str, Behaviour] = {n: BEHAVIOURS[n]() for n in names}
        # Settled once, not per tick: each list's names, (name, behaviour) pairs and behaviours.
        self._lists = {
            key: (
                tuple(names),
                tuple((n, self.behaviours[n]) for n in names),
                tuple(self.behaviours[n] for n in names),
            )
            for key, names in self.lists.items()
        }
        self.active: str | None = None
        self.list_name = "searching"

    @staticmethod
    def list_for(phase: Phase) -> str:
        return "searching" if phase is _SEARCHING or phase is _PROVING else "returning"

    def reset(self) -> None:
        for b in self.behaviours.values():
            b.reset()
        self.active = None
        self.list_name = "searching"

    def tick(self, ctx: Context) -> tuple[WheelTargets, ArbiterSnapshot]:
        list_name = self.list_for(ctx.phase)
        if list_name != self.list_name:
            self._hand_over(ctx, None)
            self.list_name = list_name
        priorities, entries, behaviours = self._lists[list_name]
        results: list[bool] = []
        winner: str | None = None
        active: Behaviour | None = None
        for name, behaviour in entries:  # every test runs: the snapshot shows them all
            passed = behaviour.test(ctx)
            results.append(passed)
            if passed and active is None:
                winner, active = name, behaviour
        if winner != self.active:
            self._hand_over(ctx, winner)
        targets = active.execute(ctx) if active is not None else STOP
        # ``shown`` inlined; ``_value_`` is what Enum's ``value`` property returns, read directly
        shown = [b.detail or b.state._value_ for b in behaviours]
        snapshot = ArbiterSnapshot(ctx.phase._value_, list_name, priorities, results, winner, shown)
        return targets, snapshot

    def _hand_over(self, ctx: Context, winner: str | None) -> None:
        if winner == self.active:
            return
        if self.active is not None:
            self.behaviours[self.active].terminate(ctx)
        self.active = winner
        if winner is not None:
            self.behaviours[winner].initialise(ctx)
