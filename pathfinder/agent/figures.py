"""The agent's own figures of a run, as typed values: what the summary and the dashboard show.

The agent works them out (it alone knows when the target was found, what the
way home would take); turning them into the stream's and the summary's JSON
is ``runtime/views.py``'s, so the agent builds no dashboard dicts.
"""

from __future__ import annotations

from dataclasses import dataclass

from pathfinder.agent.behaviours.blackboard import ProofStatus
from pathfinder.types import Cell


@dataclass(frozen=True, slots=True)
class PhaseTimes:
    """Robot seconds per phase (None: not reached): what competitors are ranked by."""

    to_target_s: float | None
    proving_s: float | None
    return_s: float | None


@dataclass(frozen=True, slots=True)
class BudgetStatus:
    """The clock as a competitor reads it: elapsed, left, per phase, does the way home fit."""

    elapsed_s: float
    limit_s: float | None  # the time limit planned for; None: none
    left_s: float | None
    home_estimate_s: float | None  # the known way home from here, estimated
    fits: bool | None  # home before the limit with the margin; None: no limit or no way
    proof: ProofStatus | None
    recoveries: int
    phases: PhaseTimes


@dataclass(frozen=True, slots=True)
class ObstacleFigures:
    """What the run saw that was no wall, and the cells it found blocked (agent frame)."""

    sighting_cycles: int
    obstacle_looks: int
    suspect_walls: int
    blocked: tuple[Cell, ...]
