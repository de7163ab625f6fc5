"""What a run's summary says about its success, shared by the bench table, tune and reports.

One owner for "a run that failed": ``pathfinder tune`` makes a trial with such
a run infeasible, and the reports mark it, so both must agree on what it is.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

from pathfinder.results import Outcome

PHASES = (("to_target_s", "to target"), ("proving_s", "proving"), ("return_s", "return"))


CONSTRAINTS = ("not home", "not shortest", "collisions", "map errors")
"""The hard constraints of a tuning trial, each a count of what broke it (0: kept)."""


def violations(run: dict[str, Any]) -> dict[str, int]:
    """How far a run breaks each constraint: home, by the true shortest route, no
    collision, a correct map."""
    home = run.get("outcome") == Outcome.HOME
    shortest = run.get("shortest_return_cells")
    longer = home and shortest is not None and run.get("return_cells", 0) > shortest
    return {
        "not home": 0 if home else 1,
        "not shortest": 1 if longer else 0,
        "collisions": int(run.get("collisions") or 0),
        "map errors": len(run.get("map_errors") or ()),
    }


def failures(run: dict[str, Any]) -> list[str]:
    """Why a run does not count as a success (empty: it does): the constraints it broke."""
    v = violations(run)
    out = []
    if v["not home"]:
        out.append(f"not home ({run.get('outcome')})")
    if v["not shortest"]:
        out.append(f"return {run['return_cells']} cells, shortest {run['shortest_return_cells']}")
    if v["collisions"]:
        out.append(f"{v['collisions']} collisions")
    if v["map errors"]:
        out.append(f"{v['map errors']} map errors")
    return out


def median(values: Iterable[float]) -> float | None:
    values = list(values)
    return statistics.median(values) if values else None


def cells_moved(run: dict[str, Any]) -> int:
    return run.get("explore_cells", 0) + run.get("prove_cells", 0) + run.get("return_cells", 0)


def per_cell(run: dict[str, Any]) -> float | None:
    moved = cells_moved(run)
    return run["sim_time_s"] / moved if moved and run.get("outcome") == Outcome.HOME else None


def grouped(
    runs: Sequence[dict[str, Any]], key: str = "variant"
) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """Runs by (variant, maze), in the order they first appear."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in runs:
        groups[(str(r.get(key, "")), r["maze"])].append(r)
    return groups


def ordered(items: Iterable[str]) -> list[str]:
    """Distinct items in first-seen order."""
    return list(dict.fromkeys(items))
