"""The HTML report of ``pathfinder tune --report``: how the search went and what it found.

The optimisation history (every trial's median robot time, infeasible and
pruned ones marked, the best so far), the parameters' importances (Optuna's
evaluator), the best trial's values against the base's, and best against base
per maze, on the search mazes and on the validation mazes.
"""

from __future__ import annotations

import math
from html import escape
from typing import Any

from pathfinder.report.html import page, run_sections
from pathfinder.report.svg import Point, hbar_chart, history_chart


def _kind(t: Any, best: Any) -> str:
    if best is not None and t.number == best.number:
        return "best"
    if t.state.name == "PRUNED":
        return "pruned"
    if t.user_attrs.get("feasible") is False:
        return "infeasible"
    return "feasible"


def _history(study: Any, best: Any) -> str:
    points, line = [], []
    best_so_far = math.inf
    for t in study.get_trials(deepcopy=False):
        value = t.value
        if value is None and t.state.name == "PRUNED" and t.intermediate_values:
            value = t.intermediate_values[max(t.intermediate_values)]
        if value is None:
            continue
        kind = _kind(t, best)
        why = ""
        if kind == "infeasible":
            c = t.user_attrs.get("constraints", [])
            why = " · infeasible: " + ", ".join(
                f"{n:g} {k}"
                for k, n in zip(
                    ("not home", "not shortest", "collisions", "map errors"), c, strict=False
                )
                if n
            )
        elif kind == "pruned":
            why = " · pruned"
        points.append(Point(t.number, value, kind, f"trial {t.number}: {value:.1f} s{why}"))
        if kind in ("feasible", "best") and value < best_so_far:
            best_so_far = value
        if math.isfinite(best_so_far):
            line.append((t.number, best_so_far))
    return history_chart(
        "Optimisation history: median robot time of each trial", points, line, "robot s"
    )


def _importances(study: Any) -> str:
    import optuna

    try:
        imp = optuna.importance.get_param_importances(study)
    except (RuntimeError, ValueError) as exc:
        return f'<p class="note">No importances yet: {escape(str(exc))}</p>'
    if not imp:
        return '<p class="note">No importances yet: too few complete trials.</p>'
    return hbar_chart(
        "Parameter importances (share of the variance of robot time)",
        sorted(imp.items(), key=lambda kv: -kv[1]),
        "",
    )


def _params_table(study: Any, best: Any) -> str:
    base = next((t for t in study.get_trials(deepcopy=False) if t.user_attrs.get("base")), None)
    rows = []
    for name, value in best.params.items():
        was = base.params.get(name) if base else None
        rows.append(f"<tr><td>{escape(name)}</td><td>{_v(value)}</td><td>{_v(was)}</td></tr>")
    return (
        "<table><tr><th>parameter</th><th>best</th><th>base</th></tr>" + "".join(rows) + "</table>"
    )


def _v(value: object) -> str:
    if value is None:
        return "–"
    return f"{value:.4g}" if isinstance(value, float) else escape(str(value).lower())


def tune_report(
    study: Any,
    best: Any,
    search: list[dict[str, Any]],
    validation: list[dict[str, Any]],
    name: str,
) -> str:
    trials = study.get_trials(deepcopy=False)
    meta = f"study {escape(name)}: {len(trials)} trials" + (
        f"; best: trial {best.number}, median {best.value:.1f} robot s"
        if best
        else "; no feasible trial"
    )
    sections: list[tuple[str, str]] = [
        ("Optimisation history", _history(study, best)),
        ("Parameter importances", _importances(study)),
    ]
    if best is not None:
        sections.append(("Best trial against the base", _params_table(study, best)))
    for title, runs in (("search mazes", search), ("validation mazes", validation)):
        if runs:
            for heading, html in run_sections(runs):
                sections.append((f"{heading}, best against base — {title}", html))
    return page("pathfinder tune", meta, sections)
