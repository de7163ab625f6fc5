"""Which per-cycle messages a recording keeps, and how exactly their floats are written.

``sensors``, ``arbiter`` and ``motors`` arrive every control cycle (25 Hz at
1x) and were nine tenths of a recording.  A replay needs every *decision*,
not every cycle: so each stream is sampled at a fixed rate of robot time
(the first message in each ``1 / hz`` slot), and every ``arbiter`` message
whose decision differs from the one before is kept whatever the rate, with
the ``sensors`` it decided on and the ``motors`` it caused.  A decision is
the whole arbiter message except what moves continuously (the pose, the true
pose, the budget's running clocks); a field added to the message later is
therefore part of the decision until it is listed here as continuous.

The live stream never passes through here: only the file is thinned.
"""

from __future__ import annotations

import math
from typing import Any

PER_CYCLE = ("sensors", "arbiter", "motors")
"""The message types published once per control cycle."""

ARBITER_CONTINUOUS = frozenset({"type", "run_id", "t", "pose", "true_pose", "budget"})
"""Arbiter fields sampled at the rate rather than kept on every change."""

BUDGET_CONTINUOUS = frozenset({"elapsed_s", "left_s", "home_estimate_s"})
"""Budget fields that move every cycle; its other fields (the proof, the fit, the
recoveries, the phase times) are events and part of the decision."""

_SLOT_EPSILON = 1e-6
"""Robot times are sums of cycle periods (0.2 may be 0.19999999999999998); a
slot boundary that close counts as reached."""


def decision(arbiter: dict[str, Any]) -> dict[str, Any]:
    """The part of an ``arbiter`` message that changes only when the robot decides something."""
    key = {k: v for k, v in arbiter.items() if k not in ARBITER_CONTINUOUS}
    budget = arbiter.get("budget")
    if isinstance(budget, dict):
        key["budget"] = {k: v for k, v in budget.items() if k not in BUDGET_CONTINUOUS}
    return key


def rounded(value: Any, digits: int) -> Any:
    """``value`` with its floats rounded to ``digits`` decimals (a copy: the hub shares it)."""
    if isinstance(value, float):
        return round(value, digits) if math.isfinite(value) else value
    if isinstance(value, dict):
        return {k: rounded(v, digits) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [rounded(v, digits) for v in value]
    return value


class CycleDecimator:
    """Decides, message by message in hub order, what one run's file receives.

    One per file: a new run starts with every stream's first message kept.
    """

    def __init__(self, hz: float | None, float_digits: int | None) -> None:
        self.hz = hz
        self.float_digits = float_digits
        self.left_out = 0
        self._slots: dict[str, int] = {}
        self._decision: dict[str, Any] | None = None
        self._held_sensors: dict[str, Any] | None = None  # the last sensors not written
        self._motors_due: float | None = None  # keep the motors of this decision's cycle

    def admit(self, message: dict[str, Any]) -> list[dict[str, Any]]:
        """The messages to write now for ``message``: none, it, or a held one and it."""
        kind = message.get("type")
        if kind not in PER_CYCLE:
            return [message]
        out = self._select(kind, message) if self.hz is not None else [message]
        if self.float_digits is not None:
            out = [rounded(m, self.float_digits) for m in out]
        return out

    def _select(self, kind: str, message: dict[str, Any]) -> list[dict[str, Any]]:
        t = message.get("t")
        if not isinstance(t, int | float) or isinstance(t, bool) or not math.isfinite(t):
            return [message]  # nothing to sample by: never silently lost
        new_slot = self._new_slot(kind, t)
        if kind == "sensors":
            if new_slot:
                if self._held_sensors is not None:
                    self.left_out += 1
                self._held_sensors = None
                return [message]
            if self._held_sensors is not None:
                self.left_out += 1
            self._held_sensors = message
            return []
        if kind == "arbiter":
            key = decision(message)
            changed = key != self._decision
            self._decision = key
            if not (changed or new_slot):
                self.left_out += 1
                return []
            out = []
            if changed:
                held = self._held_sensors
                if held is not None and held.get("t") == t:
                    out.append(held)  # what the decision was made on
                    self._held_sensors = None
                self._motors_due = t
            out.append(message)
            return out
        if new_slot or t == self._motors_due:  # motors
            return [message]
        self.left_out += 1
        return []

    def _new_slot(self, kind: str, t: float) -> bool:
        assert self.hz is not None
        slot = math.floor(t * self.hz + _SLOT_EPSILON)
        if self._slots.get(kind) == slot:
            return False
        self._slots[kind] = slot
        return True

    def finish(self) -> None:
        """Count the sensors message still held back (the file is closing)."""
        if self._held_sensors is not None:
            self.left_out += 1
            self._held_sensors = None
