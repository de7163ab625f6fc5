"""The subsumption arbiter: the highest-priority behaviour whose test passes runs.

The priority lists are data from the configuration: the searching list until
the target is found, the returning list after.  Every behaviour of the active
list is tested every cycle (as in the paper), so the snapshot the dashboard
shows is the whole picture, not just the winner.
"""

from __future__ import annotations

from dataclasses import dataclass

from pathfinder.agent.behaviours.base import Behaviour
from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.behaviours.registry import BEHAVIOURS
from pathfinder.agent.config import BehaviourConfig
from pathfinder.agent.motion import STOP, WheelTargets

_SEARCHING, _PROVING = Phase.SEARCHING, Phase.PROVING


@dataclass(frozen=True)
class ArbiterSnapshot:
    phase: str
    list_name: str
    priorities: tuple[str, ...]
    tests: dict[str, bool]
    active: str | None
    behaviour_state: str
    states: dict[str, str]

    def to_json(self) -> dict[str, object]:
        return {
            "phase": self.phase,
            "list_name": self.list_name,
            "list": list(self.priorities),
            "tests": dict(self.tests),
            "active": self.active,
            "behaviour_state": self.behaviour_state,
            "states": dict(self.states),
        }


class Arbiter:
    def __init__(self, config: BehaviourConfig) -> None:
        self.lists = {"searching": config.searching, "returning": config.returning}
        names = dict.fromkeys((*config.searching, *config.returning))
        self.behaviours: dict[str, Behaviour] = {n: BEHAVIOURS[n]() for n in names}
        # Settled once, not per tick: each list's (name, behaviour) pairs and its names.
        self._lists = {
            key: (tuple(names), tuple((n, self.behaviours[n]) for n in names))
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
        priorities, entries = self._lists[list_name]
        tests: dict[str, bool] = {}
        winner: str | None = None
        active: Behaviour | None = None
        for name, behaviour in entries:  # every test runs: the snapshot shows them all
            passed = behaviour.test(ctx)
            tests[name] = passed
            if passed and active is None:
                winner, active = name, behaviour
        if winner != self.active:
            self._hand_over(ctx, winner)
        targets = active.execute(ctx) if active is not None else STOP
        # ``shown`` inlined; ``_value_`` is what Enum's ``value`` property returns, read directly
        states = {name: b.detail or b.state._value_ for name, b in entries}
        snapshot = ArbiterSnapshot(
            phase=ctx.phase._value_,
            list_name=list_name,
            priorities=priorities,
            tests=tests,
            active=winner,
            behaviour_state=states[winner] if winner is not None else "",
            states=states,
        )
        return targets, snapshot

    def _hand_over(self, ctx: Context, winner: str | None) -> None:
        if winner == self.active:
            return
        if self.active is not None:
            self.behaviours[self.active].terminate(ctx)
        self.active = winner
        if winner is not None:
            self.behaviours[winner].initialise(ctx)
